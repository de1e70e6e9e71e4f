"""Moving an object onto a support in one action: a pick, then a place on a support
region of another body (the RA-L 2018 benchmarks' ``move``, Hanoi's ``move ?disc ?from
?to``).

The benchmark domains have one action per move, not pick and place apart, so the
predicate chains the two primitives of `primitives`: the pick's cheap tests, then the
place's in the state with the object in hand; the deferred part runs the pick's IK and
lines, then the place's in the state after the pick, and last both transits.  The sample
u chooses everything: u[0] the arm, u[1] the grasp template and angle, u[2] the support
region and the placement angle about its z, u[3], u[4] the spot on a rectangle (unused on
a point).  With several templates or regions one sample dimension picks one and the
angle within it (`choose`).

Supports (`scene.SupportSpec`) are given in their owner's frame: a movable owner carries
its supports along (a disc on a disc), a static one stays put.  An object something rests
on is not moved (`resting_on`): the stack would have to move with it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TypeVar

from attachments.robot.driving import after_drive, drive_then, station_for
from attachments.robot.grasping import grasp_width, tcp_in_object, yaw_from_unit
from attachments.robot.handover import Part, apply_parts, check_handover_put, home_blocker, other_empty_hand
from attachments.robot.meshes import scene_mesh
from attachments.robot.pose import Pose, UprightPose
from attachments.robot.primitives import (apply_move_hand_away, apply_pick, apply_place, check_move_hand_away,
                                          check_pick, check_place_at)
from attachments.robot.placement import target_on_support
from attachments.robot.scene import GraspSpec, Scene, SupportSpec
from attachments.robot.state import GeometricState
from attachments.robot.witnesses import (MoveAwayWitness, PickGrip, PickWitness, PlaceSpot, PlaceWitness,
                                         PrimitiveStats)
from attachments.robot.workcell import Workcell
from tamp.attachment import Deferred, Failure

T = TypeVar("T")

MOVE_SAMPLE_DIMENSIONS = 5
# An object rests on a support when its frame is this close to the support's plane: the
# benchmark's blocksworld files print each block 5 mm above the one below.
RESTING_TOLERANCE = 0.01

MoveWitness = tuple[PickWitness, PlaceWitness]  # what the robot program reads: a pick, then a place
MoveSpot = tuple[PickGrip, PlaceSpot]  # the cheap tests' part of it
PutWitness = tuple[PlaceWitness, MoveAwayWitness]  # a put: the place, then the empty arm home


def support_pose(scene: Scene, state: GeometricState, owner: str) -> Pose | None:
    """Where the owner of a support is: a static mesh's pose, a resting object's pose;
    None while it is held."""
    if owner in {spec.name for spec in scene.fixed_meshes}:
        return scene.fixed_mesh(owner).pose
    placement = state.placement(owner)
    return placement.to_pose() if isinstance(placement, UprightPose) else None


def resting_on(scene: Scene, state: GeometricState, owner: str) -> tuple[str, ...]:
    """The resting objects whose frames lie on one of `owner`'s support regions."""
    pose = support_pose(scene, state, owner)
    if pose is None:
        return ()
    inverse = pose.inverse()
    found = []
    for name, placement in state.resting_objects():
        if name == owner:
            continue
        point = inverse.transform_point(placement.to_pose().position)
        if any(support.holds(point, RESTING_TOLERANCE) for support in scene.supports_of(owner)):
            found.append(name)
    return tuple(found)


def support_chain(scene: Scene, state: GeometricState, owner: str) -> frozenset[str]:
    """`owner` and the movable objects under it down to a fixed body: what decides where
    something put on `owner` ends up."""
    movable = {spec.name for spec in scene.objects}
    chain: set[str] = set()
    current: str | None = owner
    while current in movable and current not in chain:
        chain.add(current)
        current = next((other for other in movable - chain if current in resting_on(scene, state, other)), None)
    return frozenset(chain)


def choose(options: Sequence[T], u: float) -> tuple[T, float]:
    """One of `options` by a sample u in [0, 1), and what is left of u to sample within it:
    u picks option floor(u * n), and u * n - floor(u * n) is again in [0, 1).  With one
    option, (that option, u): several grasp templates or support regions share a sample
    dimension with the angle or spot they leave free."""
    count = len(options)
    index = min(int(u * count), count - 1)
    return options[index], u * count - index


def hand_for(cell: Workcell, u: float, points: tuple[tuple[float, float, float], ...],
             among: list[str] | None = None) -> str:
    """The arm u picks (of `among`, else all): the arms ordered by their shoulders' summed
    distance to `points` (the object and where it goes), so that the first samples try the
    nearer arm."""
    hands = sorted(cell.scene.robot.hands if among is None else among,
                   key=lambda hand: sum(math.dist(_shoulder(cell, hand), point) for point in points))
    return hands[min(int(u * len(hands)), len(hands) - 1)]


def _shoulder(cell: Workcell, hand: str) -> tuple[float, float, float]:
    reach = cell.world.arms[hand].reach
    return reach.shoulder if reach is not None else cell.world.arms[hand].base.position


def _pickable(scene: Scene, state: GeometricState, obj: str) -> Failure | tuple[UprightPose, tuple[GraspSpec, ...]]:
    """Where `obj` rests and its grasps, if it can be picked: nothing resting on it."""
    above = resting_on(scene, state, obj)
    if above:
        return Failure("not-clear", frozenset(above))
    resting = state.placement(obj)
    if not isinstance(resting, UprightPose):
        return Failure("object-held", frozenset({obj}))
    grasps = scene.grasps_for(scene.object(obj).kind)
    if not grasps:
        return Failure("no-grasp", frozenset())
    return resting, tuple(grasps)


def _destination(scene: Scene, state: GeometricState, obj: str,
                 owner: str) -> Failure | tuple[tuple[SupportSpec, ...], Pose]:
    """`owner`'s support regions and where it is, if `obj` can be put there."""
    if obj == owner:
        return Failure("onto-itself", frozenset())
    supports = scene.supports_of(owner)
    if not supports:
        return Failure("no-support", frozenset())
    owner_pose = support_pose(scene, state, owner)
    if owner_pose is None:
        return Failure("support-held", frozenset({owner}))
    return tuple(supports), owner_pose


def check_move(cell: Workcell, state: GeometricState, obj: str, owner: str, u: tuple[float, ...],
               stats: PrimitiveStats | None = None) -> Failure | Deferred:
    """Pick `obj` and put it on a support region of `owner` (the module docstring)."""
    destination = _destination(cell.scene, state, obj, owner)
    if isinstance(destination, Failure):
        return destination
    supports, owner_pose = destination
    source = _pickable(cell.scene, state, obj)
    if isinstance(source, Failure):
        return source
    resting, grasps = source
    grasp, grasp_angle = choose(grasps, u[1])
    support, place_angle = choose(supports, u[2])
    spot = target_on_support(support, owner_pose, (0.0, 0.0, 0.0) + tuple(u[3:]))
    here, there = (resting.x, resting.y, resting.z), (spot.x, spot.y, spot.z)
    if station_for(cell.scene, here) != state.station or station_for(cell.scene, there) != state.station:
        return Failure("base-elsewhere", frozenset())  # a move has no drive: use pick and put apart
    hand = hand_for(cell, u[0], (here, there))
    target = target_on_support(support, owner_pose, (u[0], u[1], place_angle) + tuple(u[3:]))
    # Where the object goes is known before the pick: a spot it cannot take blames only what is there.
    other = cell.overlap_screen.overlapping_object(state, obj, target)
    if other is not None:
        return Failure("object-overlap", frozenset({other}))
    pick = check_pick(cell, state, hand, grasp.name, obj, (grasp_angle,), stats)
    if isinstance(pick, Failure):
        return pick
    assert isinstance(pick, Deferred)
    place = check_place_at(cell, apply_pick(state, pick.witness), hand, owner, obj, target, u, stats)
    if isinstance(place, Failure):
        return place
    assert isinstance(place, Deferred)
    return Deferred((pick.witness, place.witness), lambda real: _finish(real, pick, place))


def _finish(state: GeometricState, pick: Deferred, place: Deferred) -> Failure | Deferred:
    """The pick's IK and lines in `state`, the place's in the state after the pick; then
    (a second stage) both transits."""
    picked = pick.finish(state)
    if not isinstance(picked, Deferred):
        return picked
    placed = place.finish(apply_pick(state, picked.witness))
    if not isinstance(placed, Deferred):
        return placed
    return _both_last_stages(picked, placed, apply_pick)


def _both_last_stages(first: Deferred, second: Deferred,
                      after_first: Callable[[GeometricState, object], GeometricState]) -> Deferred:
    """One more stage: `first`'s last part in the state it really happens in, then
    `second`'s in the state after it (`after_first`); the pair of witnesses."""

    def finish(real: GeometricState) -> Failure | tuple[object, object]:
        first_done = first.finish(real)
        if isinstance(first_done, Failure):
            return first_done
        second_done = second.finish(after_first(real, first_done))
        if isinstance(second_done, Failure):
            return second_done
        return (first_done, second_done)

    return Deferred((first.witness, second.witness), finish)


def apply_move(state: GeometricState, witness: MoveWitness | MoveSpot) -> GeometricState:
    """The object rests at its new pose; with the full witness the arm is where the
    place left it (above the object), else where it was."""
    pick, place = witness
    return apply_place(apply_pick(state, pick), place)


# --- pick and place apart (the RA-L blocksworld's pickup / unstack, putdown / stack) -------

PICK_UP_SAMPLE_DIMENSIONS = 2  # u[0] the arm, u[1] the grasp angle
# u[0] the angle about the support's z, u[1], u[2] the spot; then the handover's (`handover`)
PUT_ON_SAMPLE_DIMENSIONS = 3


def check_pick_up(cell: Workcell, state: GeometricState, obj: str, u: tuple[float, ...],
                  stats: PrimitiveStats | None = None, as_set_down: bool = False) -> Failure | Deferred:
    """Some empty arm (u[0]) can pick `obj` from wherever it rests (grasp angle u[1]),
    nothing resting on it: "free on top" is decided by the geometry, not by a fact.

    `as_set_down`: the arm and grasp that set the object down here instead, if an arm
    did and it is empty (`UprightPose.set_down_by`); the place reached this very pose."""
    scene = cell.scene
    source = _pickable(scene, state, obj)
    if isinstance(source, Failure):
        return source
    resting, grasps = source
    empty = [hand for hand in scene.robot.hands if state.held_object(hand) is None]
    if not empty:
        return Failure("hands-full", frozenset(scene.robot.hands))
    here = (resting.x, resting.y, resting.z)
    grasp, angle = choose(grasps, u[1])
    again = resting.set_down_by if as_set_down else None
    if again is not None and again.hand in empty and any(spec.name == again.grasp for spec in grasps):
        return drive_then(cell, state, station_for(scene, here),
                          lambda there, arrived: check_pick(there, arrived, again.hand, again.grasp, obj,
                                                            (again.grasp_yaw / (2.0 * math.pi),), stats,
                                                            again.configuration), stats)

    def pick_there(there: Workcell, arrived: GeometricState) -> Failure | Deferred:
        hand = hand_for(there, u[0], (here,), empty)
        return check_pick(there, arrived, hand, grasp.name, obj, (angle,), stats)

    return drive_then(cell, state, station_for(scene, here), pick_there, stats)


def apply_pick_up(cell: Workcell, state: GeometricState, witness: object) -> GeometricState:
    """The pick's effect, after the drive if it drove (`driving.after_drive`)."""
    return after_drive(cell, state, witness, apply_pick)


def pick_up_ratings(cell: Workcell, state: GeometricState, obj: str, samples: list[tuple[float, ...]]) -> list[float]:
    """Grasp angles at which the object is narrowest between the fingers first (whole
    millimetres, so that both arms keep their turns): a cube is best taken across its
    faces, and Halton's angles seldom fall there.  An object without a mesh: all alike."""
    spec = cell.scene.object(obj)
    grasps = cell.scene.grasps_for(spec.kind)
    if spec.mesh_path is None or not grasps:
        return [0.0] * len(samples)
    mesh = scene_mesh(spec.mesh_path)
    ratings = []
    for u in samples:
        grasp, angle = choose(grasps, u[1])
        ratings.append(round(grasp_width(mesh, tcp_in_object(grasp, yaw_from_unit(angle))), 3))
    return ratings


def put_on_target(supports: Sequence[SupportSpec], owner_pose: Pose, u: tuple[float, ...]) -> UprightPose:
    """Where put-on sample u sets the object down: the support region and angle u[0], the
    spot u[1], u[2] of a rectangle."""
    support, angle = choose(supports, u[0])
    return target_on_support(support, owner_pose, (0.0, 0.0, angle) + tuple(u[1:PUT_ON_SAMPLE_DIMENSIONS]))


# Metres: a put-on sample's clearance counts up to this (farther neighbours do not matter).
CLEARANCE_CAP = 0.1
# A region with room for at least this many of the object's footprints is roomy: there its
# put-on samples keep clear of neighbours; a smaller one (a tray) keeps the samples' order.
ROOMY_FOOTPRINTS = 100


def put_on_ratings(cell: Workcell, state: GeometricState, obj: str, owner: str,
                   samples: list[tuple[float, ...]]) -> list[float]:
    """The put-on samples' order of preference (`package.put_on_preference`).  On a roomy
    region (ROOMY_FOOTPRINTS: the RA-L clutter tables, 1.05 m2 for 2.8 cm sticks), the spots
    farthest from every other resting object first (their footprints' gap, up to
    CLEARANCE_CAP): beside a neighbour the fingers and the arm meet it, and later picks of
    either may fail, so such a spot is tried last.  Problem 4 is solved so (80 steps, 90 s);
    without it the search finds a free spot on its tables in 1 of 12 samples or none, and
    uses the other sticks' target pads instead.  On a small region (a blocksworld tray, 9
    footprints) the order stays: spreading the blocks there gave G a plan of 160 steps
    instead of 36.  The samples stay the same."""
    scene = cell.scene
    destination = _destination(scene, state, obj, owner)
    if isinstance(destination, Failure):
        return [0.0] * len(samples)
    supports, owner_pose = destination
    spec = scene.object(obj)
    footprint = math.pi * spec.radius ** 2
    if all((support.x_range[1] - support.x_range[0]) * (support.y_range[1] - support.y_range[0])
           < ROOMY_FOOTPRINTS * footprint for support in supports):
        return [0.0] * len(samples)
    others = [(scene.object(name), pose) for name, pose in state.resting_objects() if name not in (obj, owner)]
    ratings = []
    for u in samples:
        target = put_on_target(supports, owner_pose, u)
        gaps = [math.hypot(target.x - pose.x, target.y - pose.y) - spec.radius - other.radius
                for other, pose in others if abs(pose.z - target.z) < spec.height + other.height]
        ratings.append(-min([CLEARANCE_CAP, *gaps]))
    return ratings


def check_put_on(cell: Workcell, state: GeometricState, obj: str, owner: str, u: tuple[float, ...],
                 stats: PrimitiveStats | None = None) -> Failure | Deferred:
    """The arm holding `obj` can put it on a support region of `owner` (a fixed surface or
    a movable object's top): angle u[0], spot u[1], u[2] of a rectangle.  Where that arm
    cannot reach and the other is empty, the other arm takes the object over and puts it
    there (`handover`, with the sample's further dimensions)."""
    scene = cell.scene
    destination = _destination(scene, state, obj, owner)
    if isinstance(destination, Failure):
        return destination
    supports, owner_pose = destination
    hand = next((hand for hand in scene.robot.hands if state.held_object(hand) == obj), None)
    if hand is None:
        return Failure("not-held", frozenset({obj}))
    target = put_on_target(supports, owner_pose, u)

    def put_there(there: Workcell, arrived: GeometricState) -> Failure | Deferred:
        place = check_place_at(there, arrived, hand, owner, obj, target,
                               (0.0, 0.0) + tuple(u[:PUT_ON_SAMPLE_DIMENSIONS]), stats)
        receiver = other_empty_hand(there, arrived, hand)
        def under() -> frozenset[str]:
            return support_chain(scene, arrived, owner)

        handover_u = tuple(u[PUT_ON_SAMPLE_DIMENSIONS:])
        if isinstance(place, Failure) and place.reason == "out-of-reach" and receiver is not None:
            return check_handover_put(there, arrived, hand, receiver, owner, obj, target, handover_u, stats, under)
        if isinstance(place, Failure):
            return place
        assert isinstance(place, Deferred)
        blocked = home_blocker(there, arrived, hand, obj, target, under)
        if blocked is not None:
            return blocked
        away = check_move_hand_away(there, apply_place(arrived, place.witness), hand, obj, stats)
        if isinstance(away, Failure):
            return away
        assert isinstance(away, Deferred)
        return Deferred((place.witness, away.witness), lambda real: _finish_put(real, place, away))

    return drive_then(cell, state, station_for(scene, (target.x, target.y, target.z)), put_there, stats)


def _finish_put(state: GeometricState, place: Deferred, away: Deferred) -> Failure | Deferred:
    """The place's IK and lines in `state`; then (a second stage) its transit, and the
    empty arm's path home from above the object: the benchmark's arm is free after a
    put, so that the other arm may work where this one was."""
    placed = place.finish(state)
    if not isinstance(placed, Deferred):
        return placed
    return _both_last_stages(placed, away, apply_place)


def apply_put(state: GeometricState, witness: PutWitness | tuple[PlaceSpot, MoveAwayWitness] | tuple[Part, ...]
              ) -> GeometricState:
    """The object rests at its new pose and the arm is home (with the full witness; at
    its provisional pose otherwise); after a handover, both arms are."""
    return apply_parts(state, witness)


def apply_put_on(cell: Workcell, state: GeometricState, witness: object) -> GeometricState:
    """The put's effect, after the drive if it drove (`driving.after_drive`)."""
    return after_drive(cell, state, witness, apply_put)
