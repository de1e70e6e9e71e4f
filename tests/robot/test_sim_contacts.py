"""The replayer's own contact judge: PyBullet's contact queries, its rules and its tolerance.

Nothing of the planner's geometry is used to build these cases: configurations come from
PyBullet's IK in the replayer's own client or are written out, and the verdicts are
PyBullet's penetration depths filtered by `attachments.robot.sim_contacts`' rules.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import pybullet
import pytest

from attachments.robot.pose import Pose, UprightPose, quaternion_from_rpy
from attachments.robot.scene import ObjectSpec, load_scene
from attachments.robot.sim_contacts import PENETRATION_TOLERANCE, ContactJudge, Holding
from attachments.robot.sim_robot import SimRobot
from attachments.robot.sim_state import RobotRecord
from attachments.robot.sim_world import BASE, SimWorld

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "demo1.toml"
HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
# Found by sampling: the left arm folded so that link5 cuts 26 mm into its own hand.
FOLDED = (-1.3, -0.6, -1.6, -1.5, 2.6, 0.4, -0.5)


@pytest.fixture(scope="module")
def world():
    scene = load_scene(SCENE)
    world = SimWorld(scene)
    yield world
    world.close()


@pytest.fixture
def record(world: SimWorld) -> RobotRecord:
    record = RobotRecord(world.scene, world)
    record.place_all()
    return record


def pairs(contacts) -> set[tuple[str, str]]:
    return {(contact.a, contact.b) for contact in contacts}


def grasp_configuration(world: SimWorld, hand: str, obj: str) -> tuple[float, ...]:
    """PyBullet's own IK for a top grasp of `obj` (its TCP 7.5 cm above the base, as the
    scene's grasp says), checked by PyBullet's forward kinematics."""
    arm = world.arms[hand]
    spec = world.scene.object(obj)
    pose = spec.initial_pose
    target = (pose.x, pose.y, pose.z + world.scene.grasp(spec.kind, "top").tcp_offset[2])
    world.set_arm(hand, HOME)
    q = HOME
    for _ in range(5):
        solution = pybullet.calculateInverseKinematics(arm.body, arm.tcp_link, target,
                                                       quaternion_from_rpy(math.pi, 0.0, 0.0),
                                                       maxNumIterations=200, residualThreshold=1e-6,
                                                       physicsClientId=world.client)
        q = tuple(solution[:7])
        world.set_arm(hand, q)
    assert math.dist(world.tcp_pose(hand, q).position, target) < 0.002
    return q


def test_the_replayer_does_not_load_the_planners_geometry() -> None:
    script = ("import sys\nfrom attachments.robot.sim_robot import SimRobot\n"
              "banned = ['attachments.robot.collision', 'attachments.robot.world', 'attachments.robot.motion',\n"
              "          'attachments.robot.link_geometry', 'attachments.robot.workcell', 'fcl', 'ompl']\n"
              "print([name for name in banned if name in sys.modules])\n")
    run = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"


def test_the_shipped_scene_is_free_and_stays_free_at_home(world: SimWorld, record: RobotRecord) -> None:
    assert ContactJudge(world).everything(record.holding()) == []


def test_penetration_up_to_the_tolerance_is_touching(world: SimWorld, record: RobotRecord) -> None:
    """Two cups side by side, overlapping by 0.5 mm (touching) and by 2 mm (a collision)."""
    judge = ContactJudge(world)
    cup2 = world.scene.object("cup2").initial_pose
    width = 2 * world.scene.object("cup1").radius
    for overlap, expected in ((0.5e-3, []), (2e-3, [("cup1", "cup2")])):
        record.objects["cup1"] = UprightPose(cup2.x + width - overlap, cup2.y, cup2.z, 0.0)
        record.place_all()
        found = judge.objects(["cup1"], record.holding())
        assert sorted(pairs(found)) == expected
        if found:
            assert found[0].depth == pytest.approx(overlap, abs=1e-4)
    assert PENETRATION_TOLERANCE == 0.001


def test_an_object_sunk_into_the_table_collides_with_it(world: SimWorld, record: RobotRecord) -> None:
    cup = world.scene.object("cup1").initial_pose
    record.objects["cup1"] = UprightPose(cup.x, cup.y, world.scene.tables[0].top_z - 0.003, 0.0)
    record.place_all()
    found = ContactJudge(world).objects(["cup1"], record.holding())
    assert pairs(found) == {("cup1", "table")}
    assert found[0].depth == pytest.approx(0.003, abs=1e-4)


def test_only_the_hand_that_grips_an_object_may_touch_it(world: SimWorld, record: RobotRecord) -> None:
    """Fingers closed 5 mm into cup2 from a top grasp: allowed while gripped, not otherwise."""
    judge = ContactJudge(world)
    q = grasp_configuration(world, "left", "cup2")
    record.arms["left"] = q
    record.fingers["left"] = world.scene.object("cup2").radius - 0.005
    record.place_all()
    free = judge.moving("left", None, Holding())
    assert {b for a, b in pairs(free)} == {"cup2"}
    assert {a for a, b in pairs(free)} <= {"left/panda_leftfinger", "left/panda_rightfinger", "left/panda_hand"}
    gripped = Holding(grips=(("cup2", "left"),))
    assert judge.moving("left", "cup2", gripped) == []
    # The right hand may not touch what the left grips.
    assert ("cup2", "left/panda_leftfinger") not in pairs(judge.objects(["cup2"], gripped))
    assert judge.objects(["cup2"], Holding(grips=(("cup2", "right"),)))  # held "by the right": left collides


def test_self_collision_and_the_two_arms(world: SimWorld, record: RobotRecord) -> None:
    judge = ContactJudge(world)
    assert judge.moving("left", None, Holding()) == []  # adjacent links meet at their joints: allowed
    record.arms["left"] = FOLDED
    record.place_all()
    assert ("left/panda_link5", "left/panda_hand") in pairs(judge.moving("left", None, Holding()))
    record.arms["left"] = (-1.2, *HOME[1:])
    record.arms["right"] = (1.2, *HOME[1:])
    record.place_all()
    assert ("left/panda_link7", "right/panda_link7") in pairs(judge.moving("left", None, Holding()))


def test_the_robot_reports_a_folding_path_by_the_links_that_met() -> None:
    with SimRobot(SCENE) as robot:
        robot.begin_action(1, "fold", ["left"])
        robot.execute_path("left", [HOME, FOLDED], shorten=False)
        report = robot.report()
    assert len(report.collisions) == 1
    collision = report.collisions[0]
    assert ("left/panda_link5", "left/panda_hand") in collision.pairs
    assert collision.depth > 0.02 and collision.last == pytest.approx(1.0)  # the path ends folded (waypoint 1)
    assert collision.describe().startswith("step 1 fold(left): execute_path at waypoints ")


def test_a_scene_whose_objects_overlap_is_reported_before_the_first_action(tmp_path: Path) -> None:
    scene = tmp_path / "overlap.toml"
    scene.write_text(SCENE.read_text().replace("position = [0.66, 0.12]", "position = [0.62, -0.05]"))
    with SimRobot(scene) as robot:
        report = robot.report()
    assert [(c.action, c.pairs) for c in report.collisions] == [("initial state", (("cup1", "cup2"),))]
    assert not report.ok


# --- true depth: PyBullet's collision margins taken off --------------------------------------------

# A 0.1 m cube, its frame at the middle of its base (as a movable mesh's is).
CUBE_OBJ = "\n".join(
    [f"v {x} {y} {z}" for x in (-0.05, 0.05) for y in (-0.05, 0.05) for z in (0.0, 0.1)]
    + ["f 1 3 4", "f 1 4 2", "f 5 6 8", "f 5 8 7", "f 1 2 6", "f 1 6 5",
       "f 3 7 8", "f 3 8 4", "f 1 5 7", "f 1 7 3", "f 2 4 8", "f 2 8 6"]) + "\n"


@pytest.fixture(scope="module")
def cube_world(tmp_path_factory: pytest.TempPathFactory):
    """demo1 with its cups replaced by two movable cube meshes (convex: PyBullet hulls)."""
    path = tmp_path_factory.mktemp("cubes") / "cube.obj"
    path.write_text(CUBE_OBJ)
    scene = load_scene(SCENE)
    cubes = tuple(ObjectSpec(name, "cube", math.hypot(0.05, 0.05), 0.1, UprightPose(1.0, y, 0.702, 0.0), path)
                  for name, y in (("cube1", -0.6), ("cube2", -0.4)))
    world = SimWorld(dataclasses.replace(scene, objects=cubes))
    yield world
    world.close()


def test_the_world_measures_pybullets_margins(cube_world: SimWorld) -> None:
    """PyBullet reports distances 1 mm short per convex mesh (a Panda link, a hull), none
    for boxes and cylinders; the world knows it for each pair of its links."""
    world = cube_world
    arm, table, cube = world.arms["left"], world.box_bodies["table"], world.object_bodies["cube1"]
    assert world.margins[("hull", "hull")] == pytest.approx(0.002, abs=1e-5)
    assert world.margins[("box", "box")] == pytest.approx(0.0, abs=1e-6)
    assert world.margin(cube, BASE, table, BASE) == pytest.approx(0.001, abs=1e-5)
    assert world.margin(arm.body, arm.link_names.index("panda_hand"), table, BASE) == pytest.approx(0.001, abs=1e-5)
    assert world.margin(arm.body, 3, world.arms["right"].body, 5) == pytest.approx(0.002, abs=1e-5)
    assert world.margin(arm.body, 3, cube, BASE) == pytest.approx(0.002, abs=1e-5)


@pytest.mark.parametrize("gap, expected", [(0.5e-3, []), (-0.5e-3, []), (-2e-3, [("cube1", "cube2")])])
def test_two_meshes_collide_by_their_true_depth(cube_world: SimWorld, gap: float, expected: list) -> None:
    """Two cube meshes side by side in the air, 0.5 mm apart, 0.5 mm into each other
    (touching) and 2 mm into each other (a collision). PyBullet reports them 2 mm closer."""
    world = cube_world
    world.set_object_pose("cube1", Pose((1.0, -0.6, 1.0)))
    world.set_object_pose("cube2", Pose((1.0, -0.6 + 0.1 + gap, 1.0)))
    reported = min(point[8] for point in pybullet.getClosestPoints(
        world.object_bodies["cube1"], world.object_bodies["cube2"], 0.01, physicsClientId=world.client))
    assert reported == pytest.approx(gap - 0.002, abs=1e-5)
    found = ContactJudge(world).objects(["cube1"], Holding())
    assert sorted(pairs(found)) == expected
    if found:
        assert found[0].depth == pytest.approx(-gap, abs=1e-5)


@pytest.mark.parametrize("sunk, expected", [(0.5e-3, []), (2e-3, [("cube1", "table")])])
def test_a_mesh_sunk_into_the_table_by_its_true_depth(cube_world: SimWorld, sunk: float, expected: list) -> None:
    world = cube_world
    top = world.scene.tables[0].top_z
    world.set_object_pose("cube1", Pose((1.0, -0.6, top - sunk)))
    world.set_object_pose("cube2", Pose((1.0, -0.4, 1.0)))
    found = ContactJudge(world).objects(["cube1"], Holding())
    assert sorted(pairs(found)) == expected
    if found:
        assert found[0].depth == pytest.approx(sunk, abs=1e-5)
