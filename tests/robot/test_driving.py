"""A robot whose base drives between stations (benchmark_import rule ix, `driving`), on a
hand-written benchmark scene: two tables 3 m apart, one cube, and optionally a pillar in
the corridor between them.  Real PyBullet, FCL and OMPL throughout."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from attachments.robot.benchmark_import import BASE_RADIUS, DRIVE_GAP, load_benchmark_as_scene
from attachments.robot.driving import apply_drive, base_path, check_drive, station_for
from attachments.robot.primitives import eager
from attachments.robot.robot_state import BASE_ENTITY
from attachments.robot.scene import Scene
from attachments.robot.sim_robot import SimRobot
from attachments.robot.support_moves import apply_pick_up, check_pick_up
from attachments.robot.witnesses import DriveWitness, PickWitness
from attachments.robot.workcell import Workcell
from tamp.attachment import Deferred, Failure

TABLE_TOP = 0.5


def box_obj(x: tuple[float, float], y: tuple[float, float], z: tuple[float, float]) -> str:
    """An axis-aligned box as OBJ text (quads)."""
    vertices = "".join(f"v {a} {b} {c}\n" for a in x for b in y for c in z)
    return vertices + "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n"


def _obj(name: str, x: float, y: float, z: float, geom: str, moveable: bool = False, extra: str = "") -> str:
    return (f"<obj><name>{name}</name><geom>{geom}</geom><pose>1 0 0 {x}  0 1 0 {y}  0 0 1 {z}</pose>"
            f"<moveable>{'true' if moveable else 'false'}</moveable>{extra}</obj>")


TABLE_SUPPORT = (f"<sssp><xmin>-0.2</xmin><xmax>0.2</xmax><ymin>-0.3</ymin><ymax>0.3</ymax>"
                 f"<zmin>{TABLE_TOP}</zmin><zmax>{TABLE_TOP}</zmax></sssp>")
CUBE = ("<grasps><gc type='top'><template>0 0 -1 0  0 -1 0 0  -1 0 0 0.03</template><axis>0 0 1</axis></gc>"
        "</grasps><sop><template>1 0 0 0 1 0 0 0 1</template><axis>0 0 1</axis><distance>0</distance></sop>")


def write_two_tables(folder: Path, pillar: bool = False, second_y: float = 3.0, cubes: int = 1) -> Path:
    """Tables at (1.5, 0) and (1.5, second_y), `cubes` cubes on the first; the robot looks along +x."""
    meshes = folder / "meshes"
    meshes.mkdir(parents=True, exist_ok=True)
    (meshes / "table.obj").write_text(box_obj((-0.25, 0.25), (-0.35, 0.35), (0.0, TABLE_TOP)))
    (meshes / "cube.obj").write_text(box_obj((-0.02, 0.02), (-0.02, 0.02), (0.0, 0.04)))
    (meshes / "pillar.obj").write_text(box_obj((-0.1, 0.1), (-0.1, 0.1), (0.0, 1.5)))
    objects = [_obj("table_a", 1.5, 0.0, 0.0, "table.obj", extra=TABLE_SUPPORT + "<attachments><name>cube</name>"
                    "</attachments>"),
               _obj("table_b", 1.5, second_y, 0.0, "table.obj", extra=TABLE_SUPPORT),
               _obj("cube", 1.45, 0.1, TABLE_TOP, "cube.obj", moveable=True, extra=CUBE)]
    objects += [_obj(f"cube{k}", 1.45, 0.1 - 0.06 * k, TABLE_TOP, "cube.obj", moveable=True, extra=CUBE)
                for k in range(2, cubes + 1)]
    if pillar:
        objects.append(_obj("pillar", 0.9, 1.5, 0.0, "pillar.obj"))
    scenes = folder / "scene_xml"
    scenes.mkdir(parents=True, exist_ok=True)
    path = scenes / f"{'pillar' if pillar else 'tables'}-{second_y}-{cubes}.xml"
    path.write_text("<problem>\n<objects>\n" + "\n".join(objects) + "\n</objects>\n</problem>\n")
    return path


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_two_tables(tmp_path_factory.mktemp("two_tables"))


@pytest.fixture(scope="module")
def cell(scene_file: Path):
    with Workcell(load_benchmark_as_scene(scene_file)) as workcell:
        yield workcell


def test_supports_no_one_placement_reaches_get_a_station_each_clear_of_their_table(scene_file: Path) -> None:
    scene = load_benchmark_as_scene(scene_file)
    assert [station.serves for station in scene.stations] == [("table_a",), ("table_b",)]
    assert scene.robot.arms == scene.stations[0].arms  # the robot starts at the first
    for station, table_y in zip(scene.stations, (0.0, 3.0)):
        for arm in station.arms:
            x, y, _ = arm.base.position
            assert x <= 1.25 - BASE_RADIUS - DRIVE_GAP + 1e-9  # the column stands before the table's front
            assert abs(y - table_y) < 0.35
    assert station_for(scene, (1.45, 0.1, TABLE_TOP)) == 0 and station_for(scene, (1.5, 3.1, TABLE_TOP)) == 1


def test_a_scene_one_placement_reaches_has_no_stations(tmp_path: Path) -> None:
    assert load_benchmark_as_scene(write_two_tables(tmp_path, second_y=0.75)).stations == ()


def test_a_free_drive_is_a_witness_and_a_pillar_in_the_corridor_blocks_it(cell: Workcell, tmp_path: Path) -> None:
    state = cell.initial_state()
    drive = check_drive(cell, state, 1)
    assert isinstance(drive, Deferred) and isinstance(drive.witness, DriveWitness)
    assert drive.witness.homes == ()  # the arms are home already
    corners = drive.witness.base_path
    assert len(corners) == 4 and corners[0][:2] == pytest.approx(cell.scene.stations[0].centre)
    assert corners[-1][:2] == pytest.approx(cell.scene.stations[1].centre)
    arrived = apply_drive(state, drive.witness, cell)
    assert arrived.station == 1 and arrived.objects == state.objects
    with Workcell(load_benchmark_as_scene(write_two_tables(tmp_path, pillar=True))) as blocked_cell:
        blocked = check_drive(blocked_cell, blocked_cell.initial_state(), 1)
    assert isinstance(blocked, Failure) and blocked.reason == "drive-blocked"
    assert blocked.culprits == frozenset({BASE_ENTITY})  # the pillar is fixed: only where the base was matters


def test_a_pick_at_another_station_drives_there_first(cell: Workcell) -> None:
    start = cell.initial_state()
    away = apply_drive(start, eager(check_drive(cell, start, 1), start), cell)  # the base at table_b
    outcome = check_pick_up(cell.at_station(1), away, "cube", (0.0, 0.5))
    witness = eager(outcome, away)
    assert isinstance(witness, tuple) and isinstance(witness[0], DriveWitness) and isinstance(witness[1], PickWitness)
    assert (witness[0].start, witness[0].end) == (1, 0)
    picked = apply_pick_up(cell, away, witness)
    assert picked.station == 0 and picked.held_object(witness[1].hand) == "cube"


def test_the_replay_drives_the_base_and_judges_the_way(scene_file: Path, tmp_path: Path) -> None:
    scene: Scene = load_benchmark_as_scene(scene_file)
    corners = base_path(scene, 0, 1)
    with SimRobot(scene_file) as robot:
        robot.drive("station2", corners)
        report = robot.report()
        assert not report.collisions and not report.faults, report.lines()
        assert robot.state.station == 1
        for arm, spec in zip(sorted(robot.state.bases), sorted(scene.stations[1].arms, key=lambda a: a.hand)):
            assert robot.state.bases[arm].position == pytest.approx(spec.base.position)
    pillar = write_two_tables(tmp_path, pillar=True)
    straight = (corners[0], (0.9, 0.0, corners[0][2]), (0.9, 3.0, corners[0][2]), corners[-1])
    with SimRobot(pillar) as robot:
        robot.drive("station2", straight)  # through the pillar at (0.9, 1.5)
        assert any("pillar" in line for line in robot.report().lines())
        robot.drive("nowhere", corners)
        assert any("no such station" in fault for fault in robot.report().faults)
    with SimRobot(scene_file) as robot:
        robot.drive("station2", ((0.0, 0.0, 0.0),) + corners[1:])
        assert any("the path starts" in fault for fault in robot.report().faults)


def test_a_drive_leaves_a_straight_corridor_of_checked_poses(scene_file: Path) -> None:
    from attachments.robot.driving import DRIVE_STEP, TURN_STEP, checked_poses

    corners = base_path(load_benchmark_as_scene(scene_file), 0, 1)
    poses = checked_poses(corners)
    assert poses[0] == corners[0] and poses[-1] == pytest.approx(corners[-1])
    for a, b in zip(poses, poses[1:]):
        assert math.dist(a[:2], b[:2]) <= DRIVE_STEP + 1e-9
        assert abs(math.remainder(b[2] - a[2], math.tau)) <= TURN_STEP + 1e-9


def _scene_wide_first_obstacle(cell: Workcell, state, end: int) -> str | None:
    """The drive's first obstacle found as the whole scene at once: at each checked pose,
    the robot's hull against every body, then each column against the tables (FCL's
    broad phase over all of them), the first body in the scene's order that collides."""
    import fcl

    from attachments.robot.collision import _convex_geometry, fcl_transform
    from attachments.robot.driving import _body_points, _column_points, _mesh_shape, base_frame, base_pose, checked_poses, home_state
    from attachments.robot.link_geometry import convex_hull

    scene = cell.scene
    state = home_state(cell, state)
    frame = base_frame(base_pose(scene.stations[state.station]))
    points = _body_points(cell, state, frame)
    moving = [fcl.CollisionObject(_convex_geometry(convex_hull(points)))]
    moving += [fcl.CollisionObject(_convex_geometry(convex_hull(_column_points(arm.base, frame))))
               for arm in scene.robot.arms]
    served = {owner for station in scene.stations for owner in station.serves}
    bodies = [(body.name, fcl.CollisionObject(_mesh_shape(body.mesh_path), fcl_transform(body.pose)))
              for body in scene.fixed_meshes]
    tables = [(name, obj) for name, obj in bodies if name in served]
    bodies += [(name, fcl.CollisionObject(_mesh_shape(scene.object(name).mesh_path), fcl_transform(p.to_pose())))
               for name, p in state.resting_objects()]
    groups = [(moving[0], bodies)] + [(column, tables) for column in moving[1:]]
    for pose in checked_poses(base_path(scene, state.station, end)):
        transform = fcl_transform(base_frame(pose))
        for shape, named in groups:
            shape.setTransform(transform)
            manager = fcl.DynamicAABBTreeCollisionManager()
            manager.registerObjects([obj for _, obj in named])
            manager.setup()
            data = fcl.CollisionData(request=fcl.CollisionRequest())
            manager.collide(shape, data, fcl.defaultCollisionCallback)
            if data.result.is_collision:
                return next(name for name, obj in named
                            if fcl.collide(shape, obj, fcl.CollisionRequest(), fcl.CollisionResult()) > 0)
    return None


def test_the_per_body_sweep_finds_the_obstacle_the_scene_wide_sweep_finds(tmp_path: Path) -> None:
    """Random placements of five cubes about the corridor (at any height: the hull of the
    arms is above the floor), with and without a cube held, asked twice (the second time
    from what was kept): the same first obstacle as sweeping the whole scene at each pose."""
    import random
    from dataclasses import replace

    from attachments.robot.driving import _first_obstacle, home_state
    from attachments.robot.pose import UprightPose

    generator = random.Random(7)
    scene_file = write_two_tables(tmp_path, cubes=5)
    with Workcell(load_benchmark_as_scene(scene_file)) as cell:
        start = cell.initial_state()
        held = apply_pick_up(cell, start, eager(check_pick_up(cell, start, "cube", (0.0, 0.5)), start))
        answers = []
        for trial in range(40):
            state = held if trial % 2 else start
            objects = tuple((name, UprightPose(generator.uniform(0.2, 1.3), generator.uniform(-0.6, 3.6),
                                               generator.uniform(0.0, 1.2),
                                               generator.uniform(-3.1, 3.1)))
                            if isinstance(placement, UprightPose) and generator.random() < 0.6 else (name, placement)
                            for name, placement in state.objects)
            state = replace(state, objects=objects)
            path = base_path(cell.scene, 0, 1)
            expected = _scene_wide_first_obstacle(cell, state, 1)
            assert _first_obstacle(cell, home_state(cell, state), 1, path) == expected
            assert _first_obstacle(cell, home_state(cell, state), 1, path) == expected
            answers.append(expected)
    assert None in answers and len(set(answers)) >= 3  # free drives and several cubes met first


def test_what_a_pick_up_and_a_put_on_read_follows_the_witnesses(cell: Workcell) -> None:
    """`effect_reads` on real witnesses: the cube picked at the first table reads itself,
    the arm at its grasp anything; put on the second table (a drive there first, the arms
    sent home) the cube reads nothing (a fixed table), the arms nothing, the base the cube's."""
    from attachments.robot.effect_reads import picked_up_reads, put_on_reads
    from attachments.robot.robot_state import RobotState
    from attachments.robot.support_moves import apply_put_on, check_put_on

    start = cell.initial_state()
    picked = apply_pick_up(cell, start, eager(check_pick_up(cell, start, "cube", (0.0, 0.5)), start))
    hand = next(h for h in cell.scene.robot.hands if picked.held_object(h) == "cube")
    before, after = RobotState(cell, start), RobotState(cell, picked)
    changed = {name for name, value in after.entities().items() if before.entities().get(name) != value}
    assert changed == {"cube", hand}
    assert picked_up_reads(before, after, "cube", changed) == {"cube": ("cube",), hand: None}
    witness = None
    for k in range(1, 40):  # a spot on the second table that the put reaches
        witness = eager(check_put_on(cell, picked, "cube", "table_b", (k / 40, 0.5, 0.5)), picked)
        if witness is not None:
            break
    assert witness is not None
    put = apply_put_on(cell, picked, witness)
    before, after = after, RobotState(cell, put)
    changed = {name for name, value in after.entities().items() if before.entities().get(name) != value}
    assert {"cube", hand, BASE_ENTITY} <= changed
    reads = put_on_reads(before, after, "cube", "table_b", changed)
    assert reads["cube"] == () and reads[hand] == () and reads[BASE_ENTITY] == ()
