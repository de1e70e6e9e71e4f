"""Passing a held object to the other arm inside a put, when the arm holding it cannot reach
where it goes.

The RA-L 2018 benchmark domains have one robot with one `arm-empty` fact: which arm holds
a block is geometry, not a fact.  With two Pandas that reach different places (the
blocksworld's blue tray only the left one, the red tray only the right one), a block
from one tray can reach the other only through the hands of both arms.  Symbolically that
would be a put and a pick that return to the same state ("holding b"), which a search that
keeps its path free of repeated states never takes; so the put does it itself: the arm
holding the object sets it down on a free spot of a fixed surface both arms reach, goes
home, the other arm picks it there, puts it where it goes and goes home.  The robot
program gets every one of these motions.

It is tried only when the holding arm's reach test fails for the target (a cheap test,
`RobotWorld.may_reach`), so a put the holding arm might do costs nothing more.  The
sample's dimensions after the put's own choose the exchange: u[0] the fixed support
region and, with u[1], u[2], the spot, u[3] the heading there, u[4] the receiving grasp.
Spots are tried in a Halton sequence turned by that sample (Cranley-Patterson rotation)
until one passes every cheap test of the five motions.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from attachments.robot.grasping import grasp_width, tcp_in_object, yaw_from_unit
from attachments.robot.meshes import scene_mesh
from attachments.robot.placement import target_on_support
from attachments.robot.pose import UprightPose
from attachments.robot.primitives import (apply_move_hand_away, apply_pick, apply_place, check_move_hand_away,
                                          check_pick, check_place_at)
from attachments.robot.state import GeometricState
from attachments.robot.witnesses import (MoveAwayWitness, PickGrip, PickWitness, PlaceSpot, PlaceWitness,
                                         PrimitiveStats)
from attachments.robot.workcell import Workcell
from tamp.attachment import Deferred, Failure
from tamp.sampling import halton

HANDOVER_SAMPLE_DIMENSIONS = 5  # region and spot (3), heading, receiving grasp angle
EXCHANGE_SPOTS = 24  # spots tried per sample before the handover is given up
GRASP_ANGLES = 8  # receiving grasp angles tried per spot, narrowest grasp first

Part = PickWitness | PickGrip | PlaceWitness | PlaceSpot | MoveAwayWitness


def apply_parts(state: GeometricState, parts: Sequence[Part]) -> GeometricState:
    """The state after a sequence of pick, place and move-away witnesses (full or partial)."""
    for part in parts:
        if isinstance(part, (PickWitness, PickGrip)):
            state = apply_pick(state, part)
        elif isinstance(part, (PlaceWitness, PlaceSpot)):
            state = apply_place(state, part)
        else:
            state = apply_move_hand_away(state, part)
    return state


def home_blocker(cell: Workcell, state: GeometricState, hand: str, obj: str, target: UprightPose,
                 under: Callable[[], frozenset[str]]) -> Failure | None:
    """A put's arm goes home after it: the failure, at once, if the object at `target` is in
    the way of that home (a stack built in front of the arm's base).  It blames what is hit
    and `under()`, what the target rests on (asked only then): moving the stack's base is
    what frees it."""
    home = cell.world.home(hand)
    context = cell.checker.context(state.with_object(obj, target).with_arm(hand, home), hand)
    if not context.in_collision(home):
        return None
    return Failure("home-blocked", context.colliding_entities(home) | under() | {hand, obj})


def other_empty_hand(cell: Workcell, state: GeometricState, hand: str) -> str | None:
    """An empty arm other than `hand`, if the robot has one."""
    return next((other for other in cell.scene.robot.hands
                 if other != hand and state.held_object(other) is None), None)


def check_handover_put(cell: Workcell, state: GeometricState, hand: str, receiver: str, owner: str, obj: str,
                       target: UprightPose, u: tuple[float, ...], stats: PrimitiveStats | None = None,
                       under: Callable[[], frozenset[str]] = frozenset) -> Failure | Deferred:
    """`hand` sets `obj` down on a spot both arms reach, `receiver` takes it from there and
    puts it at `target` on `owner` (the module docstring); u: this part's sample; `under`:
    what the target rests on (`home_blocker`)."""
    scene = cell.scene
    exchange_supports = [support for mesh in scene.fixed_meshes for support in scene.supports_of(mesh.name)]
    if not exchange_supports:
        return Failure("no-exchange-surface", frozenset())
    u = tuple(u) + (0.5,) * (HANDOVER_SAMPLE_DIMENSIONS - len(u))
    if not _may_take_to(cell, receiver, obj, target):
        return Failure("out-of-reach", frozenset({obj}))
    # The receiver goes home last, with the first arm home too, wherever the exchange was.
    blocked = home_blocker(cell, state.with_arm(hand, cell.world.home(hand)), receiver, obj, target, under)
    if blocked is not None:
        return blocked
    last: Failure = Failure("no-exchange-spot", frozenset({obj}))
    for k in range(EXCHANGE_SPOTS):
        point = tuple((a + b) % 1.0 for a, b in zip(halton(k + 1, 4), u[:4]))
        index = min(int(point[0] * len(exchange_supports)), len(exchange_supports) - 1)
        support = exchange_supports[index]
        owner_pose = scene.fixed_mesh(support.owner).pose
        spot = target_on_support(support, owner_pose, (0.0, 0.0, point[3], point[1], point[2]))
        steps = _cheap_steps(cell, state, hand, receiver, support.owner, owner, obj, spot, target, u, stats)
        if isinstance(steps, Deferred):
            return steps
        last = steps
    return last


def _may_take_to(cell: Workcell, receiver: str, obj: str, target: UprightPose) -> bool:
    """Whether the receiver's reach test passes at `target` for one of its grasp angles."""
    grasps = cell.scene.grasps_for(cell.scene.object(obj).kind)
    pose = target.to_pose()
    return any(cell.world.may_reach(receiver, pose * tcp_in_object(grasp, yaw_from_unit(i / GRASP_ANGLES)))
               for grasp in grasps for i in range(GRASP_ANGLES))


def _cheap_steps(cell: Workcell, state: GeometricState, hand: str, receiver: str, exchange: str, owner: str,
                 obj: str, spot: UprightPose, target: UprightPose, u: tuple[float, ...],
                 stats: PrimitiveStats | None) -> Failure | Deferred:
    """The five motions' cheap tests for one exchange spot, each in the state after the
    ones before; the Deferred that runs their costly stages in order."""
    key = (1.0, 0.0) + tuple(u)  # keys the IK's random restarts apart from the direct put's
    down = check_place_at(cell, state, hand, exchange, obj, spot, key, stats)
    if isinstance(down, Failure):
        return down
    after_down = apply_place(state, down.witness)
    home = check_move_hand_away(cell, after_down, hand, obj, stats)
    if isinstance(home, Failure):
        return home
    exchanged = apply_move_hand_away(after_down, home.witness)
    take = _receiving_pick(cell, exchanged, receiver, obj, u[4], stats)
    if isinstance(take, Failure):
        return take
    put = check_place_at(cell, apply_pick(exchanged, take.witness), receiver, owner, obj, target, key, stats)
    if isinstance(put, Failure):
        return put
    away = check_move_hand_away(cell, apply_place(apply_pick(exchanged, take.witness), put.witness), receiver,
                                obj, stats)
    if isinstance(away, Failure):
        return away
    return in_sequence([down, home, take, put, away], late=(False, True, False, False, True))


def _receiving_pick(cell: Workcell, state: GeometricState, receiver: str, obj: str, u: float,
                    stats: PrimitiveStats | None) -> Failure | Deferred:
    """The receiver's pick at the exchange spot: GRASP_ANGLES angles turned by u, the
    narrowest grasp first (a cube across its faces), the first that passes the cheap tests."""
    scene = cell.scene
    spec = scene.object(obj)
    grasps = scene.grasps_for(spec.kind)
    if not grasps:
        return Failure("no-grasp", frozenset())
    grasp = grasps[0]
    angles = [(u + i / GRASP_ANGLES) % 1.0 for i in range(GRASP_ANGLES)]
    if spec.mesh_path is not None:
        mesh = scene_mesh(spec.mesh_path)
        angles.sort(key=lambda a: round(grasp_width(mesh, tcp_in_object(grasp, yaw_from_unit(a))), 3))
    last: Failure = Failure("no-grasp", frozenset())
    for angle in angles:
        pick = check_pick(cell, state, receiver, grasp.name, obj, (angle,), stats)
        if isinstance(pick, Deferred):
            return pick
        last = pick
    return last


def in_sequence(steps: Sequence[Deferred], late: Sequence[bool]) -> Deferred:
    """Motions one after the other as one witness: the flat tuple of their witnesses.

    Their first stages (IK and straight lines) run first, in order, each in the state after
    the ones before; then, in a second stage, what is left of each (the transits) and the
    steps marked `late` (a path home has no cheap stage), in order in the real state: as
    for a single motion, a sequence whose IK fails somewhere pays for no path."""

    def first_stage(state: GeometricState) -> Failure | Deferred | None:
        done: list[object] = []
        for step, is_late in zip(steps, late):
            outcome = step if is_late else step.finish(state)
            if outcome is None or isinstance(outcome, Failure):
                return outcome
            done.append(outcome)
            state = apply_parts(state, [_partial(outcome)])
        return Deferred(tuple(_partial(outcome) for outcome in done), lambda real: _last_stage(real, done))

    return Deferred(tuple(step.witness for step in steps), first_stage)


def _partial(outcome: object) -> Part:
    return outcome.witness if isinstance(outcome, Deferred) else outcome  # type: ignore[return-value]


def _last_stage(state: GeometricState, stages: list[object]) -> Failure | tuple[Part, ...] | None:
    witnesses: list[Part] = []
    for outcome in stages:
        while isinstance(outcome, Deferred):
            outcome = outcome.finish(state)
        if outcome is None or isinstance(outcome, Failure):
            return outcome
        witnesses.append(outcome)  # type: ignore[arg-type]
        state = apply_parts(state, [outcome])  # type: ignore[list-item]
    return tuple(witnesses)
