"""The geometric predicates of the paper's pick/place domain, as functions.

`plan_*` evaluates a precondition (can-move-pick, can-move-place,
move-hand-away) in a geometric state for a sample u in [0, 1]^n and returns
a witness, or None when this sample does not work; `apply_*` is the matching
effect (is-picked, is-placed, ...) and returns the successor state.

Each plan function runs its steps cheapest first, so that most failing
samples are rejected before any path planning: region and overlap tests,
a reachability bound, IK (each answer collision-checked), straight TCP
lines, and only then RRT-Connect. Randomness (IK restarts) comes from a
generator seeded by the workcell seed and the query itself, so the same
question gets the same IK answers; RRT-Connect draws on OMPL's seeded
generator (see motion.py).
"""

from __future__ import annotations

import math
import time
import zlib
from typing import Callable, TypeVar

import numpy as np

from attachments.robot.grasping import approach_pose, finger_opening_for, tcp_in_object, yaw_from_unit
from attachments.robot.motion import ArmPath, SegmentChecker, interpolate_cartesian, run_rrt_connect
from attachments.robot.placement import overlapping_object, pose_in_region
from attachments.robot.pose import Pose, UprightPose
from attachments.robot.state import Configuration, GeometricState, HeldPlacement
from attachments.robot.witnesses import MoveAwayWitness, PickWitness, PlaceWitness, PrimitiveStats, QueryCounters
from attachments.robot.workcell import Workcell
from attachments.robot.world import IkCounter

W = TypeVar("W")

# How many sample coordinates each predicate reads from u (the planner's
# van der Corput / Halton dimensions); a place reads a heading as u[2] if given.
PICK_SAMPLE_DIMENSIONS = 1
PLACE_SAMPLE_DIMENSIONS = 2
PLACE_WITH_HEADING_SAMPLE_DIMENSIONS = 3
MOVE_HAND_AWAY_SAMPLE_DIMENSIONS = 0


def query_rng(seed: int, key: tuple[object, ...]) -> np.random.Generator:
    """A generator determined by the seed and the query (stable across
    processes, unlike hash() of strings)."""
    return np.random.default_rng([seed, zlib.crc32(repr(key).encode())])


class _Tally:
    """Counters of one query: frozen into the witness on success, added to
    the caller's PrimitiveStats either way."""

    def __init__(self) -> None:
        self.started = time.perf_counter()
        self.ik = IkCounter()
        self.rrt_nodes = 0
        self.segment_checkers: list[SegmentChecker] = []

    def segments(self, cell: Workcell, state: GeometricState, hand: str) -> SegmentChecker:
        checker = SegmentChecker(cell.world, cell.checker.context(state, hand), cell.settings.motion.check_resolution)
        self.segment_checkers.append(checker)
        return checker

    def path(
        self, cell: Workcell, segments: SegmentChecker, q_start: Configuration, q_goal: Configuration
    ) -> ArmPath | None:
        """RRT-Connect, counting its tree whether it succeeds or not."""
        outcome = run_rrt_connect(cell.world, segments, q_start, q_goal, cell.settings.motion)
        self.rrt_nodes += outcome.tree_nodes
        return outcome.path

    def freeze(self) -> QueryCounters:
        return QueryCounters(
            ik_queries=self.ik.queries,
            ik_restarts=self.ik.restarts,
            rrt_nodes=self.rrt_nodes,
            collision_checks=sum(s.states_checked for s in self.segment_checkers),
            seconds=time.perf_counter() - self.started,
        )


def _evaluate(stats: PrimitiveStats | None, plan: Callable[[_Tally], W | str]) -> W | None:
    """Run one predicate; a str result is the reason it failed."""
    tally = _Tally()
    outcome = plan(tally)
    if stats is not None:
        counters = tally.freeze()
        stats.calls += 1
        stats.seconds += counters.seconds
        stats.ik_queries += counters.ik_queries
        stats.rrt_nodes += counters.rrt_nodes
        stats.collision_checks += counters.collision_checks
        if isinstance(outcome, str):
            stats.failures[outcome] += 1
        else:
            stats.successes += 1
    return None if isinstance(outcome, str) else outcome


def _line_steps(cell: Workcell, a: Pose, b: Pose) -> int:
    return max(1, math.ceil(math.dist(a.position, b.position) / cell.settings.cartesian_step))


# -- pick -----------------------------------------------------------------------


def plan_pick(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    grasp: str,
    obj: str,
    u: tuple[float, ...],
    stats: PrimitiveStats | None = None,
) -> PickWitness | None:
    """can-move-pick(hand, grasp, obj) for the grasp yaw u[0] * 2*pi."""
    return _evaluate(stats, lambda tally: _plan_pick(cell, state, hand, grasp, obj, u, tally))


def _plan_pick(
    cell: Workcell, state: GeometricState, hand: str, grasp: str, obj: str, u: tuple[float, ...], tally: _Tally
) -> PickWitness | str:
    world, settings = cell.world, cell.settings
    if state.held_object(hand) is not None:
        return "hand-not-empty"
    resting = state.placement(obj)
    if not isinstance(resting, UprightPose):
        return "object-held"
    grasp_spec = cell.scene.grasp(cell.scene.object(obj).kind, grasp)
    yaw = yaw_from_unit(u[0]) if u else 0.0
    tcp_obj = tcp_in_object(grasp_spec, yaw)
    grasp_pose = resting.to_pose() * tcp_obj
    above = approach_pose(grasp_pose, grasp_spec.approach_distance)
    if not (world.may_reach(hand, grasp_pose) and world.may_reach(hand, above)):
        return "out-of-reach"

    segments = tally.segments(cell, state, hand)
    rng = query_rng(cell.seed, ("pick", hand, grasp, obj, tuple(u)))
    q_now = state.arm(hand)
    restarts = settings.ik_restarts
    q_grasp = world.solve_ik(hand, grasp_pose, q_now, restarts, rng, accept=segments.state_free, counter=tally.ik)
    if q_grasp is None:
        return "grasp-ik"
    q_above = world.solve_ik(hand, above, q_grasp, restarts, rng, accept=segments.state_free, counter=tally.ik)
    if q_above is None:
        return "approach-ik"
    approach_line = interpolate_cartesian(
        world, hand, q_above, grasp_pose, _line_steps(cell, above, grasp_pose), segments, tally.ik
    )
    if approach_line is None:
        return "approach-line"
    # Closing the fingers makes the object part of the hand; the closed hand
    # with the object must not touch anything else.
    held = HeldPlacement(hand, grasp, tcp_obj, finger_opening_for(grasp_spec), resting.yaw)
    grasped = state.with_arm(hand, approach_line[-1]).with_object(obj, held)
    if not tally.segments(cell, grasped, hand).state_free(approach_line[-1]):
        return "grasp-closing"
    transit = tally.path(cell, segments, q_now, q_above)
    if transit is None:
        return "transit"
    return PickWitness(
        hand=hand,
        obj=obj,
        grasp=grasp,
        grasp_yaw=yaw,
        tcp_in_object=tcp_obj,
        finger_opening=held.finger_opening,
        object_pose=resting,
        transit_path=transit.waypoints,
        approach_path=approach_line,
        counters=tally.freeze(),
    )


def apply_pick(state: GeometricState, witness: PickWitness) -> GeometricState:
    """is-picked: the arm is at the grasp configuration, the object in hand."""
    held = HeldPlacement(
        witness.hand, witness.grasp, witness.tcp_in_object, witness.finger_opening, witness.object_pose.yaw
    )
    return state.with_arm(witness.hand, witness.grasp_configuration).with_object(witness.obj, held)


# -- place ----------------------------------------------------------------------


def plan_place(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    region: str,
    obj: str,
    u: tuple[float, ...],
    stats: PrimitiveStats | None = None,
) -> PlaceWitness | None:
    """can-move-place(hand, region, obj) at the spot u[0], u[1] of the region
    (and heading u[2] * 2*pi if given; else the heading it was picked at)."""
    return _evaluate(stats, lambda tally: _plan_place(cell, state, hand, region, obj, u, tally))


def _plan_place(
    cell: Workcell, state: GeometricState, hand: str, region: str, obj: str, u: tuple[float, ...], tally: _Tally
) -> PlaceWitness | str:
    world, settings, scene = cell.world, cell.settings, cell.scene
    if len(u) < 2:
        raise ValueError(f"plan_place needs u = (x, y[, yaw]) in [0, 1]; got {u!r}")
    held = state.placement(obj)
    if not isinstance(held, HeldPlacement) or held.hand != hand:
        return "not-held"
    obj_spec, region_spec = scene.object(obj), scene.region(region)
    yaw = yaw_from_unit(u[2]) if len(u) > 2 else held.resting_yaw
    target = pose_in_region(region_spec, obj_spec, u[0], u[1], yaw)
    if target is None:
        return "region-too-small"
    if not region_spec.contains_disc(target.x, target.y, obj_spec.radius):
        return "outside-region"
    if overlapping_object(scene, state, obj_spec, target) is not None:
        return "object-overlap"
    place_pose = target.to_pose() * held.tcp_in_object
    grasp_spec = scene.grasp(obj_spec.kind, held.grasp_name)
    above = approach_pose(place_pose, grasp_spec.approach_distance)
    if not (world.may_reach(hand, place_pose) and world.may_reach(hand, above)):
        return "out-of-reach"

    carrying = tally.segments(cell, state, hand)
    q_now = state.arm(hand)
    if not carrying.state_free(q_now):
        return "start-in-collision"
    rng = query_rng(cell.seed, ("place", hand, region, obj, tuple(u)))
    restarts = settings.ik_restarts
    q_place = world.solve_ik(hand, place_pose, q_now, restarts, rng, accept=carrying.state_free, counter=tally.ik)
    if q_place is None:
        return "place-ik"
    q_above = world.solve_ik(hand, above, q_place, restarts, rng, accept=carrying.state_free, counter=tally.ik)
    if q_above is None:
        return "approach-ik"
    descend = interpolate_cartesian(
        world, hand, q_above, place_pose, _line_steps(cell, above, place_pose), carrying, tally.ik
    )
    if descend is None:
        return "descend-line"
    # After release the fingers open and the object is an obstacle: back off
    # the way the hand came down.
    released = state.with_arm(hand, descend[-1]).with_object(obj, target)
    free_hand = tally.segments(cell, released, hand)
    retreat = tuple(reversed(descend))
    if not all(free_hand.segment_free(a, b, check_ends=True) for a, b in zip(retreat, retreat[1:])):
        return "retreat"
    here = world.tcp_pose(hand, q_now)
    lift_pose = approach_pose(here, grasp_spec.approach_distance)
    lift = interpolate_cartesian(world, hand, q_now, lift_pose, _line_steps(cell, here, lift_pose), carrying, tally.ik)
    if lift is None:
        return "lift-line"
    transit = tally.path(cell, carrying, lift[-1], q_above)
    if transit is None:
        return "transit"
    return PlaceWitness(
        hand=hand,
        obj=obj,
        region=region,
        pose=target,
        lift_path=lift,
        transit_path=transit.waypoints,
        descend_path=descend,
        retreat_path=retreat,
        counters=tally.freeze(),
    )


def apply_place(state: GeometricState, witness: PlaceWitness) -> GeometricState:
    """is-placed: the object rests at its new pose; the empty hand is just
    above it (at the end of the retreat)."""
    return state.with_arm(witness.hand, witness.final_configuration).with_object(witness.obj, witness.pose)


# -- move the hand away ---------------------------------------------------------


def plan_move_hand_away(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    obj: str,
    stats: PrimitiveStats | None = None,
) -> MoveAwayWitness | None:
    """move-hand-away(hand, obj): a collision-free path of the empty hand
    from where it is to its home configuration, up and back from the table,
    so that the other hand can reach the object from above."""
    return _evaluate(stats, lambda tally: _plan_move_hand_away(cell, state, hand, obj, tally))


def _plan_move_hand_away(
    cell: Workcell, state: GeometricState, hand: str, obj: str, tally: _Tally
) -> MoveAwayWitness | str:
    if state.held_object(hand) is not None:
        return "hand-not-empty"
    if not isinstance(state.placement(obj), UprightPose):
        return "object-held"
    segments = tally.segments(cell, state, hand)
    path = tally.path(cell, segments, state.arm(hand), cell.world.home(hand))
    if path is None:
        return "transit"
    return MoveAwayWitness(hand=hand, obj=obj, path=path.waypoints, counters=tally.freeze())


def apply_move_hand_away(state: GeometricState, witness: MoveAwayWitness) -> GeometricState:
    return state.with_arm(witness.hand, witness.final_configuration)
