"""The RA-L 2018 TAMP benchmarks' Hanoi, from the benchmark's own files: the import rules
(robot placement, names, grasps), a move's pick, and the whole solve with its replay.

Tests that read the benchmark carry the ``rss2018`` marker (--rss2018 DIR or
TAMP_RSS2018, else skipped saying so); the solve and the replay are also ``slow``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import helpers
from attachments.robot.benchmark_import import (FINGER_OPEN, SHOULDER_ABOVE_SUPPORTS, SHOULDER_HEIGHT,
                                                WRIST_ABOVE_SUPPORT, WRIST_REACH, load_benchmark_as_scene, match_name, match_names,
                                                panda_tcp, support_points)
from attachments.robot.meshes import read_obj
from attachments.robot.pose import Pose
from attachments.robot.scene import RESTING_CLEARANCE, SceneError
from attachments.robot.scene_xml import load_benchmark_scene
from attachments.robot.workcell import Workcell
from tamp.sampling import halton

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = ROOT / "pddl" / "rss2018" / "hanoi" / "domain.pddl"
HANOI3 = "problem1/hanoi_xml/hanoi3.xml"


def test_names_match_exactly_then_folded_then_by_initials() -> None:
    names = ["disc1", "disc2", "peg1", "blue_tray", "stick_blue1", "stick_red1"]
    assert match_name("peg1", names) == "peg1"
    assert match_name("blue-tray", names) == "blue_tray"
    assert match_name("d1", names) == "disc1"
    assert match_name("sb1", names) == "stick_blue1"  # initials in the XML name's word order
    assert match_name("bs1", names) == "stick_blue1"  # then in any order (the clutter problem's names)
    assert match_name("rs1", names) == "stick_red1"
    assert match_name("a", ["block_a", "table"]) == "block_a"  # the last word
    assert match_names(["d2", "peg1", "x"], names) == {"d2": "disc2", "peg1": "peg1"}


def test_an_ambiguous_name_is_an_error_naming_both() -> None:
    with pytest.raises(SceneError, match="'disc_a1' or 'door_a1'"):
        match_name("da1", ["disc_a1", "door_a1"])


def test_a_pr2_side_grasp_becomes_a_horizontal_panda_approach() -> None:
    """PR2 x (approach) -> Panda z, PR2 y -> Panda y, PR2 z -> Panda -x."""
    side = panda_tcp(Pose((0.0, 0.0, 0.12)))
    np.testing.assert_allclose(side.rotation_matrix(), [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-12)
    top_pr2 = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]])
    top = panda_tcp(Pose((0.0, 0.0, 0.06), tuple(Rotation.from_matrix(top_pr2).as_quat())))
    np.testing.assert_allclose(top.rotation_matrix(), [[1, 0, 0], [0, -1, 0], [0, 0, -1]], atol=1e-12)  # z down


@pytest.mark.rss2018
def test_hanoi3_imports_by_the_rules() -> None:
    path = helpers.rss2018_file(HANOI3)
    bench = load_benchmark_scene(path)
    scene = load_benchmark_as_scene(path)
    # (i) the arms face +x from the PR2's side; every support point within reach of a
    # shoulder (its wrist point), the farthest exactly at it; shoulders above the supports' middle height.
    points = support_points(bench.fixed_objects)
    shoulders = [arm.base * Pose((0.0, 0.0, SHOULDER_HEIGHT)) for arm in scene.robot.arms]
    assert [arm.hand for arm in scene.robot.arms] == ["left", "right"]
    for shoulder in shoulders:
        assert shoulder.orientation == pytest.approx((0.0, 0.0, 0.0, 1.0))
        middle = (min(p[2] for p in points) + max(p[2] for p in points)) / 2.0
        assert shoulder.position[2] == pytest.approx(middle + SHOULDER_ABOVE_SUPPORTS)
    wrists = [(x, y, z + WRIST_ABOVE_SUPPORT) for x, y, z in points]
    assert max(min(math.dist(s.position, w) for s in shoulders) for w in wrists) == pytest.approx(WRIST_REACH)
    assert shoulders[0].position[0] < 0.75  # in front of the pegs
    # (ii) the problem's names.
    assert match_names(["d1", "d2", "d3", "peg1", "peg2", "peg3"], bench.names) == {
        "d1": "disc1", "d2": "disc2", "d3": "disc3", "peg1": "peg1", "peg2": "peg2", "peg3": "peg3"}
    # (iii) one side grasp per disc, round the handle (3 cm) at 12 cm.
    for obj in scene.objects:
        (grasp,) = scene.grasps_for(obj.kind)
        assert grasp.tcp_offset == pytest.approx((0.0, 0.0, 0.12))
        assert grasp.finger_width == pytest.approx(0.03, abs=1e-4)
        assert grasp.finger_width < 2 * FINGER_OPEN
        assert obj.height == pytest.approx(0.125)
    assert [round(obj.radius, 3) for obj in scene.objects] == [0.03, 0.04, 0.05]
    # (iv) support points of the discs and pegs, the table's rectangle; static meshes.
    assert {s.owner for s in scene.supports if s.is_point} == {"disc2", "disc3", "peg1", "peg2", "peg3"}
    assert sorted(spec.name for spec in scene.fixed_meshes) == ["peg1", "peg2", "peg3", "table"]
    # (v) the stack stands on peg1, each disc the resting clearance above the one below.
    poses = {obj.name: obj.initial_pose for obj in scene.objects}
    assert (poses["disc3"].x, poses["disc3"].y, poses["disc3"].z) == pytest.approx((0.75, 0.075, 0.1))
    assert poses["disc2"].z == pytest.approx(0.1 + 0.065 + RESTING_CLEARANCE)
    assert poses["disc1"].z == pytest.approx(poses["disc2"].z + 0.065 + RESTING_CLEARANCE)


@pytest.mark.rss2018
def test_a_move_of_disc1_picks_it_and_a_covered_disc_is_not_moved() -> None:
    from attachments.robot.primitives import eager, plan_pick
    from attachments.robot.support_moves import check_move
    from attachments.robot.witnesses import PickWitness, PlaceWitness
    from attachments.robot.workcell import Workcell
    from tamp.attachment import Failure

    with Workcell(load_benchmark_as_scene(helpers.rss2018_file(HANOI3))) as cell:
        state = cell.initial_state()
        pick = next(w for k in range(6) if (w := plan_pick(cell, state, "right", "side", "disc1", (k / 6,))))
        assert pick.approach_path and pick.transit_path
        covered = check_move(cell, state, "disc2", "peg3", (0.0,) * 5)
        assert isinstance(covered, Failure) and covered.reason == "not-clear" and covered.culprits == {"disc1"}
        moved = next(w for n in range(24) if (w := eager(check_move(cell, state, "disc1", "peg3", halton(n, 5)),
                                                          state)))
        assert isinstance(moved[0], PickWitness) and isinstance(moved[1], PlaceWitness)
        peg3 = cell.scene.fixed_mesh("peg3").pose.position
        assert (moved[1].pose.x, moved[1].pose.y, moved[1].pose.z) == pytest.approx(
            (peg3[0], peg3[1], peg3[2] + RESTING_CLEARANCE))


@pytest.mark.rss2018
@pytest.mark.slow
def test_hanoi3_solves_in_seven_moves_validates_and_replays(tmp_path: Path) -> None:
    problem = helpers.rss2018_file("problem1/hanoi_pb_3.pddl")
    program = tmp_path / "h3.py"
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(problem), "--scene",
                           str(helpers.rss2018_file(HANOI3)), "--search", "wastar", "--program", str(program),
                           "--json"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    plan = [tuple(step.strip("()").split()) for step in json.loads(done.stdout)["plan"]]
    assert len(plan) == 7
    assert helpers.up_verdict(DOMAIN, problem, plan).valid
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    replay = subprocess.run([sys.executable, str(program)], cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=900)
    # The judge measures true depths (PyBullet's collision margins taken off, sim_contacts):
    # no collision, no faults, and the goal holds.
    assert "collisions: none" in replay.stdout, replay.stdout
    assert "faults: none" in replay.stdout, replay.stdout
    assert "goal: holds (3 atoms)" in replay.stdout, replay.stdout


@pytest.mark.rss2018
def test_a_benchmark_scene_runs_with_any_seed() -> None:
    """The importer's own workcell (rule vii's collision checks) leaves OMPL's process-wide
    seed to the run: --option seed=2 once raised "OMPL was already seeded with 1"."""
    problem = helpers.rss2018_file("problem1/hanoi_pb_3.pddl")
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(problem), "--scene",
                           str(helpers.rss2018_file(HANOI3)), "--option", "seed=2", "--json"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["status"] == "solved"


def test_an_unusable_xml_scene_is_an_input_error_naming_file_and_element(tmp_path: Path) -> None:
    scene = tmp_path / "scene.xml"
    scene.write_text("<problem><objects><obj><name>peg1</name></obj></objects></problem>")
    problem = tmp_path / "problem.pddl"
    problem.write_text("(define (problem p) (:domain hanoi) (:objects peg1 d1)\n"
                       " (:init (clear d1) (on d1 peg1) (smaller peg1 d1)) (:goal (on d1 peg1)))\n")
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(problem), "--scene", str(scene)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert f"{scene}: obj 'peg1': missing <geom>" in done.stderr


def test_fingertips_are_set_out_only_for_objects_the_stock_hand_cannot_hold() -> None:
    from attachments.robot.benchmark_import import fingertip_offset

    assert fingertip_offset([0.03, 0.05]) == 0.0  # 30 mm of room left in an 80 mm hand
    assert fingertip_offset([0.06]) == 0.0  # exactly the clearance
    assert fingertip_offset([0.08]) == pytest.approx(0.01)  # blocksworld's cubes: a 20-100 mm hand
    assert fingertip_offset([0.0805]) == pytest.approx(0.011)  # whole millimetres, rounded up


def test_the_wide_hand_moves_only_the_finger_joints(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Real PyBullet: the fingertips of the offset hand are 2 x offset further apart at
    every opening, and the rest of the arm is where it was."""
    import pybullet
    import pybullet_data

    from attachments.robot.wide_hand import wide_hand_urdf

    monkeypatch.setenv("TAMP_CACHE_DIR", str(tmp_path))
    stock = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
    wide = wide_hand_urdf(stock, 0.01)
    assert wide.parent == tmp_path / "hands" and wide_hand_urdf(stock, 0.0) == stock
    client = pybullet.connect(pybullet.DIRECT)
    try:
        gaps, hands = [], []
        for path in (stock, wide):
            body = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
            for finger in (9, 10):
                pybullet.resetJointState(body, finger, 0.02, physicsClientId=client)
            left, right = (np.array(pybullet.getLinkState(body, k, physicsClientId=client)[4]) for k in (9, 10))
            gaps.append(float(np.linalg.norm(left - right)))
            hands.append(pybullet.getLinkState(body, 8, physicsClientId=client)[4])
        assert gaps[1] - gaps[0] == pytest.approx(0.02, abs=1e-6)
        assert hands[0] == pytest.approx(hands[1])
    finally:
        pybullet.disconnect(client)


BLOCKS_C = "problem2/blocksworld_xml/blocksworldC.xml"


@pytest.mark.rss2018
def test_blocksworld_imports_with_wide_fingertips_a_folded_home_and_the_arms_clear_of_the_table() -> None:
    from attachments.robot.benchmark_import import BASE_RADIUS, HOMES, MAX_WRIST_REACH
    from attachments.robot.workcell import Workcell

    path = helpers.rss2018_file(BLOCKS_C)
    bench = load_benchmark_scene(path)
    scene = load_benchmark_as_scene(path)
    # (vi) 80 mm cubes: fingertips 10 mm out; the grasp closes each finger to 30 mm.
    assert scene.robot.finger_offset == pytest.approx(0.01)
    assert all(grasp.finger_width == pytest.approx(0.08, abs=1e-3) for grasp in scene.grasps)
    # (i) the table's front edge (x 0.26) is not under an arm's base; every support point
    # is within the arm's reach of the nearer shoulder (its wrist point).
    shoulders = [arm.base * Pose((0.0, 0.0, SHOULDER_HEIGHT)) for arm in scene.robot.arms]
    table = bench.object("table")
    front = min(table.pose.transform_point(tuple(v))[0] for v in read_obj(table.mesh_path).vertices.tolist())
    assert all(s.position[0] <= front - BASE_RADIUS + 1e-9 for s in shoulders)
    for x, y, z in support_points(bench.fixed_objects):
        assert min(math.dist(s.position, (x, y, z + WRIST_ABOVE_SUPPORT)) for s in shoulders) <= MAX_WRIST_REACH
    # (vii) the ready pose hits the ceiling, so both arms rest folded lower, free.
    assert all(arm.home == HOMES[1] for arm in scene.robot.arms)
    with Workcell(scene) as cell:
        state = cell.initial_state()
        assert cell.checker.colliding_pairs(state, "left", HOMES[0])  # the ceiling
        assert not any(cell.checker.in_collision(state, arm.hand, arm.home) for arm in scene.robot.arms)


@pytest.mark.rss2018
def test_a_block_is_picked_only_free_on_top_and_put_on_a_block_or_a_tray() -> None:
    from attachments.robot.primitives import apply_pick, eager
    from attachments.robot.support_moves import apply_put, check_pick_up, check_put_on
    from attachments.robot.witnesses import MoveAwayWitness, PlaceWitness
    from attachments.robot.workcell import Workcell
    from tamp.attachment import Failure

    scene = load_benchmark_as_scene(helpers.rss2018_file("problem2/blocksworld_xml/blocksworldD.xml"))
    with Workcell(scene) as cell:
        state = cell.initial_state()
        covered = check_pick_up(cell, state, "block_b", (0.0, 0.0))  # block_d rests on it
        assert isinstance(covered, Failure) and covered.reason == "not-clear" and covered.culprits == {"block_d"}
        pick = next(w for n in range(12) if (w := eager(check_pick_up(cell, state, "block_d", halton(n + 1, 2)), state)))
        held = apply_pick(state, pick)
        assert held.held_object(pick.hand) == "block_d"
        put = next(w for n in range(36) if (w := eager(check_put_on(cell, held, "block_d", "table", halton(n + 1, 3)),
                                                         held)))
        assert isinstance(put[0], PlaceWitness) and isinstance(put[1], MoveAwayWitness)
        after = apply_put(held, put)
        assert after.arm(pick.hand) == cell.world.home(pick.hand)  # the arm is back home
        free = check_pick_up(cell, after, "block_b", (0.0, 0.0))
        assert not (isinstance(free, Failure) and free.reason == "not-clear")


BLOCKS_G = "problem2/blocksworld_xml/blocksworldG.xml"


def _first(check, state, count: int, dimensions: int):
    """The first of `count` Halton samples for which `check(u)` has a full witness."""
    from attachments.robot.primitives import eager

    return next((w for n in range(count) if (w := eager(check(halton(n + 1, dimensions)), state))), None)


@pytest.mark.rss2018
def test_a_put_records_the_grasp_and_sample_0_takes_the_block_back_the_same_way_at_the_low_tray() -> None:
    """The red tray is at the edge of the right arm's reach: IK from the arm's home finds
    few grasps there, IK from the configuration that set the block down finds it again."""
    from attachments.robot.primitives import eager
    from attachments.robot.support_moves import apply_pick_up, apply_put, check_pick_up, check_put_on
    from attachments.robot.witnesses import PickWitness

    with Workcell(load_benchmark_as_scene(helpers.rss2018_file(BLOCKS_G))) as cell:
        state = cell.initial_state()
        pick = _first(lambda u: check_pick_up(cell, state, "block_g", u), state, 24, 2)
        held = apply_pick_up(cell, state, pick)
        assert held.held_object("right") == "block_g"  # only the right arm reaches the red tray
        put = _first(lambda u: check_put_on(cell, held, "block_g", "red_tray", u), held, 12, 8)
        assert put is not None and len(put) == 2  # the place and the way home, no handover
        after = apply_put(held, put)
        down = after.placement("block_g").set_down_by
        assert down is not None and down.hand == "right" and down.grasp == held.placement("block_g").grasp_name
        assert down.grasp_yaw == pytest.approx(held.placement("block_g").grasp_yaw)
        assert down.configuration == put[0].place_configuration
        again = eager(check_pick_up(cell, after, "block_g", (0.9, 0.9), as_set_down=True), after)
        assert isinstance(again, PickWitness) and again.hand == "right"
        assert again.grasp_yaw == pytest.approx(down.grasp_yaw)


@pytest.mark.rss2018
def test_a_block_the_holding_arm_cannot_put_on_the_far_tray_passes_to_the_other_arm_on_the_table() -> None:
    from attachments.robot.support_moves import apply_pick_up, apply_put, check_pick_up, check_put_on, resting_on
    from attachments.robot.witnesses import MoveAwayWitness, PickWitness, PlaceWitness

    with Workcell(load_benchmark_as_scene(helpers.rss2018_file(BLOCKS_G))) as cell:
        state = cell.initial_state()
        held = apply_pick_up(cell, state, _first(lambda u: check_pick_up(cell, state, "block_g", u), state, 24, 2))
        assert held.held_object("right") == "block_g"
        put = _first(lambda u: check_put_on(cell, held, "block_g", "block_f", u), held, 12, 8)  # f: on the blue tray
        assert put is not None
        assert [type(part) for part in put] == [PlaceWitness, MoveAwayWitness, PickWitness, PlaceWitness,
                                                MoveAwayWitness]
        assert [part.hand for part in put] == ["right", "right", "left", "left", "left"]
        assert put[0].region == "table" and put[3].region == "block_f"
        taken, set_down = put[2].object_pose, put[0].pose
        assert (taken.x, taken.y, taken.z, taken.yaw) == (set_down.x, set_down.y, set_down.z, set_down.yaw)
        after = apply_put(held, put)
        assert resting_on(cell.scene, after, "block_f") == ("block_g",)
        assert after.arm("left") == cell.world.home("left") and after.arm("right") == cell.world.home("right")
        assert after.placement("block_g").set_down_by.hand == "left"


@pytest.mark.rss2018
def test_a_put_whose_stack_would_stand_in_the_way_of_the_arms_home_fails_blaming_the_stack() -> None:
    """Blocksworld C: a 3-block stack at the blue tray's near edge stands where the left arm
    rests; the put of its top block fails before any IK, blaming what it stands on."""
    from attachments.robot.handover import home_blocker
    from attachments.robot.pose import UprightPose
    from attachments.robot.support_moves import support_chain

    with Workcell(load_benchmark_as_scene(helpers.rss2018_file(BLOCKS_C))) as cell:
        state = cell.initial_state()
        for (x, y), blocked in (((0.261, 0.474), True), ((0.3, 0.6), False)):
            stacked = state.with_object("block_a", UprightPose(x, y, -0.203)).with_object(
                "block_b", UprightPose(x, y, -0.121))
            under = support_chain(cell.scene, stacked, "block_b")
            assert under == {"block_a", "block_b"}
            failure = home_blocker(cell, stacked, "left", "block_c", UprightPose(x, y, -0.039), lambda: under)
            if blocked:
                assert failure is not None and failure.reason == "home-blocked"
                assert failure.culprits == {"block_a", "block_b", "block_c", "left"}
            else:
                assert failure is None


BLOCKS_DOMAIN = ROOT / "pddl" / "rss2018" / "blocksworld" / "domain.pddl"
THREE_ON_THE_TABLE = """; Three blocks to stack on the table, no tray declared.
(define (problem three-on-the-table)
  (:domain blocksworld)
  (:objects table - surface a b c - objs)
  (:init (arm-empty))
  (:goal (and (on-surface a table) (on b a) (on c b))))
"""


@pytest.mark.rss2018
def test_the_overlap_screen_names_a_resting_disc_that_a_spot_cuts_into() -> None:
    """Disc1 (3 cm) set down beside disc3 (5 cm), at its height: 5 cm from its axis it cuts
    3 cm into it, 8.5 cm from it the two stand 5 mm apart; where disc2 stands it
    cuts into disc2, and on top of disc1's old spot it only touches what is below."""
    from attachments.robot.pose import UprightPose

    with Workcell(load_benchmark_as_scene(helpers.rss2018_file(HANOI3))) as cell:
        state = cell.initial_state()
        bottom, middle = state.placement("disc3"), state.placement("disc2")
        screen = cell.overlap_screen
        # (disc2's handle reaches down beside disc3, so either may be named first)
        assert screen.overlapping_object(state, "disc1", UprightPose(bottom.x + 0.05, bottom.y, bottom.z)) in {
            "disc2", "disc3"}
        assert screen.overlapping_object(state, "disc1", UprightPose(bottom.x + 0.085, bottom.y, bottom.z)) is None
        assert screen.overlapping_object(state, "disc1", UprightPose(middle.x, middle.y, middle.z)) == "disc2"
        assert screen.overlapping_object(state, "disc1", state.placement("disc1")) is None  # itself: not in the way
        on_top = state.placement("disc1")
        assert screen.overlapping_object(state, "disc2", UprightPose(on_top.x, on_top.y, on_top.z + 0.125)) is None


@pytest.mark.rss2018
@pytest.mark.slow
def test_hanoi_with_a_peg_too_close_for_the_two_largest_discs_has_no_plan(tmp_path: Path) -> None:
    """Hanoi 3 with peg2 moved to 8.1 cm from the others, less than the two largest discs need
    (5 + 4 cm): the largest can never leave peg1, and the search says so ("no plan exists")
    once it has run out of states, as on the benchmark's own Hanoi 5 and 6."""
    source = helpers.rss2018_file(HANOI3).read_text()
    peg2 = "1.000 0.000 0.000 0.850 0.000 1.000 0.000 0.000 0.000 0.000 1.000 0.100"
    assert peg2 in source
    (tmp_path / "xml").mkdir()
    (tmp_path / "hanoi_meshes").symlink_to(helpers.rss2018_file("problem1/hanoi_meshes"), target_is_directory=True)
    scene = tmp_path / "xml" / "close.xml"
    scene.write_text(source.replace(peg2, peg2.replace("0.850", "0.780")))
    problem = helpers.rss2018_file("problem1/hanoi_pb_3.pddl")
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(problem), "--scene", str(scene),
                           "--json", "--time-limit", "600"], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert done.returncode == 3, done.stderr  # the search space exhausted: no plan exists
    assert json.loads(done.stdout)["status"] == "unsolvable"

def _table_only_scene(folder: Path, ceiling: bool) -> Path:
    """Blocksworld C's scene with every block on the table (the trays stay, undeclared),
    with or without its ceiling; the meshes beside the XML's folder, as distributed."""
    import re

    source = helpers.rss2018_file("problem2/blocksworld_xml/blocksworldC.xml").read_text()
    moves = {"0.300 0.000 1.000 0.000 0.600 0.000 0.000 1.000 -0.200": "0.400 0.000 1.000 0.000 -0.150 0.000 0.000 1.000 -0.195",
             "0.300 0.000 1.000 0.000 -0.600 0.000 0.000 1.000 -0.650": "0.450 0.000 1.000 0.000 0.200 0.000 0.000 1.000 -0.195"}
    for old, new in moves.items():
        assert old in source
        source = source.replace(old, new)
    if not ceiling:
        source = re.sub(r"\s*<obj>\s*<name>table_ceiling</name>.*?</obj>", "", source, flags=re.S)
    (folder / "xml").mkdir(exist_ok=True)
    meshes = folder / "blocksworld_meshes"
    if not meshes.exists():
        meshes.symlink_to(helpers.rss2018_file("problem2/blocksworld_meshes"), target_is_directory=True)
    path = folder / "xml" / ("ceiling.xml" if ceiling else "open.xml")
    path.write_text(source)
    return path


@pytest.mark.rss2018
@pytest.mark.slow
def test_a_stack_too_tall_for_the_ceiling_has_no_plan_and_without_the_ceiling_it_has(tmp_path: Path) -> None:
    problem = tmp_path / "three.pddl"
    problem.write_text(THREE_ON_THE_TABLE)
    command = [sys.executable, "-m", "cli.main", "solve", str(BLOCKS_DOMAIN), str(problem), "--json", "--scene"]
    free = subprocess.run(command + [str(_table_only_scene(tmp_path, ceiling=False))], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert free.returncode == 0, free.stderr
    assert len(json.loads(free.stdout)["plan"]) == 4
    capped = subprocess.run(command + [str(_table_only_scene(tmp_path, ceiling=True))], cwd=ROOT,
                            capture_output=True, text=True, timeout=900)
    assert capped.returncode == 3, capped.stderr  # the search space exhausted: no plan exists
    assert json.loads(capped.stdout)["status"] == "unsolvable"


def _solve_blocksworld_and_replay(tmp_path: Path, letter: str, scene: str, *options: str) -> tuple[dict, str, str]:
    """`tamp solve` of blocksworld `letter` with --program and --validate, then the program
    replayed in a fresh process: the JSON answer, the solve's stderr, the replay's stdout."""
    problem = helpers.rss2018_file(f"problem2/blocksworld_pb_{letter}.pddl")
    program = tmp_path / f"{letter.lower()}.py"
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(BLOCKS_DOMAIN), str(problem), "--scene",
                           str(helpers.rss2018_file(scene)), "--program", str(program), "--validate", "--json",
                           *options],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    replay = subprocess.run([sys.executable, str(program)], cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=900)
    assert replay.returncode == 0, replay.stdout
    return json.loads(done.stdout), done.stderr, replay.stdout


@pytest.mark.rss2018
@pytest.mark.slow
def test_blocksworld_c_solves_validates_and_replays_with_the_goal_true(tmp_path: Path) -> None:
    result, stderr, replayed = _solve_blocksworld_and_replay(tmp_path, "C", BLOCKS_C)
    assert result["statistics"]["valid"] is True
    assert "(on-surface a blue-tray): the problem says it holds but robot.rests-on does not see it" in stderr
    plan = [tuple(step.strip("()").split()) for step in result["plan"]]
    assert plan[-1][0] == "stack"
    assert "collisions: none" in replayed and "goal: holds (3 atoms)" in replayed, replayed


@pytest.mark.rss2018
@pytest.mark.slow
@pytest.mark.parametrize("seed", ["2", "3"])
def test_blocksworld_c_and_f_are_solved_with_other_seeds_too(tmp_path: Path, seed: str) -> None:
    """With six random IK restarts, seed 2 timed out on C and F at 60 s and seed 3 was slow:
    near the edge of the reach whether IK found an answer was luck.  The closed-form IK and
    the support heights on the trays' surfaces make the plans the same as seed 1's."""
    for letter, scene, steps in (("C", BLOCKS_C, 6), ("F", "problem2/blocksworld_xml/blocksworldF.xml", 22)):
        result, _, replayed = _solve_blocksworld_and_replay(tmp_path, letter, scene, "--option", f"seed={seed}",
                                                           "--time-limit", "120")
        assert result["statistics"]["valid"] is True
        assert len(result["plan"]) == steps
        assert "collisions: none" in replayed and "goal: holds" in replayed, replayed


@pytest.mark.rss2018
@pytest.mark.slow
def test_blocksworld_g_builds_its_tower_on_the_red_tray_handing_blocks_over_and_replays(tmp_path: Path) -> None:
    """Seven blocks outgrow the ceiling and the left arm's reach on the blue tray: only the
    goal's red-tray alternative works, and the blocks from the blue tray pass to the right
    arm inside their puts."""
    result, _, replayed = _solve_blocksworld_and_replay(tmp_path, "G", BLOCKS_G)
    assert result["statistics"]["valid"] is True
    assert result["statistics"]["goal_alternatives"]["solved"] == 3  # (on-surface a red-tray)
    assert "(putdown a red-tray)" in result["plan"]
    handovers = [step for step in result["steps"]
                 if isinstance(step["witness"], list) and len({part.get("hand") for part in step["witness"]}) == 2]
    assert handovers and all(step["action"].startswith(("(stack", "(putdown")) for step in handovers)
    assert "collisions: none" in replayed and "goal: holds (7 atoms)" in replayed, replayed


# Near contact the two models may differ: the replay's moving meshes are V-HACD parts up to
# 3 mm off the exact surface, and its judge forgives 1 mm of depth.
MESH_NEAR_CONTACT = 0.004


@pytest.mark.rss2018
@pytest.mark.parametrize("relative", [HANOI3, BLOCKS_C])
def test_fcl_agrees_with_the_replay_on_random_configurations_of_an_imported_scene(
        relative: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The planner's FCL model (exact meshes) and the replay's PyBullet judge (trimeshes,
    decompositions, margins taken off) give the same verdict away from contact: where they
    differ, FCL measures the arm within MESH_NEAR_CONTACT of contact (the planner saw it
    free), or the judge does when it may count contacts that close (the planner saw a
    collision; FCL's meshes give no depth)."""
    from test_collision import fcl_min_distance

    from attachments.robot import sim_contacts
    from attachments.robot.sim_robot import SimRobot
    from attachments.robot.workcell import Workcell

    path = helpers.rss2018_file(relative)
    rng = np.random.default_rng(2018)
    total = colliding = disagreements = near = 0
    with Workcell(load_benchmark_as_scene(path)) as cell, SimRobot(path) as robot:
        state = cell.initial_state()
        robot.checker.record.place_all()
        holding = robot.checker.record.holding()
        for hand in cell.scene.robot.hands:
            context = cell.checker.context(state, hand)
            for _ in range(120):
                q = cell.world.random_configuration(hand, rng)
                planner = context.in_collision(q)
                replay = bool(robot.checker.at(hand, q, holding))
                robot.checker.record.place_arm(hand, robot.checker.record.arms[hand])
                total += 1
                colliding += replay
                if planner != replay:
                    if planner:
                        with monkeypatch.context() as patch:
                            patch.setattr(sim_contacts, "PENETRATION_TOLERANCE", -MESH_NEAR_CONTACT)
                            close = bool(robot.checker.at(hand, q, holding))
                    else:
                        close = fcl_min_distance(context, q) < MESH_NEAR_CONTACT
                    robot.checker.record.place_arm(hand, robot.checker.record.arms[hand])
                    near += close
                    disagreements += not close
    print(f"\n{relative}: {total} configurations, {colliding} colliding in the replay, {near} near-contact "
          f"differences, {disagreements} others")
    assert 0.1 * total < colliding < 0.9 * total  # both verdicts well represented
    assert disagreements <= 0.01 * total


CLUTTER_DOMAIN = ROOT / "pddl" / "rss2018" / "clutter" / "domain.pddl"
TIDY = """(define (problem tidy)
  (:domain clutter)
  (:objects table blue-tray red-tray - surface a b c - objs)
  (:init (arm-empty))
  (:goal (and (on-surface a table) (on-surface c blue-tray) (on-surface b red-tray))))
"""


@pytest.mark.rss2018
@pytest.mark.slow
def test_the_clutter_domain_solves_a_tidying_problem_and_it_replays(tmp_path: Path) -> None:
    """The benchmark's clutter actions with the robot's predicates, on blocksworld C's
    scene with every block on the table: a stays (it is at its goal), b and c go to the
    trays, each reached by one arm only."""
    problem = tmp_path / "tidy.pddl"
    problem.write_text(TIDY)
    program = tmp_path / "tidy.py"
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(CLUTTER_DOMAIN), str(problem), "--scene",
                           str(_table_only_scene(tmp_path, ceiling=True)), "--program", str(program), "--validate",
                           "--json"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["statistics"]["valid"] is True
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    replay = subprocess.run([sys.executable, str(program)], cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=900)
    assert replay.returncode == 0, replay.stdout
    assert "collisions: none" in replay.stdout and "goal: holds (3 atoms)" in replay.stdout


@pytest.mark.rss2018
def test_the_clutter_scene_gets_a_station_before_each_table() -> None:
    """Rule (ix): its tables stand 4.4 m apart, so the robot drives between four stations,
    each facing its table from the middle of the arena, the arms' columns clear of it."""
    from attachments.robot.benchmark_import import BASE_RADIUS, DRIVE_GAP

    scene = load_benchmark_as_scene(helpers.rss2018_file("problem3/clutter.xml"))
    assert [station.serves for station in scene.stations] == [("table1",), ("table2",), ("table3",), ("table4",)]
    for station in scene.stations:
        table = scene.fixed_mesh(station.serves[0]).pose.position
        x, y = station.centre
        # the table's near edge is 0.35 m from its middle; the arms' bases stand a column
        # and the gap before it (their shoulders reach the far edge only in part)
        assert math.hypot(x, y) < math.hypot(table[0], table[1])
        assert math.hypot(table[0] - x, table[1] - y) == pytest.approx(0.35 + BASE_RADIUS + DRIVE_GAP, abs=1e-6)


@pytest.mark.rss2018
@pytest.mark.slow
def test_clutter_solves_validates_and_replays_driving_between_the_tables(tmp_path: Path) -> None:
    problem = helpers.rss2018_file("problem3/clutter_pb7.pddl")
    program = tmp_path / "clutter.py"
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(CLUTTER_DOMAIN), str(problem), "--scene",
                           str(helpers.rss2018_file("problem3/clutter.xml")), "--program", str(program),
                           "--validate", "--json"], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["statistics"]["valid"] is True
    assert "robot.drive(" in program.read_text()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    replay = subprocess.run([sys.executable, str(program)], cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=900)
    assert replay.returncode == 0, replay.stdout
    assert "collisions: none" in replay.stdout and "goal: holds (14 atoms)" in replay.stdout


def test_choose_splits_a_sample_into_an_option_and_what_is_left() -> None:
    from attachments.robot.support_moves import choose

    assert choose(["only"], 0.37) == ("only", 0.37)  # one option: the sample unchanged
    assert choose(["top", "side"], 0.25) == ("top", 0.5)
    option, rest = choose(["top", "side"], 0.75)
    assert option == "side" and rest == pytest.approx(0.5)
    assert choose(["a", "b", "c"], 0.999999)[0] == "c"
    # every option gets an equal share of a uniform sequence, each its full range of angles
    picks = [choose(["top", "side"], halton(n, 1)[0]) for n in range(1, 65)]
    assert sum(option == "top" for option, _ in picks) == 32
    assert min(rest for _, rest in picks) < 0.05 and max(rest for _, rest in picks) > 0.95


SMALL_CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for x in (-0.02, 0.02) for y in (-0.02, 0.02) for z in (0.0, 0.04)) + \
    "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n"


def test_an_object_printed_where_another_stands_is_moved_to_the_nearest_free_spot(tmp_path: Path, capsys) -> None:
    """Rule (viii), on a hand-written scene: two cubes printed at one pose."""
    from test_scene_xml import obj_xml, write_scene

    from attachments.robot.benchmark_import import SEPARATION_GAP

    cube = ("<grasps><gc type='top'><template>0 0 -1 0  0 -1 0 0  -1 0 0 0.03</template><axis>0 0 1</axis></gc>"
            "</grasps><sop><template>1 0 0 0 1 0 0 0 1</template><axis>0 0 1</axis><distance>0</distance></sop>")
    objects = "\n".join([
        obj_xml("table", extra="<sssp><xmin>0.3</xmin><xmax>0.6</xmax><ymin>-0.2</ymin><ymax>0.2</ymax>"
                               "<zmin>0.5</zmin><zmax>0.5</zmax></sssp>"),
        obj_xml("cube1", pose="1 0 0 0.45  0 1 0 0  0 0 1 0.5", geom="cube.obj", moveable="true", extra=cube),
        obj_xml("cube2", pose="1 0 0 0.45  0 1 0 0  0 0 1 0.5", geom="cube.obj", moveable="true", extra=cube),
    ])
    path = write_scene(tmp_path, objects)
    (tmp_path / "problem" / "meshes" / "cube.obj").write_text(SMALL_CUBE_OBJ)
    scene = load_benchmark_as_scene(path)
    first, second = (scene.object(name) for name in ("cube1", "cube2"))
    assert (first.initial_pose.x, first.initial_pose.y) == pytest.approx((0.45, 0.0))  # the first stays
    apart = math.hypot(second.initial_pose.x - 0.45, second.initial_pose.y)
    assert first.radius + second.radius + SEPARATION_GAP <= apart <= first.radius + second.radius + SEPARATION_GAP + 0.015
    assert 0.3 <= second.initial_pose.x <= 0.6 and -0.2 <= second.initial_pose.y <= 0.2
    assert second.initial_pose.z == pytest.approx(0.5)
    assert "obj 'cube2' stands where another object does (at 0.450, 0.000); it is moved to" in capsys.readouterr().err


def _slab_obj(x: tuple[float, float], y: tuple[float, float], z: tuple[float, float]) -> str:
    """An OBJ box (12 triangles) over x, y and z."""
    corners = [(a, b, c) for c in z for b in y for a in x]
    faces = [(1, 2, 4), (1, 4, 3), (5, 7, 8), (5, 8, 6), (1, 5, 6), (1, 6, 2),
             (3, 4, 8), (3, 8, 7), (1, 3, 7), (1, 7, 5), (2, 6, 8), (2, 8, 4)]
    return "".join(f"v {a} {b} {c}\n" for a, b, c in corners) + "".join(f"f {i} {j} {k}\n" for i, j, k in faces)


def test_a_region_drawn_just_under_its_surface_is_raised_to_it_and_a_box_region_gets_the_surface_inside(
        tmp_path: Path) -> None:
    """Rule (iv): a tray whose top is 1 mm over its sssp rests things on the top; a pole
    standing far out of its sssp keeps the sssp; a divider's box sssp gets its top."""
    from attachments.robot.benchmark_import import resting_height

    meshes = tmp_path / "meshes"
    meshes.mkdir()
    (meshes / "tray.obj").write_text(_slab_obj((-0.3, 0.1), (-0.1, 0.4), (0.0, 0.001)))
    (meshes / "pole.obj").write_text(_slab_obj((-0.01, 0.01), (-0.01, 0.01), (0.0, 0.2)))
    (meshes / "divider.obj").write_text(_slab_obj((-0.5, 0.5), (-0.02, 0.02), (0.0, 0.15)))

    def region(x: tuple[float, float], y: tuple[float, float], z: tuple[float, float]) -> str:
        return (f"<sssp><xmin>{x[0]}</xmin><xmax>{x[1]}</xmax><ymin>{y[0]}</ymin><ymax>{y[1]}</ymax>"
                f"<zmin>{z[0]}</zmin><zmax>{z[1]}</zmax></sssp>")

    objects = "".join(
        f"<obj><name>{name}</name><geom>{name}.obj</geom><pose>1 0 0 0  0 1 0 0  0 0 1 0</pose>"
        f"<moveable>false</moveable>{sssp}</obj>"
        for name, sssp in [("tray", region((-0.3, 0.0), (0.0, 0.3), (0.0, 0.0))),
                           ("pole", region((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))),
                           ("divider", region((-0.5, 0.5), (-0.02, 0.02), (0.0, 0.2)))])
    (tmp_path / "xml").mkdir()
    path = tmp_path / "xml" / "scene.xml"
    path.write_text(f"<problem><objects>{objects}</objects></problem>")
    bench = load_benchmark_scene(path)
    heights = {obj.name: resting_height(obj, obj.supports[0]) for obj in bench.objects}
    assert heights == pytest.approx({"tray": 0.001, "pole": 0.0, "divider": 0.15})


PAD_SCENE = """<problem><objects>
<obj><name>stick_blue1</name><geom>stick_blue.obj</geom>
 <pose>1 0 0 2.0  0 1 0 0.1  0 0 1 0.767</pose><moveable>true</moveable>
 <grasps><gc type="side"><template>1 0 0 0  0 1 0 0  0 0 1 0.12</template><axis>0 0 1</axis></gc></grasps>
 <sop><template>1 0 0 0 1 0 0 0 1</template><axis>0 0 1</axis><distance>0</distance></sop></obj>
<obj><name>target_blue1</name><geom>pad.obj</geom><pose>1 0 0 2.0  0 1 0 0.1  0 0 1 0.766</pose>
 <moveable>false</moveable>
 <sssp><xmin>0</xmin><xmax>0</xmax><ymin>0</ymin><ymax>0</ymax><zmin>0.001</zmin><zmax>0.001</zmax></sssp>
 <attachments><name>stick_blue1</name></attachments></obj>
""" + "".join(f"""<obj><name>target_blue{k}</name><geom>pad.obj</geom><pose>1 0 0 1.97  0 1 0 {y}  0 0 1 0.766</pose>
 <moveable>false</moveable>
 <sssp><xmin>0</xmin><xmax>0</xmax><ymin>0</ymin><ymax>0</ymax><zmin>0.001</zmin><zmax>0.001</zmax></sssp></obj>
""" for k, y in ((2, 0.4), (3, -0.2), (4, -0.5))) + """<obj><name>split1</name><geom>split.obj</geom>
 <pose>0 -1 0 2.2  1 0 0 0  0 0 1 0.767</pose><moveable>false</moveable>
 <sssp><xmin>-0.75</xmin><xmax>0.75</xmax><ymin>-0.025</ymin><ymax>0.025</ymax><zmin>0</zmin><zmax>0.2</zmax></sssp></obj>
<obj><name>table1</name><geom>table.obj</geom><pose>0 -1 0 2.2  1 0 0 0  0 0 1 0</pose><moveable>false</moveable>
 <sssp><xmin>-0.75</xmin><xmax>0.75</xmax><ymin>-0.35</ymin><ymax>0.35</ymax><zmin>0.767</zmin><zmax>0.767</zmax></sssp>
 <attachments><name>target_blue1</name><name>target_blue2</name><name>target_blue3</name><name>target_blue4</name>
 <name>split1</name></attachments></obj>
<obj><name>table2</name><geom>table.obj</geom><pose>1 0 0 1.0  0 1 0 -2.1  0 0 1 0</pose><moveable>false</moveable>
 <sssp><xmin>-0.75</xmin><xmax>0.75</xmax><ymin>-0.35</ymin><ymax>0.35</ymax><zmin>0.767</zmin><zmax>0.767</zmax></sssp>
 </obj>
</objects></problem>
"""


@pytest.mark.rss2018
def test_a_stick_on_a_pad_on_a_table_rests_on_the_pad_only_and_the_robot_stands_clear_of_the_table(
        tmp_path: Path) -> None:
    """Problem 4's layout: target pads and a divider (whose sssp is a box) lie on a table, a
    stick on a pad (a second table far off makes the robot drive between stations).  The scene shows
    the stick on the pad and not on the table too (else a pick-up from the table would
    leave it on the pad, symbolically), and the station for the pad keeps the robot's
    base clear of the table the pad lies on, so that it can drive away."""
    meshes = tmp_path / "nonmono_meshes"
    meshes.mkdir()
    for name in ("stick_blue.obj", "table.obj"):
        (meshes / name).write_text(helpers.rss2018_file(f"problem3/clutter_meshes/{name}").read_text())
    (meshes / "pad.obj").write_text(_slab_obj((-0.03, 0.03), (-0.03, 0.03), (0.0, 0.001)))
    (meshes / "split.obj").write_text(_slab_obj((-0.8, 0.7), (-0.025, 0.025), (0.0, 0.2)))
    scene = tmp_path / "nonmono.xml"
    scene.write_text(PAD_SCENE)
    problem = tmp_path / "pad.pddl"
    problem.write_text("(define (problem pad) (:domain clutter)\n"
                       " (:objects table1 bt1 - surface bs1 - objs)\n"
                       " (:init (on-surface bs1 bt1) (arm-empty))\n"
                       " (:goal (and (on-surface bs1 table1) (arm-empty))))\n")
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(CLUTTER_DOMAIN), str(problem), "--scene",
                           str(scene), "--json"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "the scene is followed" not in done.stderr
    answer = json.loads(done.stdout)
    assert answer["plan"] == ["(pickup bs1 bt1)", "(putdown bs1 table1)"]
    cell = Workcell.from_scene_file(scene)
    table = next(spec for spec in cell.scene.fixed_meshes if spec.name == "table1")
    corners = [table.pose.transform_point(tuple(v)) for v in read_obj(meshes / "table.obj").vertices.tolist()]
    nearest_edge = min(x for x, _, _ in corners)
    station = next(station for station in cell.scene.stations if "target_blue1" in station.serves)
    assert all(arm.base.position[0] < nearest_edge for arm in station.arms)
    assert cell.scene.lies_on("target_blue1", "table1") and not cell.scene.lies_on("table1", "target_blue1")
    cell.close()


@pytest.mark.rss2018
def test_put_on_samples_keep_clear_of_neighbours_on_a_roomy_table_and_keep_their_order_on_a_tray() -> None:
    """`put_on_ratings`: on clutter's table (room for hundreds of sticks) the spots with the
    widest gap to the other sticks come first; on blocksworld's tray (room for about nine
    blocks) every sample is rated alike, so the order stays."""
    import math

    from attachments.robot.support_moves import CLEARANCE_CAP, put_on_ratings, put_on_target

    cell = Workcell.from_scene_file(helpers.rss2018_file("problem3/clutter.xml"))
    state = cell.initial_state()
    samples = [halton(k + 1, 8) for k in range(12)]
    ratings = put_on_ratings(cell, state, "stick_blue1", "table1", samples)
    supports = cell.scene.supports_of("table1")
    owner = next(spec.pose for spec in cell.scene.fixed_meshes if spec.name == "table1")
    spec = cell.scene.object("stick_blue1")
    for u, rating in zip(samples, ratings):
        target = put_on_target(supports, owner, u)
        gaps = [math.hypot(target.x - pose.x, target.y - pose.y) - spec.radius - cell.scene.object(name).radius
                for name, pose in state.resting_objects() if name != "stick_blue1"]
        assert rating == pytest.approx(-min(CLEARANCE_CAP, *gaps))
    assert len(set(ratings)) > 1
    cell.close()
    blocks = Workcell.from_scene_file(helpers.rss2018_file(BLOCKS_C))
    assert put_on_ratings(blocks, blocks.initial_state(), "block_a", "blue_tray", samples) == [0.0] * 12
    blocks.close()
