"""A benchmark XML scene (`scene_xml.BenchmarkScene`) as a robot `Scene`.

The RA-L 2018 benchmarks describe objects, grasps and support regions independent of any
robot; this module puts our robot into that world and translates the rest, so that the
predicates, the collision checker and the simulated robot work on it as on a TOML scene.
The rules (also in attachments/robot/README.md):

(i) Robot placement.  Two Franka Panda arms (pybullet_data ``franka_panda/panda.urdf``)
    face the scene's fixed support surfaces from the side the benchmark's own robot (the
    PR2) stands on; its base pose is used for nothing else.  Let P be the corners of every
    fixed object's support region (rectangles, points), in a frame turned so that the
    robot looks along +x, and w(p) = p + WRIST_ABOVE_SUPPORT z the wrist of a top grasp
    there.  The shoulders (Panda joint 2, SHOULDER_HEIGHT above the arm's base) stand at
    y = y_c +- max(ARM_HALF_SPACING, w / 4) (y_c the middle of P's y range, w its width:
    on a wide scene each arm stands before the middle of its half) and at
    z_s = (min z of P + max z of P) / 2 + SHOULDER_ABOVE_SUPPORTS; their x is the smallest
    x_0 (the robot as far back as it can stand) that keeps every wrist point within
    WRIST_REACH of its nearer shoulder s:
        x_0 = max over p of ( p.x - sqrt(WRIST_REACH^2 - (p.y - s.y)^2 - (w(p).z - z_s)^2) ).
    On one level (Hanoi) that puts the shoulders 0.4 m above the supports and 0.65 m from
    the farthest corner; supports on several levels (blocksworld's low red tray) put them
    between.  The robot never stands closer than that: x_0 is at most the front of every
    fixed object with supports whose bounding box meets an arm's base column (BASE_RADIUS
    round the arm's axis, from its base to the shoulder) less BASE_RADIUS, and then every
    wrist point must be within MAX_WRIST_REACH (0.8 m; blocksworld's far table corner is
    0.78 m) of the nearer shoulder.  A point that is not is a SceneError.
(ii) Names.  PDDL objects name XML objects (`match_names`): the same name; else the same
    name ignoring case, '-' and '_'; else the XML name whose alphabetic initials (of its
    words, split at '_' and digits) and number match (d1 -> disc1, sb1 -> stick_blue1),
    then in any order (bs1 -> stick_blue1, the clutter problem's names); else the XML name
    whose last word it is (a -> block_a).  Two candidates at one rule are an error naming both.
(iii) Grasps.  The XML's grasp templates are PR2 gripper frames (x the approach axis);
    the Panda's TCP approaches along its z: Panda z = PR2 x, Panda y = PR2 y, Panda x =
    -(PR2 z).  The free axis must be the object's z (the angle is the sample); the
    finger width is the mesh's extent along the closing axis (TCP y) through the TCP.
(iv) Placements.  An object's stable placement must be upright (identity rotation, axis
    z): it rests with its frame on a support region of the support the action names
    (`SupportSpec`, in that support's frame): on a point at a sampled angle, on a
    rectangle at a sampled x, y and angle; RESTING_CLEARANCE above it.  A region's height
    is that of its object's mesh surface over it, if that lies within SURFACE_SLACK
    above the region (or inside it, for a box region): `resting_height`.
(v) Stacks.  What rests on an object moves with it (`lifted_poses`: an object printed
    closer than RESTING_CLEARANCE above its support's region is raised to it, and what
    rests on it with it); the Hanoi predicates never move an object something rests on.
(vi) Fingertips.  The stock Panda hand opens 80 mm; when the scene's widest grasp leaves
    less than OPEN_CLEARANCE (20 mm) in it, both fingertips are set out just enough, in
    whole millimetres (`fingertip_offset`, `wide_hand`: the blocksworld's 80 mm cubes get
    10 mm, a 20-100 mm hand).  Every grasp must then be at least twice that wide.
(viii) Overlaps.  An object printed where an earlier one stands (bounding circles that
    overlap, bases at one height: two pairs of clutter's sticks share a pose) is moved, with
    a warning, to the nearest 1 cm grid spot of the fixed support region under it that is
    1 cm clear of every other object (`separated`).
(vii) Home.  Each arm starts (and rests) at the first configuration of HOMES that is free
    of collision in the scene as given: the Panda's "ready" pose, else one folded lower
    (blocksworld's ceiling is in the way of the first).
(ix) Stations.  When no one placement of rule (i) reaches every support (clutter's four
    tables, 4.4 m apart), the robot's base drives between stations (`place_robot`,
    `driving`): the fixed objects with supports are grouped, each joining the first group
    whose supports rule (i) still reaches with it, else starting its own; each group's
    station is rule (i) for its supports alone, with the arms' base columns reaching down
    to the floor (a pedestal that drives) and DRIVE_GAP further back, and a support point
    beyond MAX_WRIST_REACH is no error there, only out of reach.  Each station's homes are
    rule (vii)'s.  The robot starts at the first station.
"""

from __future__ import annotations

import functools
import math
import re
import sys
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pybullet_data
from scipy.spatial.transform import Rotation

from attachments.robot.grasping import grasp_width
from attachments.robot.meshes import TriangleMesh, scene_mesh
from attachments.robot.pose import Pose, UprightPose
from attachments.robot.scene import (RESTING_CLEARANCE, ArmSpec, GraspSpec, MeshBodySpec, ObjectSpec, RobotSpec,
                                     Scene, SceneError, StationSpec, SupportSpec)
from attachments.robot.scene_xml import (BenchmarkObject, BenchmarkScene, SupportRegion, load_benchmark_scene,
                                         pose_on_support, support_tree, world_poses)
from attachments.robot.wide_hand import wide_hand_urdf

URDF = "franka_panda/panda.urdf"
TCP_LINK = "panda_grasptarget"
FINGER_OPEN = 0.04
HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
# Rule (vii): the home configurations tried in turn, the usual "ready" pose first, then
# one with the elbow folded lower (the hand 0.1 m lower and nearer the base: under
# blocksworld's ceiling).
HOMES = (HOME, (0.0, -1.2, 0.0, -2.8, 0.0, 1.6, 0.785))
ARM_HALF_SPACING = 0.2  # metres either side of the middle of the supports, at least
SHOULDER_ABOVE_SUPPORTS = 0.4  # metres above the supports' middle height
WRIST_ABOVE_SUPPORT = 0.3  # metres: the wrist (joint 6) of a top grasp above the support
# Metres from a shoulder to the farthest wrist point: 0.65 m from a shoulder 0.4 m above
# the support point itself, the arms' placement before supports on several levels.
WRIST_REACH = math.sqrt(0.65**2 - SHOULDER_ABOVE_SUPPORTS**2 + (SHOULDER_ABOVE_SUPPORTS - WRIST_ABOVE_SUPPORT) ** 2)
# Metres: what the robot may need when it stands clear of the supports (the elbow's joint
# limit allows 0.809 m shoulder to wrist: world._elbow_reach).
MAX_WRIST_REACH = 0.8
BASE_RADIUS = 0.12  # metres: an arm's base column (link 0, link 1) round its axis
DRIVE_GAP = 0.05  # metres between a driving robot's base columns and the supports it stands at
SHOULDER_HEIGHT = 0.333  # Panda: joint 2's origin above the base
APPROACH_DISTANCE = 0.10  # metres: the hand comes down this far onto a grasp
OPEN_CLEARANCE = 0.02  # metres: the open hand is at least this much wider than what it grasps
MAX_FINGER_OFFSET = 0.02  # metres: the longest fingertip offset (`wide_hand`) the importer fits
MAX_GRASP_WIDTH = 2.0 * (FINGER_OPEN + MAX_FINGER_OFFSET) - OPEN_CLEARANCE
UPRIGHT_TOLERANCE = 1e-3
SEPARATION_GRID = 0.01  # metres: rule (viii)'s grid of spots
SEPARATION_GAP = 0.01  # metres: rule (viii)'s room between the moved object and the others
SAME_LEVEL = 0.01  # metres: objects whose bases are this close in height stand side by side
# Rule (iv): a support region lies at most this far (metres) under the surface it is
# drawn on, and that surface is sought at this many points along each side of it.
SURFACE_SLACK = 0.005
FOOTPRINT_SAMPLES = 5

# Panda TCP axes in the PR2 gripper frame: columns x, y, z (see rule iii).
PR2_TO_PANDA = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def load_benchmark_as_scene(path: str | Path) -> Scene:
    """Read an XML scene and translate it (module docstring); errors are SceneErrors."""
    return import_benchmark(load_benchmark_scene(path))


def import_benchmark(bench: BenchmarkScene) -> Scene:
    shown = str(bench.path)
    objects, grasps, supports, fixed = [], [], [], []
    poses = lifted_poses(bench)
    for obj in bench.objects:
        where = f"{shown}: obj {obj.name!r}"
        supports.extend(_supports(obj))
        if not obj.moveable:
            fixed.append(MeshBodySpec(obj.name, obj.mesh_path, obj.pose))
            continue
        mesh = scene_mesh(obj.mesh_path)
        (x_lo, y_lo, z_lo), (_, _, z_hi) = mesh.bounds
        if z_lo < -1e-6:
            raise SceneError(f"{where}: the mesh reaches below its origin (z {z_lo:g}); objects rest on their origin")
        radius = float(np.max(np.hypot(mesh.vertices[:, 0], mesh.vertices[:, 1])))
        _check_placements(obj, where)
        objects.append(ObjectSpec(obj.name, obj.name, radius, z_hi, upright(poses[obj.name], where), obj.mesh_path))
        if not obj.grasps:
            raise SceneError(f"{where}: a movable object needs a grasp")
        grasps.extend(_grasp(obj, index, mesh, where) for index in range(len(obj.grasps)))
    robot, stations = place_robot(bench)
    robot = with_fingertips(robot, grasps, shown)
    objects = separated(objects, supports, fixed, shown)
    below = support_tree(bench)
    stacking = tuple((obj.name, under) for obj in bench.fixed_objects
                     if (under := below[obj.name]) is not None and not bench.object(under).moveable)
    scene = Scene(name=bench.name, path=bench.path, robot=robot, tables=(), obstacles=(),
                  objects=tuple(objects), regions=(), grasps=tuple(grasps), fixed_meshes=tuple(fixed),
                  supports=tuple(supports), stations=stations, fixed_stacking=stacking)
    return with_free_homes(scene)


def separated(objects: list[ObjectSpec], supports: list[SupportSpec], fixed: list[MeshBodySpec],
              where: str) -> list[ObjectSpec]:
    """Rule (viii): an object printed where an earlier one stands (their bounding circles
    overlap and their bases are within SAME_LEVEL in height, so neither rests on the other;
    the clutter scene has two such pairs) is moved, with a
    warning, to the nearest spot of the fixed support region under it, on a SEPARATION_GRID
    grid, whose circle is SEPARATION_GAP clear of every other object; none is a SceneError."""
    placed: list[ObjectSpec] = []
    for obj in objects:
        pose = obj.initial_pose
        if not any(_overlap(obj, pose, other) for other in placed):
            placed.append(obj)
            continue
        moved = _free_spot(obj, placed, supports, fixed)
        if moved is None:
            raise SceneError(f"{where}: obj {obj.name!r}: it stands where another object does, and no free spot "
                             f"of its support is left to move it to")
        sys.stderr.write(f"warning: {where}: obj {obj.name!r} stands where another object does (at "
                         f"{pose.x:.3f}, {pose.y:.3f}); it is moved to ({moved.x:.3f}, {moved.y:.3f})\n")
        placed.append(replace(obj, initial_pose=moved))
    return placed


def _overlap(obj: ObjectSpec, pose: UprightPose, other: ObjectSpec, gap: float = 0.0) -> bool:
    near = math.hypot(pose.x - other.initial_pose.x, pose.y - other.initial_pose.y) < obj.radius + other.radius + gap
    return near and abs(pose.z - other.initial_pose.z) < SAME_LEVEL  # not stacked: side by side


def _free_spot(obj: ObjectSpec, placed: list[ObjectSpec], supports: list[SupportSpec],
               fixed: list[MeshBodySpec]) -> UprightPose | None:
    """The nearest clear grid spot of the fixed rectangle the object's frame lies on."""
    pose = obj.initial_pose
    owners = {spec.name: spec.pose for spec in fixed}
    best: tuple[float, UprightPose] | None = None
    for support in supports:
        owner = owners.get(support.owner)
        if owner is None or support.is_point:
            continue
        local = owner.inverse().transform_point((pose.x, pose.y, pose.z))
        if not support.holds(local, 0.01):
            continue
        xs = np.arange(support.x_range[0], support.x_range[1] + 1e-9, SEPARATION_GRID)
        ys = np.arange(support.y_range[0], support.y_range[1] + 1e-9, SEPARATION_GRID)
        for x in xs:
            for y in ys:
                world = owner.transform_point((float(x), float(y), local[2]))
                spot = UprightPose(world[0], world[1], pose.z, pose.yaw)
                if any(_overlap(obj, spot, other, SEPARATION_GAP) for other in placed):
                    continue
                distance = math.hypot(spot.x - pose.x, spot.y - pose.y)
                if best is None or distance < best[0]:
                    best = (distance, spot)
    return None if best is None else best[1]


def with_free_homes(scene: Scene) -> Scene:
    """Rule (vii): each arm's home is the first of HOMES free of collision in the scene as
    given; none free is a SceneError."""
    from attachments.robot.workcell import Workcell  # builds the collision model; imported on call

    if scene.stations:
        stations = tuple(replace(station, arms=with_free_homes(replace(scene.at_station(index), stations=())).robot.arms)
                         for index, station in enumerate(scene.stations))
        return replace(scene, stations=stations, robot=replace(scene.robot, arms=stations[0].arms))
    homes = {}
    with Workcell(scene, seed=None) as cell:  # collision checks only: OMPL keeps the run's seed
        state = cell.initial_state()
        for arm in scene.robot.arms:
            free = next((q for q in HOMES if not cell.checker.in_collision(state, arm.hand, q)), None)
            if free is None:
                pairs = cell.checker.colliding_pairs(state, arm.hand, HOMES[0])
                raise SceneError(f"{scene.path}: the {arm.hand} arm collides at every home configuration "
                                 f"(at the first: {', '.join(f'{a} with {b}' for a, b in pairs)})")
            homes[arm.hand] = free
    if all(homes[arm.hand] == arm.home for arm in scene.robot.arms):
        return scene
    arms = tuple(replace(arm, home=homes[arm.hand]) for arm in scene.robot.arms)
    return replace(scene, robot=replace(scene.robot, arms=arms))


def fingertip_offset(widths: Iterable[float]) -> float:
    """Rule (vi): how far out each fingertip sits (`wide_hand`), in whole millimetres: 0
    (the stock hand) unless the widest grasp leaves less than OPEN_CLEARANCE in the open
    hand, else just enough for it."""
    widest = max(widths, default=0.0)
    needed = (widest + OPEN_CLEARANCE - 2.0 * FINGER_OPEN) / 2.0
    return 0.0 if needed <= 0.0 else math.ceil(needed * 1000.0 - 1e-9) / 1000.0


def with_fingertips(robot: RobotSpec, grasps: Iterable[GraspSpec], where: str) -> RobotSpec:
    """The robot with the fingertips of rule (vi); a grasp narrower than the offset hand
    closes is a SceneError."""
    grasps = list(grasps)
    offset = fingertip_offset(grasp.finger_width for grasp in grasps)
    if offset == 0.0:
        return robot
    for grasp in grasps:
        if grasp.finger_width < 2.0 * offset:
            raise SceneError(f"{where}: obj {grasp.kind!r}: its grasp is {grasp.finger_width * 1000:.0f} mm wide, "
                             f"narrower than the {offset * 2000:.0f} mm the hand for the scene's widest object closes to")
    return replace(robot, urdf_path=wide_hand_urdf(robot.urdf_path, offset), finger_offset=offset)


def lifted_poses(bench: BenchmarkScene) -> dict[str, Pose]:
    """The file's world poses, with every object that rests on another (its attachments)
    raised to RESTING_CLEARANCE above the support's region if it is closer (rule v): the
    planner puts objects down that high, and a stack printed 1 mm apart would otherwise
    touch its support when lifted off it, by the replay's decomposed shapes."""
    support = support_tree(bench)

    def depth(name: str) -> int:
        return 0 if support[name] is None else 1 + depth(support[name])

    moved: dict[str, Pose] = {}  # world poses of the raised objects, lowest first
    for obj in sorted(bench.objects, key=lambda obj: depth(obj.name)):
        below = support[obj.name]
        relative = pose_on_support(bench, obj.name)
        if below is None or relative is None or not bench.object(below).supports:
            continue
        floor = min(resting_height(bench.object(below), region) for region in bench.object(below).supports) \
            + RESTING_CLEARANCE
        if relative.position[2] < floor:
            raised = Pose((relative.position[0], relative.position[1], floor), relative.orientation)
            moved[obj.name] = world_poses(bench, moved)[below] * raised
    return world_poses(bench, moved)


def upright(pose: Pose, where: str) -> UprightPose:
    """The pose as (x, y, z, yaw); a tilted pose is a SceneError."""
    rotation = pose.rotation_matrix()
    if abs(rotation[2, 2] - 1.0) > UPRIGHT_TOLERANCE:
        raise SceneError(f"{where}: pose: only upright objects are supported (z axis {rotation[:, 2].round(3)})")
    return UprightPose(*pose.position, math.atan2(rotation[1, 0], rotation[0, 0]))


def _supports(obj: BenchmarkObject) -> list[SupportSpec]:
    return [SupportSpec(obj.name, (region.low[0], region.high[0]), (region.low[1], region.high[1]),
                        resting_height(obj, region)) for region in obj.supports]


def resting_height(obj: BenchmarkObject, region: SupportRegion) -> float:
    """Rule (iv)'s height of a support region, in its object's frame: the highest point
    of the object's mesh over the region's footprint between the region's bottom and
    SURFACE_SLACK above its top, else its bottom.  The files put some regions under the
    surface they are drawn on (blocksworld's trays 1 mm, its cubes 0.3 mm), and an object
    set down RESTING_CLEARANCE above such a region would sit closer to the surface than
    the carried object's safety margin (`mesh_collision.HELD_MESH_MARGIN`).  A region
    that is a box (zmin < zmax, the dividers of problem 4) so gets the surface inside it."""
    mesh = scene_mesh(obj.mesh_path)
    xs = np.linspace(region.low[0], region.high[0], FOOTPRINT_SAMPLES)
    ys = np.linspace(region.low[1], region.high[1], FOOTPRINT_SAMPLES)
    points = np.array([(x, y) for x in xs for y in ys])
    heights = surface_heights(mesh, points)
    inside = heights[(heights >= region.low[2] - 1e-9) & (heights <= region.high[2] + SURFACE_SLACK)]
    return float(max(inside.max(initial=region.low[2]), region.low[2]))


def surface_heights(mesh: TriangleMesh, points: np.ndarray) -> np.ndarray:
    """The heights at which vertical lines through `points` (n, 2) cross the mesh's
    triangles, all of them (a line through an edge counts for both triangles)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    found = []
    for point in points:
        # Barycentric coordinates of the point in each triangle's xy projection.
        v0, v1, v2 = b[:, :2] - a[:, :2], c[:, :2] - a[:, :2], point - a[:, :2]
        det = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
        upright = np.abs(det) > 1e-12  # a vertical triangle has no height over a point
        safe = np.where(upright, det, 1.0)
        u = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / safe
        v = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / safe
        hit = upright & (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1.0 + 1e-9)
        found.append((a[hit, 2] + u[hit] * (b[hit, 2] - a[hit, 2]) + v[hit] * (c[hit, 2] - a[hit, 2])))
    return np.concatenate(found) if found else np.zeros(0)


def _check_placements(obj: BenchmarkObject, where: str) -> None:
    for sop in obj.placements:
        if max(abs(a - b) for a, b in zip(sop.rotation, (0.0, 0.0, 0.0, 1.0))) > UPRIGHT_TOLERANCE \
                and max(abs(a + b) for a, b in zip(sop.rotation, (0.0, 0.0, 0.0, 1.0))) > UPRIGHT_TOLERANCE:
            raise SceneError(f"{where}: sop: only the upright placement (identity template) is supported")
        if max(abs(a - b) for a, b in zip(sop.axis, (0.0, 0.0, 1.0))) > UPRIGHT_TOLERANCE:
            raise SceneError(f"{where}: sop: only placements turned about z are supported")


def panda_tcp(pr2_gripper: Pose) -> Pose:
    """The Panda TCP frame for a PR2 gripper frame (rule iii): same origin, axes swapped."""
    rotation = pr2_gripper.rotation_matrix() @ PR2_TO_PANDA
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return Pose(pr2_gripper.position, (float(x), float(y), float(z), float(w)))


def _grasp(obj: BenchmarkObject, index: int, mesh: TriangleMesh, where: str) -> GraspSpec:
    template = obj.grasps[index]
    if max(abs(a - b) for a, b in zip(template.axis, (0.0, 0.0, 1.0))) > UPRIGHT_TOLERANCE:
        raise SceneError(f"{where}: grasps / gc {template.kind!r}: only grasps turned about z are supported")
    tcp = panda_tcp(template.tcp)
    width = grasp_width(mesh, tcp)
    if not 0.0 < width <= MAX_GRASP_WIDTH:
        raise SceneError(f"{where}: grasps / gc {template.kind!r}: the object is {width * 1000:.0f} mm wide between "
                         f"the fingers; the widest hand holds {MAX_GRASP_WIDTH * 1000:.0f} mm")
    name = template.kind if index == 0 else f"{template.kind}{index + 1}"
    return GraspSpec(name, obj.name, tcp.position, APPROACH_DISTANCE, width, tcp.orientation)


# -- rule (i): where the robot stands -------------------------------------------------------


def support_points(owners: Iterable[BenchmarkObject]) -> list[tuple[float, float, float]]:
    """The world corners of the support regions of `owners` (fixed objects)."""
    points = []
    for obj in owners:
        for region in obj.supports:
            xs, ys = {region.low[0], region.high[0]}, {region.low[1], region.high[1]}
            points.extend(obj.pose.transform_point((x, y, region.low[2])) for x in xs for y in ys)
    return points


def robot_side(bench: BenchmarkScene, centre: tuple[float, float]) -> float:
    """The yaw the robot faces: towards the supports from the PR2's side (-x without a robot)."""
    if bench.robot is None:
        return 0.0
    dx, dy = (centre[0] - bench.robot.base.position[0], centre[1] - bench.robot.base.position[1])
    if abs(dx) >= abs(dy):
        return 0.0 if dx >= 0.0 else math.pi
    return math.pi / 2.0 if dy >= 0.0 else -math.pi / 2.0


def place_robot(bench: BenchmarkScene) -> tuple[RobotSpec, tuple[StationSpec, ...]]:
    """Two Panda arms placed by rule (i) of the module docstring, for all the supports at
    once; when no one placement reaches them all, one station per group of them (rule ix)."""
    owners = [obj for obj in bench.fixed_objects if obj.supports]
    if not owners:
        raise SceneError(f"{bench.path}: no fixed object has a support region (sssp): nowhere to place the robot")
    try:
        return _robot(place_arms(bench, owners)), ()
    except SceneError as alone:
        if len(owners) < 2:
            raise
        first_error = alone
    groups: list[tuple[list[BenchmarkObject], tuple[ArmSpec, ...]]] = []
    for obj in owners:
        for index, (members, _) in enumerate(groups):
            try:
                groups[index] = (members + [obj], place_arms(bench, members + [obj], driving=True))
                break
            except SceneError:
                continue
        else:
            try:
                groups.append(([obj], place_arms(bench, [obj], driving=True, check_reach=False)))
            except SceneError as error:
                raise SceneError(f"{error} (and no one placement reaches every support: {first_error})") from None
    # Groups placed alike (problem 4's target pads and the table they lie on) are one station.
    merged: dict[tuple[float, ...], tuple[tuple[ArmSpec, ...], list[str]]] = {}
    for members, arms in groups:
        where = tuple(round(v, 6) for arm in arms for v in (*arm.base.position, *arm.base.orientation))
        merged.setdefault(where, (arms, []))[1].extend(member.name for member in members)
    stations = tuple(StationSpec(f"station{index + 1}", arms, tuple(serves))
                     for index, (arms, serves) in enumerate(merged.values()))
    return _robot(stations[0].arms), stations


def _robot(arms: tuple[ArmSpec, ...]) -> RobotSpec:
    urdf = Path(pybullet_data.getDataPath()) / URDF
    return RobotSpec(urdf_path=urdf, tcp_link=TCP_LINK, finger_open=FINGER_OPEN, arms=arms)


def place_arms(bench: BenchmarkScene, owners: list[BenchmarkObject], driving: bool = False,
               check_reach: bool = True) -> tuple[ArmSpec, ...]:
    """Rule (i) for the supports of `owners`: the left and right arms' bases (rule ix for a
    `driving` robot: the base column reaches the floor; without `check_reach` a support
    point beyond MAX_WRIST_REACH is no error)."""
    world = support_points(owners)
    array = np.array(world)
    centre = ((array[:, 0].min() + array[:, 0].max()) / 2.0, (array[:, 1].min() + array[:, 1].max()) / 2.0)
    yaw = robot_side(bench, centre)
    cos, sin = math.cos(yaw), math.sin(yaw)
    local = [(cos * x + sin * y, -sin * x + cos * y, z) for x, y, z in world]  # the robot looks along +x
    y_c = (min(p[1] for p in local) + max(p[1] for p in local)) / 2.0
    z_s = (min(p[2] for p in local) + max(p[2] for p in local)) / 2.0 + SHOULDER_ABOVE_SUPPORTS
    spacing = max(ARM_HALF_SPACING, (max(p[1] for p in local) - min(p[1] for p in local)) / 4.0)
    shoulders_y = (y_c + spacing, y_c - spacing)
    x_0 = -math.inf
    for x, y, z in local:
        dy = min(abs(y - s) for s in shoulders_y)
        room = WRIST_REACH**2 - dy**2 - (z + WRIST_ABOVE_SUPPORT - z_s) ** 2
        if room < 0.0:
            width = max(p[1] for p in local) - min(p[1] for p in local)
            depth = max(p[0] for p in local) - min(p[0] for p in local)
            raise SceneError(f"{bench.path}: the support point ({x:.3f}, {y:.3f}, {z:.3f}) is farther than "
                             f"{WRIST_REACH:.3f} m (to the wrist above it) from both shoulders wherever the robot "
                             f"stands: the supports span {depth:.1f} m x {width:.1f} m")
        x_0 = max(x_0, x - math.sqrt(room))
    x_0 = min(x_0, _clear_of_supports(_with_what_they_stand_on(bench, owners), yaw, shoulders_y, z_s, driving))
    for x, y, z in local if check_reach else ():
        reach = min(math.dist((x_0, s, z_s), (x, y, z + WRIST_ABOVE_SUPPORT)) for s in shoulders_y)
        if reach > MAX_WRIST_REACH:
            raise SceneError(f"{bench.path}: the support point ({x:.3f}, {y:.3f}, {z:.3f}) is {reach:.3f} m (to the "
                             f"wrist above it) from the nearer shoulder, beyond the arm's {MAX_WRIST_REACH} m, where "
                             f"the robot stands clear of the supports")
    arms = []
    for hand, y in zip(("left", "right"), shoulders_y):
        x, y_world = cos * x_0 - sin * y, sin * x_0 + cos * y
        base = Pose.from_xyz_rpy((x, y_world, z_s - SHOULDER_HEIGHT), (0.0, 0.0, yaw))
        arms.append(ArmSpec(hand, base, HOMES[0]))
    return tuple(arms)


def _with_what_they_stand_on(bench: BenchmarkScene, owners: list[BenchmarkObject]) -> list[BenchmarkObject]:
    """`owners` and the fixed objects under them (problem 4's target pads lie on a table,
    whose edge is nearer the robot than theirs)."""
    support = support_tree(bench)
    found = list(owners)
    for obj in owners:
        below = support[obj.name]
        while below is not None:
            under = bench.object(below)
            if not under.moveable and under not in found:
                found.append(under)
            below = support[below]
    return found


def _clear_of_supports(owners: list[BenchmarkObject], yaw: float, shoulders_y: tuple[float, ...], z_s: float,
                       driving: bool = False) -> float:
    """The largest shoulder x (robot frame) that keeps each arm's base column (BASE_RADIUS
    round the arm's axis, from its base up to the shoulder) BASE_RADIUS in front of every
    fixed object of `owners` (those with the support regions served and what they stand
    on), by their bounding boxes.
    A `driving` robot's column reaches down to the floor (its base drives on it) and stands
    DRIVE_GAP further back."""
    cos, sin = math.cos(yaw), math.sin(yaw)
    limit = math.inf
    for obj in owners:
        world = np.array([obj.pose.transform_point(tuple(v)) for v in scene_mesh(obj.mesh_path).vertices.tolist()])
        x = cos * world[:, 0] + sin * world[:, 1]
        y = -sin * world[:, 0] + cos * world[:, 1]
        if world[:, 2].min() > z_s or (not driving and world[:, 2].max() < z_s - SHOULDER_HEIGHT):
            continue
        if any(y.min() < s + BASE_RADIUS and y.max() > s - BASE_RADIUS for s in shoulders_y):
            limit = min(limit, float(x.min()) - BASE_RADIUS - (DRIVE_GAP if driving else 0.0))
    return limit


# -- rule (ii): PDDL names to XML names -----------------------------------------------------


def _folded(name: str) -> str:
    return name.lower().replace("-", "").replace("_", "")


def _initials(name: str) -> str:
    """Alphabetic initials of the words, then the trailing number: stick_blue1 -> sb1."""
    words = [word for word in re.split(r"[_\-\d]+", name.lower()) if word]
    number = re.search(r"\d+$", name)
    return "".join(word[0] for word in words) + (number.group(0) if number else "")


def _any_order(name: str) -> tuple[str, str]:
    """A name's letters in any order, and its trailing number: bs1 and sb1 alike."""
    folded = _folded(name)
    number = re.search(r"\d+$", folded)
    digits = number.group(0) if number else ""
    return "".join(sorted(folded[:len(folded) - len(digits)])), digits


def _last_word(name: str) -> str:
    """The name's last word (split at '_' and '-'): block_a -> a."""
    return _folded(re.split(r"[_\-]", name)[-1])


def match_name(pddl: str, xml_names: Iterable[str], where: str = "") -> str | None:
    """The XML name a PDDL object stands for (rule ii), or None; two candidates at one
    rule are a SceneError naming both."""
    return _match_name(pddl, tuple(xml_names), where)


@functools.lru_cache(maxsize=4096)  # asked for every argument of every check: a pure function of strings
def _match_name(pddl: str, names: tuple[str, ...], where: str) -> str | None:
    for rule in (lambda n: n == pddl, lambda n: _folded(n) == _folded(pddl),
                 lambda n: _initials(n) == _folded(pddl), lambda n: _any_order(_initials(n)) == _any_order(pddl),
                 lambda n: _last_word(n) == _folded(pddl)):
        found = [name for name in names if rule(name)]
        if len(found) > 1:
            raise SceneError(f"{where}the PDDL object {pddl!r} may be {found[0]!r} or {found[1]!r}")
        if found:
            return found[0]
    return None


def match_names(pddl_names: Iterable[str], xml_names: Iterable[str], where: str = "") -> dict[str, str]:
    """PDDL name -> XML name for every PDDL object that names one (rule ii)."""
    names = list(xml_names)
    matched = {}
    for pddl in pddl_names:
        found = match_name(pddl, names, where)
        if found is not None:
            matched[pddl] = found
    return matched
