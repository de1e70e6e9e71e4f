"""The robot attachment package: how problems bind to scenes, and what is refused.

A PDDL problem and its scene must name the same hands, grasps, regions and movable
objects; a mismatch is an input error (exit 2) that names the scene file and the entry.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import helpers

from attachments.robot.robot_state import RobotState
from attachments.robot.workcell import Workcell
from tamp.registry import discover

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = ROOT / "pddl" / "robot" / "domain.pddl"
DEMO1 = ROOT / "scenes" / "demo1.toml"
SEED = os.environ.get("ROBOT_TEST_SEED", "1")

DEMO1_PROBLEM = """(define (problem {name})
  (:domain robot)
  (:objects {hands} - hand {grasps} - grasp {regions} - region {movables} - movable)
  (:init {init})
  (:goal (and {goal})))
"""


def problem_text(name: str = "mine", hands: str = "left right", grasps: str = "top",
                 regions: str = "red-left green-right grey-front", movables: str = "cup1 cup2",
                 init: str = "(empty left) (empty right) (graspable cup1) (graspable cup2) (clear cup1) (clear cup2)",
                 goal: str = "(in cup1 red-left)") -> str:
    return DEMO1_PROBLEM.format(name=name, hands=hands, grasps=grasps, regions=regions, movables=movables,
                                init=init, goal=goal)


def tamp(*args: str | Path) -> tuple[int, str]:
    return helpers.run_tamp_in_process(*args)


@pytest.fixture(autouse=True)
def same_seed_as_the_other_robot_tests(monkeypatch: pytest.MonkeyPatch) -> None:
    """OMPL takes one seed per process; the session's workcells use ROBOT_TEST_SEED."""
    monkeypatch.setenv("TAMP_ROBOT_SEED", SEED)


def solve_with_demo1_scene(tmp_path: Path, text: str) -> tuple[int, str]:
    problem = tmp_path / "mine.pddl"
    problem.write_text(text)
    return tamp("solve", DOMAIN, problem, "--scene", DEMO1)


@pytest.mark.parametrize("change, entry", [
    ({"movables": "cup1 cup2 cup3"}, "[objects.cup3]"),
    ({"regions": "red-left green-right grey-front blue-top"}, "[regions.blue-top]"),
    ({"hands": "left right middle"}, "[robot.arms.middle]"),
    ({"grasps": "top side"}, "[grasps.<kind>.side]"),
])
def test_a_problem_object_missing_from_the_scene(tmp_path: Path, change: dict[str, str], entry: str) -> None:
    code, output = solve_with_demo1_scene(tmp_path, problem_text(**change))
    assert code == 2
    assert str(DEMO1) in output and entry in output and "Traceback" not in output


def test_a_scene_object_missing_from_the_problem(tmp_path: Path) -> None:
    code, output = solve_with_demo1_scene(tmp_path, problem_text(
        movables="cup1", init="(empty left) (empty right) (graspable cup1) (clear cup1)"))
    assert code == 2
    assert str(DEMO1) in output and "[objects.cup2]" in output


def test_an_initial_region_the_scene_contradicts(tmp_path: Path) -> None:
    code, output = solve_with_demo1_scene(tmp_path, problem_text(
        init="(empty left) (empty right) (graspable cup1) (graspable cup2) (clear cup1) (clear cup2) "
             "(in cup1 red-left)", goal="(in cup2 red-left)"))
    assert code == 2
    assert "[objects.cup1]" in output and "[regions.red-left]" in output


def test_a_problem_that_starts_with_a_held_object(tmp_path: Path) -> None:
    code, output = solve_with_demo1_scene(tmp_path, problem_text(
        init="(grasped left cup1) (empty right) (graspable cup2) (clear cup2)"))
    assert code == 2 and "(grasped left cup1)" in output


def test_a_broken_scene_file_is_an_input_error(tmp_path: Path) -> None:
    scene = tmp_path / "broken.toml"
    text = DEMO1.read_text()
    assert '[objects.cup2]\nkind = "cup"\nradius = 0.035' in text
    scene.write_text(text.replace('[objects.cup2]\nkind = "cup"\nradius = 0.035', '[objects.cup2]\nkind = "cup"\nradius = -0.035'))
    problem = tmp_path / "mine.pddl"
    problem.write_text(problem_text())
    code, output = tamp("solve", DOMAIN, problem, "--scene", scene)
    assert code == 2
    assert str(scene) in output and "cup2" in output


def test_a_missing_scene_file(tmp_path: Path) -> None:
    problem = tmp_path / "mine.pddl"
    problem.write_text(problem_text())
    code, output = tamp("solve", DOMAIN, problem, "--scene", tmp_path / "nowhere.toml")
    assert code == 2 and "nowhere.toml" in output and "not found" in output


def test_no_scene_for_a_problem_named_like_no_scene(tmp_path: Path) -> None:
    problem = tmp_path / "mine.pddl"
    problem.write_text(problem_text())
    code, output = tamp("solve", DOMAIN, problem)
    assert code == 2 and "--scene" in output and "; scene:" in output


def test_a_scene_line_in_the_problem_names_a_shipped_scene(tmp_path: Path) -> None:
    problem = tmp_path / "mine.pddl"
    problem.write_text("; scene: demo1.toml\n" + problem_text(goal="(in cup2 red-left)"))
    code, output = tamp("solve", DOMAIN, problem, "-q")
    assert code == 0, output
    assert "(place left red-left cup2)" in output


def test_a_scene_line_naming_no_file(tmp_path: Path) -> None:
    problem = tmp_path / "mine.pddl"
    problem.write_text("; scene: elsewhere.toml\n" + problem_text())
    code, output = tamp("solve", DOMAIN, problem)
    assert code == 2 and "elsewhere.toml" in output


def test_a_scene_with_upper_case_names(tmp_path: Path) -> None:
    scene = tmp_path / "upper.toml"
    scene.write_text(DEMO1.read_text().replace("[objects.cup1]", "[objects.Cup1]"))
    problem = tmp_path / "mine.pddl"
    problem.write_text(problem_text())
    code, output = tamp("solve", DOMAIN, problem, "--scene", scene)
    assert code == 2 and "Cup1" in output and "lower case" in output


def test_a_seed_that_is_no_number(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TAMP_ROBOT_SEED", "one")
    code, output = solve_with_demo1_scene(tmp_path, problem_text())
    assert code == 2 and "TAMP_ROBOT_SEED" in output


def test_registered_predicates_and_their_paper_resolutions() -> None:
    registry = discover()
    pick, place, away = (registry.find(f"robot.{name}") for name in ("can-move-pick", "can-move-place", "can-move-away"))
    assert pick is not None and place is not None and away is not None
    assert (pick.arity, pick.dimensions, pick.resolution) == (3, 1, 6)
    assert (place.arity, place.dimensions, place.resolution) == (3, 2, 60)
    assert (away.arity, away.resolution) == (2, 1)
    assert all(registry.find(f"robot.{name}") for name in ("is-picked", "is-placed", "is-moved-away"))


def test_robot_states_compare_their_workcell_by_identity(demo_cell: Workcell) -> None:
    geometry = demo_cell.initial_state()
    same = RobotState(demo_cell, geometry)
    assert same == RobotState(demo_cell, demo_cell.initial_state())
    assert hash(same) == hash(RobotState(demo_cell, demo_cell.initial_state()))
    other_cell = Workcell(demo_cell.scene, seed=demo_cell.seed)
    try:
        assert RobotState(other_cell, geometry) != same
    finally:
        other_cell.close()
    moved = same.with_geometry(geometry.with_arm("left", (0.0,) * 7))
    assert moved != same and moved.cell is demo_cell
