"""Driving the robot's base from one station to another (`benchmark_import` rule ix).

A scene whose supports no one placement of the arms reaches (the RA-L clutter's four
tables, 4.4 m apart) gives the robot stations, one per group of supports, and a base that
drives between them.  A pick or put at a support another station serves drives there
first, inside the same action: the benchmark's actions stay as they are.

Before the base moves, every arm goes home with whatever it holds (an RRT path in the
station it leaves, deferred like every path).  The base then drives straight back
BACK_OFF metres, straight to the point BACK_OFF before the other station (its heading
turning evenly on the way), and straight in.  The moving robot is checked every DRIVE_STEP
metres and TURN_STEP radians: the convex hull of both arms at home and of what they hold
(coarse, and cheap: the corridor between stations is wide) against every fixed body and
resting object, and each arm's base column (the pedestal it stands on, BASE_RADIUS round
its axis, down to the floor) against the bodies whose supports the stations serve, the
tables; a floor slab below the arms is not in the way.  The drive's witness is what the
robot program replays (`drive`), with the replay's own contact judge.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import fcl
import numpy as np

from attachments.robot.benchmark_import import BASE_RADIUS
from attachments.robot.collision import _convex_geometry, fcl_transform
from attachments.robot.drive_sweep import Body, DriveSweeps, MovingShape, Placed, bounding_shape, placed_body
from attachments.robot.link_geometry import convex_hull
from attachments.robot.mesh_collision import fcl_shape
from attachments.robot.meshes import scene_mesh
from attachments.robot.pose import Pose, UprightPose, yaw_of_quaternion
from attachments.robot.primitives import apply_move_hand_away, check_go_home
from attachments.robot.robot_state import BASE_ENTITY
from attachments.robot.scene import MeshBodySpec, Scene, StationSpec
from attachments.robot.state import GeometricState, HeldPlacement
from attachments.robot.witnesses import BasePose, DriveWitness, PrimitiveStats
from attachments.robot.workcell import Workcell
from tamp.attachment import Deferred, Failure

BACK_OFF = 0.4  # metres: straight back from a station's supports before turning
DRIVE_STEP = 0.02  # metres of base travel between checked poses
TURN_STEP = 0.05  # radians of base turn between checked poses
PEDESTAL_SIDES = 12


def base_pose(station: StationSpec) -> BasePose:
    """Where a station puts the base: the middle of the arms' bases, facing as they do."""
    x, y = station.centre
    return (x, y, yaw_of_quaternion(station.arms[0].base.orientation))


def base_frame(pose: BasePose, z: float = 0.0) -> Pose:
    return Pose.from_xyz_yaw(pose[0], pose[1], z, pose[2])


def station_for(scene: Scene, point: tuple[float, float, float]) -> int:
    """The station that serves the support region nearest to `point` (0 without stations)."""
    if not scene.stations:
        return 0
    best, found = math.inf, 0
    for index, station in enumerate(scene.stations):
        for owner in station.serves:
            pose = scene.fixed_mesh(owner).pose
            local = pose.inverse().transform_point(point)
            for support in scene.supports_of(owner):
                dx = max(support.x_range[0] - local[0], 0.0, local[0] - support.x_range[1])
                dy = max(support.y_range[0] - local[1], 0.0, local[1] - support.y_range[1])
                distance = math.hypot(dx, dy) + abs(local[2] - support.z)
                if distance < best:
                    best, found = distance, index
    return found


def base_path(scene: Scene, start: int, end: int) -> tuple[BasePose, ...]:
    """Back off, across, and in (module docstring): the corners of the base's path."""
    a, b = base_pose(scene.stations[start]), base_pose(scene.stations[end])
    a_out = (a[0] - BACK_OFF * math.cos(a[2]), a[1] - BACK_OFF * math.sin(a[2]), a[2])
    b_out = (b[0] - BACK_OFF * math.cos(b[2]), b[1] - BACK_OFF * math.sin(b[2]), b[2])
    return (a, a_out, b_out, b)


def checked_poses(corners: tuple[BasePose, ...]) -> tuple[BasePose, ...]:
    """The base poses a drive through `corners` is checked at: every DRIVE_STEP metres
    and TURN_STEP radians of each straight leg (the heading turning evenly along it)."""
    poses = [corners[0]]
    for first, second in zip(corners, corners[1:]):
        turn = math.remainder(second[2] - first[2], math.tau)
        steps = max(1, math.ceil(math.dist(first[:2], second[:2]) / DRIVE_STEP), math.ceil(abs(turn) / TURN_STEP))
        for k in range(1, steps + 1):
            t = k / steps
            poses.append((first[0] + t * (second[0] - first[0]), first[1] + t * (second[1] - first[1]),
                          math.remainder(first[2] + t * turn, math.tau)))
    return tuple(poses)


def check_drive(cell: Workcell, state: GeometricState, end: int,
                stats: PrimitiveStats | None = None) -> Failure | Deferred:
    """The robot, now at `cell`'s station, can drive to station `end` (module docstring).
    The base's corridor is checked now; the arms' paths home are deferred."""
    scene = cell.scene
    path = base_path(scene, state.station, end)
    blocked = _first_obstacle(cell, home_state(cell, state), end, path)
    if blocked is not None:
        held = {name for name, placement in state.objects if isinstance(placement, HeldPlacement)}
        culprits = {BASE_ENTITY} | held | ({blocked} if blocked in _movable(scene) else set())
        return Failure("drive-blocked", frozenset(culprits))
    homes = []
    for hand in scene.robot.hands:
        if state.arm(hand) == cell.world.home(hand):
            continue
        home = check_go_home(cell, state, hand, stats)
        if isinstance(home, Failure):
            return home
        homes.append(home)
    partial = DriveWitness(state.station, end, tuple(home.witness for home in homes), path)

    def finish(real: GeometricState) -> Failure | DriveWitness:
        done = []
        for home in homes:
            witness = home.finish(real)
            while isinstance(witness, Deferred):
                witness = witness.finish(real)
            if isinstance(witness, Failure):
                return witness
            real = apply_move_hand_away(real, witness)
            done.append(witness)
        return replace(partial, homes=tuple(done))

    return Deferred(partial, finish)


def home_state(cell: Workcell, state: GeometricState) -> GeometricState:
    """The state with every arm at home (what it holds goes with it)."""
    for hand in cell.scene.robot.hands:
        state = state.with_arm(hand, cell.world.home(hand))
    return state


def apply_drive(state: GeometricState, witness: DriveWitness, cell: Workcell) -> GeometricState:
    """The arms home (their joint values, relative to the base) and the base at the end."""
    return replace(home_state(cell.at_station(witness.start), state), station=witness.end)


def drive_then(cell: Workcell, state: GeometricState, end: int,
               check_there: Callable[[Workcell, GeometricState], Failure | Deferred],
               stats: PrimitiveStats | None = None) -> Failure | Deferred:
    """`check_there` in station `end`'s workcell, after a drive there if the base is
    elsewhere: the witness is then (the drive, what `check_there` gave)."""
    if state.station == end:
        return check_there(cell, state)
    drive = check_drive(cell, state, end, stats)
    if isinstance(drive, Failure):
        return drive
    there = cell.at_station(end)
    action = check_there(there, apply_drive(state, drive.witness, cell))
    if isinstance(action, Failure):
        return _after_homing(action, cell)

    def finish(real: GeometricState) -> Failure | Deferred:
        # The action's next stage (its IK and lines, where the drive ends) before the arms'
        # paths home: the drive's end state does not depend on those paths, and an action
        # that fails there would make them wasted RRT work.
        outcome = action.finish(apply_drive(real, drive.witness, cell))
        if isinstance(outcome, Failure):
            return _after_homing(outcome, cell)
        driven = drive.finish(real)
        if isinstance(driven, Failure):
            return driven
        return _with_drive(cell, driven, outcome)

    return Deferred(driven_witness(drive.witness, action.witness), finish)


def _with_drive(cell: Workcell, driven: DriveWitness, outcome: object) -> object:
    """The action's stage `outcome` with the drive in front; its later stages run in the
    state after the drive."""
    if isinstance(outcome, Failure):
        return _after_homing(outcome, cell)
    if outcome is None:
        return outcome
    if isinstance(outcome, Deferred):
        return Deferred(driven_witness(driven, outcome.witness),
                        lambda later: _with_drive(cell, driven, outcome.finish(apply_drive(later, driven, cell))))
    return driven_witness(driven, outcome)


def _after_homing(failure: Failure, cell: Workcell) -> Failure:
    """A failure of what follows a drive: the arms were home then, whatever they were
    before, so they are no culprits of it (the informed backtracker would otherwise revise
    the action that last moved them, to no avail)."""
    if failure.culprits is None:
        return failure
    return Failure(failure.reason, failure.culprits - frozenset(cell.scene.robot.hands))


def driven_witness(drive: DriveWitness, witness: object) -> tuple[object, ...]:
    """The drive, then the action's witness (its parts, if it has several): one flat tuple,
    as the robot program reads witnesses."""
    return (drive, *witness) if isinstance(witness, tuple) else (drive, witness)


def after_drive(cell: Workcell, state: GeometricState, witness: object,
                apply: Callable[[GeometricState, object], GeometricState]) -> GeometricState:
    """`apply` of the action's own witness, after the drive if the witness starts with one."""
    if isinstance(witness, tuple) and witness and isinstance(witness[0], DriveWitness):
        rest = witness[1:]
        return apply(apply_drive(state, witness[0], cell), rest[0] if len(rest) == 1 else rest)
    return apply(state, witness)


def _movable(scene: Scene) -> set[str]:
    return {obj.name for obj in scene.objects}


def _first_obstacle(cell: Workcell, state: GeometricState, end: int, path: tuple[BasePose, ...]) -> str | None:
    """The first body the moving robot meets along `path`, or None (`drive_sweep`: each
    body swept alone, and kept while neither it nor the robot's load changes)."""
    scene, sweeps = cell.scene, cell.drive_sweeps
    carried = tuple((name, placement) for name, placement in state.objects if isinstance(placement, HeldPlacement))
    drive = (state.station, end, carried)
    poses, transforms = sweeps.kept(("path", state.station, end), lambda: _path_transforms(path))
    shapes = sweeps.kept(("robot", state.station, carried), lambda: _moving_shapes(cell, state))
    served = {owner for station in scene.stations for owner in station.serves}
    bodies: list[Placed] = [
        (body.name, None, body.name in served, functools.partial(_fixed_body, sweeps, body))
        for body in scene.fixed_meshes]
    for name, placement in state.resting_objects():
        assert isinstance(placement, UprightPose)
        bodies.append((name, placement, False, functools.partial(_resting_body, sweeps, scene, name, placement)))
    return sweeps.first_hit(drive, poses, transforms, shapes, bodies)


def _path_transforms(path: tuple[BasePose, ...]) -> tuple[np.ndarray, list[fcl.Transform]]:
    poses = checked_poses(path)
    return np.array(poses, dtype=float), [fcl_transform(base_frame(pose)) for pose in poses]


def _moving_shapes(cell: Workcell, state: GeometricState) -> tuple[MovingShape, ...]:
    """The hull of the arms at home and what they hold, then each arm's base column, in
    the base's frame."""
    frame = base_frame(base_pose(cell.scene.stations[state.station]))
    points = _body_points(cell, state, frame)
    shapes = [bounding_shape(points, _convex_geometry(convex_hull(points)))]
    for arm in cell.scene.robot.arms:
        ring = _column_points(arm.base, frame)
        centre = (float(ring[:, 0].mean()), float(ring[:, 1].mean()))
        shapes.append(bounding_shape(ring, _convex_geometry(convex_hull(ring)), centre))
    return tuple(shapes)


def _fixed_body(sweeps: DriveSweeps, body: MeshBodySpec) -> Body:
    return sweeps.kept(("fixed", body.name), lambda: _placed_mesh(body.name, body.mesh_path, body.pose))


def _resting_body(sweeps: DriveSweeps, scene: Scene, name: str, placement: UprightPose) -> Body:
    return sweeps.kept(("resting", name, placement),
                       lambda: _placed_mesh(name, scene.object(name).mesh_path, placement.to_pose()))


def _placed_mesh(name: str, mesh_path: Path, pose: Pose) -> Body:
    vertices = scene_mesh(mesh_path).vertices
    world = vertices @ pose.rotation_matrix().T + np.array(pose.position)
    return placed_body(name, _mesh_shape(mesh_path), fcl_transform(pose), world)


def _body_points(cell: Workcell, state: GeometricState, frame: Pose) -> np.ndarray:
    """Vertices of both arms at home and of what they hold, in the base's frame."""
    points = []
    for hand in cell.scene.robot.hands:
        q = cell.world.home(hand)
        frames = cell.checker.link_frames(hand, q, cell.checker.finger_opening(state, hand))
        for shape in cell.checker.link_shapes:
            link = frames[shape.link_index]
            points.append(shape.hull.vertices @ link.rotation_matrix().T + np.array(link.position))
        held = state.held_object(hand)
        if held is not None:
            placement = state.placement(held)
            assert isinstance(placement, HeldPlacement)
            pose = placement.object_pose(cell.world.tcp_pose(hand, q))
            points.append(_object_vertices(cell.scene, held) @ pose.rotation_matrix().T + np.array(pose.position))
    world = np.vstack(points)
    inverse = frame.inverse()
    return world @ inverse.rotation_matrix().T + np.array(inverse.position)


def _object_vertices(scene: Scene, name: str) -> np.ndarray:
    spec = scene.object(name)
    if spec.mesh_path is None:
        raise ValueError(f"{scene.path}: object {name!r} has no mesh; driving needs one")
    return scene_mesh(spec.mesh_path).vertices


def _column_points(arm_base: Pose, frame: Pose) -> np.ndarray:
    """An arm's base column, BASE_RADIUS round its axis from its base down to far below
    the floor, in the base's frame: its corner points."""
    local = frame.inverse() * arm_base
    x, y, top = local.position
    ring = [(x + BASE_RADIUS * math.cos(a), y + BASE_RADIUS * math.sin(a))
            for a in np.linspace(0.0, math.tau, PEDESTAL_SIDES, endpoint=False)]
    return np.array([(px, py, z) for px, py in ring for z in (top, top - 100.0)])


@functools.lru_cache(maxsize=256)  # FCL shapes in their own frames: shared by every drive check
def _mesh_shape(path: Path) -> fcl.CollisionGeometry:
    return fcl_shape(scene_mesh(path))
