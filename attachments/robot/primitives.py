"""The geometric predicates of the paper's pick/place domain, as functions.

`plan_*` evaluates a precondition (can-move-pick, can-move-place,
move-hand-away) in a geometric state for a sample u in [0, 1]^n and returns
a witness, or a `Failure` saying why this sample does not work and which
entities (hands, movable objects) are to blame; `apply_*` is the matching
effect (is-picked, is-placed, ...) and returns the successor state.

IK and straight lines are a `Deferred` part of the witness, and the
RRT-Connect transit a second stage of it: the planner computes both at once
in its chronological mode; in its informed mode it runs the first stage only
after every cheap test along the action sequence has passed, and the transits
only after every action's IK and lines have. The effects never read the
transit.

Culprits: a failure names the entities whose values decide it, so that any
state agreeing on them fails this sample too. Region and size tests blame
nothing; an overlap blames the object overlapped; reach blames the object
(its pose, or for a place its grasp); IK and straight lines blame the hand
(its configuration seeds IK and starts the line), the object, and every
entity the rejected configurations touched; a failed RRT-Connect blames
everything (its answer depends on the whole scene).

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
from dataclasses import replace
from typing import Callable, TypeVar

import numpy as np

from attachments.robot.grasping import (approach_pose, finger_opening_for, tcp_in_object, too_wide_to_straddle,
                                        yaw_from_unit)
from attachments.robot.finger_screen import SCREEN_MARGIN
from attachments.robot.meshes import scene_mesh
from attachments.robot.motion import ArmPath, SegmentChecker, interpolate_cartesian, run_rrt_connect
from attachments.robot.placement import overlapping_object, pose_in_region, pose_on_border
from attachments.robot.pose import Pose, SetDown, UprightPose
from attachments.robot.state import Configuration, GeometricState, HeldPlacement
from attachments.robot.witnesses import (MotionStats, MoveAwayWitness, PickGrip, PickWitness, PlaceSpot,
                                         PlaceWitness, PrimitiveStats, QueryCounters)
from attachments.robot.workcell import Workcell
from attachments.robot.world import IkCounter
from tamp.attachment import Deferred, Failure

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
        self.motion = MotionStats()  # how this query's paths and lines were answered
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
        self.motion.add_path(outcome.ended, outcome.tree_nodes)
        return outcome.path

    def line(self, cell: Workcell, hand: str, q_start: Configuration, start: Pose, goal: Pose,
             segments: SegmentChecker) -> tuple[Configuration, ...] | None:
        """A straight TCP line from `start` (the TCP at q_start) to `goal`, counted."""
        found = interpolate_cartesian(cell.world, hand, q_start, goal, _line_steps(cell, start, goal), segments,
                                      self.ik)
        self.motion.add_line(found is not None)
        return found

    def freeze(self) -> QueryCounters:
        return QueryCounters(
            ik_queries=self.ik.queries,
            ik_restarts=self.ik.restarts,
            rrt_nodes=self.rrt_nodes,
            collision_checks=sum(s.states_checked for s in self.segment_checkers),
            seconds=time.perf_counter() - self.started,
        )


class _Later:
    """What a plan function returns when its cheap tests passed: the partial
    witness, and the function that runs the costly tests in a given state."""

    def __init__(self, witness: object, finish: Callable[[GeometricState, _Tally], object]) -> None:
        self.witness = witness
        self.finish = finish


def _evaluate(stats: PrimitiveStats | None, plan: Callable[[_Tally], W | Failure | _Later]) -> W | Failure | Deferred:
    """Run one predicate's cheap tests; a `_Later` answer becomes a `Deferred`
    whose `finish(state)` runs the costly ones."""
    tally = _Tally()
    outcome = plan(tally)
    _record(stats, tally, outcome.witness if isinstance(outcome, _Later) else outcome, counted_call=True)
    return _deferred(stats, outcome) if isinstance(outcome, _Later) else outcome


def _deferred(stats: PrimitiveStats | None, later: _Later) -> Deferred:
    """The planner's view of a `_Later`: a finish that may leave a later stage (the transit
    after IK and lines) as another `Deferred`."""

    def finish(state: GeometricState) -> object:
        costly = _Tally()
        finished = later.finish(state, costly)
        if isinstance(finished, _Later):
            _record(stats, costly, finished.witness, counted_call=False)
            return _deferred(stats, finished)
        _record(stats, costly, finished, counted_call=False)
        return finished

    return Deferred(later.witness, finish)


def eager(outcome: object, state: GeometricState) -> object | None:
    """A checker's answer with its costly tests run at once in `state`: the
    witness, or None on failure."""
    while isinstance(outcome, Deferred):
        outcome = outcome.finish(state)
    return None if isinstance(outcome, Failure) else outcome


def _record(stats: PrimitiveStats | None, tally: _Tally, outcome: object, counted_call: bool) -> None:
    if stats is None:
        return
    counters = tally.freeze()
    stats.calls += counted_call
    stats.seconds += counters.seconds
    stats.ik_queries += counters.ik_queries
    stats.rrt_nodes += counters.rrt_nodes
    stats.collision_checks += counters.collision_checks
    stats.motion.merge(tally.motion)
    if isinstance(outcome, Failure):
        stats.failures[outcome.reason] += 1
        if not counted_call:
            stats.successes -= 1  # the deferred part failed: the call did not succeed after all
    elif counted_call:
        stats.successes += 1


def entities_hit(cell: Workcell, segments: SegmentChecker, q: Configuration | None) -> frozenset[str] | None:
    """The hands and movable objects in collision at q (for the moving hand
    of `segments`; the hand itself always); None when q is unknown."""
    if q is None:
        return None
    return frozenset({segments.context.hand}) | segments.context.colliding_entities(q)


def _blame(cell: Workcell, segments: SegmentChecker, reason: str, involved: set[str],
           rejected: list[Configuration] | None = None) -> Failure:
    """A failure of a kinematic or collision test: the entities involved plus
    whatever the configurations that were rejected touched."""
    culprits: set[str] = set(involved)
    if rejected is None:
        rejected = [segments.last_collision] if segments.last_collision is not None else []
    for q in rejected:
        hit = entities_hit(cell, segments, q)
        if hit is None:
            return Failure(reason, None)
        culprits |= hit
    return Failure(reason, frozenset(culprits))


class _Rejections:
    """An IK `accept` test that remembers the configurations it rejected."""

    def __init__(self, segments: SegmentChecker) -> None:
        self.segments = segments
        self.rejected: list[Configuration] = []

    def __call__(self, q: Configuration) -> bool:
        if self.segments.state_free(q):
            return True
        self.rejected.append(tuple(q))
        return False


def _line_steps(cell: Workcell, a: Pose, b: Pose) -> int:
    return max(1, math.ceil(math.dist(a.position, b.position) / cell.settings.cartesian_step))


# -- pick -----------------------------------------------------------------------


def check_pick(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    grasp: str,
    obj: str,
    u: tuple[float, ...],
    stats: PrimitiveStats | None = None,
    ik_seed: Configuration | None = None,
) -> Failure | Deferred:
    """can-move-pick(hand, grasp, obj) for the grasp yaw u[0] * 2*pi: the
    cheap tests now, IK, lines and the transit path in `finish(state)`.  IK at the
    grasp starts from `ik_seed` if given (else from where the arm is)."""
    return _evaluate(stats, lambda tally: _plan_pick(cell, state, hand, grasp, obj, u, tally, ik_seed))


def plan_pick(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    grasp: str,
    obj: str,
    u: tuple[float, ...],
    stats: PrimitiveStats | None = None,
) -> PickWitness | None:
    """`check_pick` with its costly tests run at once: the witness, or None."""
    return eager(check_pick(cell, state, hand, grasp, obj, u, stats), state)


def _plan_pick(
    cell: Workcell, state: GeometricState, hand: str, grasp: str, obj: str, u: tuple[float, ...], tally: _Tally,
    ik_seed: Configuration | None = None,
) -> Failure | _Later:
    world = cell.world
    holding = state.held_object(hand)
    if holding is not None:
        return Failure("hand-not-empty", frozenset({holding}))
    resting = state.placement(obj)
    if not isinstance(resting, UprightPose):
        return Failure("object-held", frozenset({obj}))
    grasp_spec = cell.scene.grasp(cell.scene.object(obj).kind, grasp)
    yaw = yaw_from_unit(u[0]) if u else 0.0
    tcp_obj = tcp_in_object(grasp_spec, yaw)
    grasp_pose = resting.to_pose() * tcp_obj
    above = approach_pose(grasp_pose, grasp_spec.approach_distance)
    if not (world.may_reach(hand, grasp_pose) and world.may_reach(hand, above)):
        return Failure("out-of-reach", frozenset({obj}))
    obj_spec = cell.scene.object(obj)
    if obj_spec.mesh_path is not None and too_wide_to_straddle(
            scene_mesh(obj_spec.mesh_path), tcp_obj, 2.0 * (world.finger_open + cell.scene.robot.finger_offset),
            SCREEN_MARGIN):
        return Failure("too-wide-at-this-angle", frozenset())  # the object's shape and the sample alone
    blocker = cell.finger_screen.blocking_object(state, hand, grasp_pose, world.finger_open, obj)
    if blocker is not None:  # the open gripper cuts into a neighbour: IK at the grasp pose fails
        return Failure("fingers-blocked", frozenset({obj, blocker}))
    grip = PickGrip(hand, obj, grasp, yaw, tcp_obj, finger_opening_for(grasp_spec, cell.scene.robot.finger_offset), resting)

    def finish(real: GeometricState, costly: _Tally) -> _Later | Failure:
        return _finish_pick(cell, real, grip, grasp_pose, above, u, costly, ik_seed)

    return _Later(grip, finish)


def _finish_pick(
    cell: Workcell, state: GeometricState, grip: PickGrip, grasp_pose: Pose, above: Pose, u: tuple[float, ...],
    tally: _Tally, ik_seed: Configuration | None = None,
) -> _Later | Failure:
    world, settings, hand, obj = cell.world, cell.settings, grip.hand, grip.obj
    involved = {hand, obj}
    segments = tally.segments(cell, state, hand)
    rng = query_rng(cell.seed, ("pick", hand, grip.grasp, obj, tuple(u)))
    q_now = state.arm(hand)
    restarts = settings.ik_restarts
    accept = _Rejections(segments)
    q_grasp = world.solve_ik(hand, grasp_pose, q_now if ik_seed is None else ik_seed, restarts, rng, accept=accept,
                             counter=tally.ik)
    if q_grasp is None:
        return _blame(cell, segments, "grasp-ik", involved, accept.rejected)
    q_above = world.solve_ik(hand, above, q_grasp, restarts, rng, accept=accept, counter=tally.ik)
    if q_above is None:
        return _blame(cell, segments, "approach-ik", involved, accept.rejected)
    approach_line = tally.line(cell, hand, q_above, above, grasp_pose, segments)
    if approach_line is None:
        return _blame(cell, segments, "approach-line", involved)
    # Closing the fingers makes the object part of the hand; the closed hand
    # with the object must not touch anything else.
    held = HeldPlacement(hand, grip.grasp, grip.tcp_in_object, grip.finger_opening, grip.object_pose.yaw,
                         grip.grasp_yaw)
    grasped = state.with_arm(hand, approach_line[-1]).with_object(obj, held)
    closed = tally.segments(cell, grasped, hand)
    if not closed.state_free(approach_line[-1]):
        return _blame(cell, closed, "grasp-closing", involved, [approach_line[-1]])
    witness = PickWitness(
        hand=hand,
        obj=obj,
        grasp=grip.grasp,
        grasp_yaw=grip.grasp_yaw,
        tcp_in_object=grip.tcp_in_object,
        finger_opening=grip.finger_opening,
        object_pose=grip.object_pose,
        transit_path=(),
        approach_path=approach_line,
        counters=tally.freeze(),
    )
    return _transit_later(cell, witness, hand, q_above)


def _transit_later(cell: Workcell, witness: PickWitness | PlaceWitness, hand: str, q_goal: Configuration,
                   start: Configuration | None = None) -> _Later:
    """The last and costliest stage of a pick or place, RRT-Connect to the approach
    configuration, left for after every action's IK and lines have passed; ``start``
    defaults to the arm's configuration in the state."""

    def finish(state: GeometricState, tally: _Tally) -> PickWitness | PlaceWitness | Failure:
        segments = tally.segments(cell, state, hand)
        transit = tally.path(cell, segments, state.arm(hand) if start is None else start, q_goal)
        if transit is None:
            return Failure("transit", None)
        return replace(witness, transit_path=transit.waypoints, counters=witness.counters + tally.freeze())

    return _Later(witness, finish)


def apply_pick(state: GeometricState, witness: PickWitness | PickGrip) -> GeometricState:
    """is-picked: the object in hand; with the full witness also the arm at the
    grasp configuration (a partial one leaves the arm unsettled)."""
    held = HeldPlacement(
        witness.hand, witness.grasp, witness.tcp_in_object, witness.finger_opening, witness.object_pose.yaw,
        witness.grasp_yaw,
    )
    state = state.with_object(witness.obj, held)
    if isinstance(witness, PickWitness):
        state = state.with_arm(witness.hand, witness.grasp_configuration)
    return state


# -- place ----------------------------------------------------------------------


def check_place(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    region: str,
    obj: str,
    u: tuple[float, ...],
    stats: PrimitiveStats | None = None,
    border: float | None = None,
) -> Failure | Deferred:
    """can-move-place(hand, region, obj) at the spot u[0], u[1] of the region
    (and heading u[2] * 2*pi if given; else the object's heading in the scene), or, with
    `border`, at that fraction of the way round the region's border: region, overlap and
    reach now, IK, lines and the transit in `finish(state)`."""
    return _evaluate(stats, lambda tally: _plan_place(cell, state, hand, region, obj, u, tally, border))


def plan_place(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    region: str,
    obj: str,
    u: tuple[float, ...],
    stats: PrimitiveStats | None = None,
) -> PlaceWitness | None:
    """`check_place` with its costly tests run at once: the witness, or None."""
    return eager(check_place(cell, state, hand, region, obj, u, stats), state)


def _plan_place(
    cell: Workcell, state: GeometricState, hand: str, region: str, obj: str, u: tuple[float, ...], tally: _Tally,
    border: float | None = None,
) -> Failure | _Later:
    scene = cell.scene
    if len(u) < 2:
        raise ValueError(f"plan_place needs u = (x, y[, yaw]) in [0, 1]; got {u!r}")
    if not _held_by(state, obj, hand):
        return Failure("not-held", frozenset({obj}))
    obj_spec, region_spec = scene.object(obj), scene.region(region)
    # Objects are put down with the heading they have in the scene (picks
    # and places never turn them), so the pose depends on the sample alone.
    yaw = yaw_from_unit(u[2]) if len(u) > 2 else obj_spec.initial_pose.yaw
    if border is None:
        target = pose_in_region(region_spec, obj_spec, u[0], u[1], yaw)
    else:
        target = pose_on_border(region_spec, obj_spec, border, yaw)
    if target is None:
        return Failure("region-too-small", frozenset())
    if not region_spec.contains_disc(target.x, target.y, obj_spec.radius):
        return Failure("outside-region", frozenset())
    return _plan_place_at(cell, state, hand, region, obj, target, u, tally)


def _held_by(state: GeometricState, obj: str, hand: str) -> bool:
    held = state.placement(obj)
    return isinstance(held, HeldPlacement) and held.hand == hand


def check_place_at(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    label: str,
    obj: str,
    target: UprightPose,
    u: tuple[float, ...],
    stats: PrimitiveStats | None = None,
) -> Failure | Deferred:
    """can-move-place for a pose chosen by the caller (on a support region of another
    object, say), reported under `label`: the tests of `check_place` after the sampling."""

    def plan(tally: _Tally) -> Failure | _Later:
        if not _held_by(state, obj, hand):
            return Failure("not-held", frozenset({obj}))
        return _plan_place_at(cell, state, hand, label, obj, target, u, tally)

    return _evaluate(stats, plan)


def _plan_place_at(
    cell: Workcell, state: GeometricState, hand: str, region: str, obj: str, target: UprightPose,
    u: tuple[float, ...], tally: _Tally,
) -> Failure | _Later:
    """The tests of a place at `target` (the object is held by `hand`), cheapest first."""
    world, scene = cell.world, cell.scene
    held = state.placement(obj)
    assert isinstance(held, HeldPlacement)
    obj_spec = scene.object(obj)
    other = overlapping_object(scene, state, obj_spec, target)
    if other is not None:
        return Failure("object-overlap", frozenset({other}))
    place_pose = target.to_pose() * held.tcp_in_object
    grasp_spec = scene.grasp(obj_spec.kind, held.grasp_name)
    above = approach_pose(place_pose, grasp_spec.approach_distance)
    if not (world.may_reach(hand, place_pose) and world.may_reach(hand, above)):
        return Failure("out-of-reach", frozenset({obj}))
    # The gripper holding the object, then opened to let go, at the ideal place pose: cutting
    # into a neighbour means that IK there, or the retreat, fails whatever the arm does.
    blocker = cell.finger_screen.blocking_object(state, hand, place_pose, held.finger_opening, obj)
    if blocker is not None:
        return Failure("fingers-blocked", frozenset({obj, blocker}))
    blocker = cell.finger_screen.blocking_object(state, hand, place_pose, world.finger_open, obj)
    if blocker is not None:
        return Failure("fingers-blocked-on-release", frozenset({obj, blocker}))
    spot = PlaceSpot(hand, obj, region, target)

    def finish(real: GeometricState, costly: _Tally) -> _Later | Failure:
        return _finish_place(cell, real, spot, place_pose, above, grasp_spec.approach_distance, u, costly)

    return _Later(spot, finish)


def _finish_place(
    cell: Workcell, state: GeometricState, spot: PlaceSpot, place_pose: Pose, above: Pose, approach_distance: float,
    u: tuple[float, ...], tally: _Tally,
) -> _Later | Failure:
    world, settings, hand, obj, target = cell.world, cell.settings, spot.hand, spot.obj, spot.pose
    involved = {hand, obj}
    carrying = tally.segments(cell, state, hand)
    q_now = state.arm(hand)
    if not carrying.state_free(q_now):
        return _blame(cell, carrying, "start-in-collision", involved, [q_now])
    rng = query_rng(cell.seed, ("place", hand, spot.region, obj, tuple(u)))
    restarts = settings.ik_restarts
    accept = _Rejections(carrying)
    q_place = world.solve_ik(hand, place_pose, q_now, restarts, rng, accept=accept, counter=tally.ik)
    if q_place is None:
        return _blame(cell, carrying, "place-ik", involved, accept.rejected)
    q_above = world.solve_ik(hand, above, q_place, restarts, rng, accept=accept, counter=tally.ik)
    if q_above is None:
        return _blame(cell, carrying, "approach-ik", involved, accept.rejected)
    descend = tally.line(cell, hand, q_above, above, place_pose, carrying)
    if descend is None:
        return _blame(cell, carrying, "descend-line", involved)
    # After release the fingers open and the object is an obstacle: back off
    # the way the hand came down.
    released = state.with_arm(hand, descend[-1]).with_object(obj, target)
    free_hand = tally.segments(cell, released, hand)
    retreat = tuple(reversed(descend))
    retreat_free = all(free_hand.segment_free(a, b, check_ends=True) for a, b in zip(retreat, retreat[1:]))
    tally.motion.add_line(retreat_free)  # the descent's line again, with the object released
    if not retreat_free:
        return _blame(cell, free_hand, "retreat", involved)
    here = world.tcp_pose(hand, q_now)
    lift_pose = approach_pose(here, approach_distance)
    lift = tally.line(cell, hand, q_now, here, lift_pose, carrying)
    if lift is None:
        return _blame(cell, carrying, "lift-line", involved)
    witness = PlaceWitness(
        hand=hand,
        obj=obj,
        region=spot.region,
        pose=target,
        lift_path=lift,
        transit_path=(),
        descend_path=descend,
        retreat_path=retreat,
        counters=tally.freeze(),
    )
    return _transit_later(cell, witness, hand, q_above, start=lift[-1])


def apply_place(state: GeometricState, witness: PlaceWitness | PlaceSpot) -> GeometricState:
    """is-placed: the object rests at its new pose; with the full witness the
    empty hand is just above it (at the end of the retreat).  The pose keeps the grasp
    that set it down (`UprightPose.set_down_by`)."""
    held = state.placement(witness.obj)
    pose = witness.pose
    if isinstance(held, HeldPlacement):
        configuration = witness.place_configuration if isinstance(witness, PlaceWitness) else None
        pose = replace(pose, set_down_by=SetDown(held.hand, held.grasp_name, held.grasp_yaw, configuration))
    state = state.with_object(witness.obj, pose)
    if isinstance(witness, PlaceWitness):
        state = state.with_arm(witness.hand, witness.final_configuration)
    return state


# -- move the hand away ---------------------------------------------------------


def check_move_hand_away(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    obj: str,
    stats: PrimitiveStats | None = None,
) -> Failure | Deferred:
    """move-hand-away(hand, obj): a collision-free path of the empty hand
    from where it is to its home configuration, up and back from the table,
    so that the other hand can reach the object from above (the path in
    `finish(state)`)."""
    return _evaluate(stats, lambda tally: _plan_move_hand_away(cell, state, hand, obj, tally))


def plan_move_hand_away(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    obj: str,
    stats: PrimitiveStats | None = None,
) -> MoveAwayWitness | None:
    """`check_move_hand_away` with its path planned at once: the witness, or None."""
    return eager(check_move_hand_away(cell, state, hand, obj, stats), state)


def _plan_move_hand_away(
    cell: Workcell, state: GeometricState, hand: str, obj: str, tally: _Tally
) -> Failure | _Later:
    holding = state.held_object(hand)
    if holding is not None:
        return Failure("hand-not-empty", frozenset({holding}))
    if not isinstance(state.placement(obj), UprightPose):
        return Failure("object-held", frozenset({obj}))
    return _plan_home(cell, hand, obj, tally)


def check_go_home(
    cell: Workcell,
    state: GeometricState,
    hand: str,
    stats: PrimitiveStats | None = None,
) -> Failure | Deferred:
    """A collision-free path of `hand`, and of whatever it holds, from where it is to its
    home configuration: the arms are home before the base drives (`driving`).  The
    witness's `obj` is the object held, or ""."""
    return _evaluate(stats, lambda tally: _plan_home(cell, hand, state.held_object(hand) or "", tally))


def _plan_home(cell: Workcell, hand: str, obj: str, tally: _Tally) -> _Later:
    home = cell.world.home(hand)
    partial = MoveAwayWitness(hand=hand, obj=obj, path=(home,), counters=QueryCounters())

    def finish(real: GeometricState, costly: _Tally) -> MoveAwayWitness | Failure:
        segments = costly.segments(cell, real, hand)
        path = costly.path(cell, segments, real.arm(hand), home)
        if path is None:
            return Failure("transit", None)
        return MoveAwayWitness(hand=hand, obj=obj, path=path.waypoints, counters=costly.freeze())

    return _Later(partial, finish)


def apply_move_hand_away(state: GeometricState, witness: MoveAwayWitness) -> GeometricState:
    return state.with_arm(witness.hand, witness.final_configuration)
