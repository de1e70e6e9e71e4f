"""The robot package's motion statistics and motion options, through the real PyBullet, FCL
and OMPL: what ``tamp solve`` reports about path queries, RRT-Connect's trees and straight
lines (``statistics.packages.robot`` in ``--json``, a "robot:" section in the block), and
the options that set the node limit and the resolutions.

P1 (the box) is the quickest shipped problem whose paths need RRT-Connect: the cup is carried
around the box (about a second a run).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import helpers
from attachments.robot.motion import DIRECT, ENDS_INVALID, EXTENSION_LIMIT, NODE_LIMIT, SOLVED, TIME_LIMIT
from attachments.robot.package import MOTION_OPTIONS, robot, settings_from_options, workcell
from attachments.robot.scene import load_scene_file
from attachments.robot.witnesses import MotionStats
from attachments.robot.workcell import PrimitiveSettings
from tamp.planner import solve as solve_in_process
from tamp.sexpr import InputError

ROOT = Path(__file__).resolve().parents[2]
PDDL = ROOT / "pddl" / "robot"
DOMAIN = PDDL / "domain.pddl"
SEED = os.environ.get("ROBOT_TEST_SEED", "1")
HANOI = ROOT / "pddl" / "rss2018" / "hanoi" / "domain.pddl"


def tamp(*args: str | Path, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "TAMP_ROBOT_SEED": SEED}
    return subprocess.run([sys.executable, "-m", "cli.main", *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def solve_json(problem: str | Path, *options: str | Path, domain: Path = DOMAIN) -> tuple[int, dict[str, Any]]:
    path = problem if isinstance(problem, Path) else PDDL / f"{problem}.pddl"
    done = tamp("solve", domain, path, *options, "--json")
    assert done.stdout.strip(), done.stderr
    return done.returncode, json.loads(done.stdout)


def robot_figures(answer: dict[str, Any]) -> dict[str, Any]:
    return answer["statistics"]["packages"]["robot"]


def assert_consistent(figures: dict[str, Any]) -> None:
    """Every path query ends one way, and every tree one way."""
    assert figures["path_queries"] == figures["direct_paths"] + figures["rrt_queries"] + figures["invalid_ends"]
    assert figures["rrt_queries"] == (figures["rrt_solved"] + figures["failed_node_limit"]
                                      + figures["failed_extension_limit"] + figures["failed_time_limit"]
                                      + figures["failed_other"])
    if figures["rrt_queries"]:
        assert 2 <= figures["tree_nodes_median"] <= figures["tree_nodes_max"] <= figures["rrt_nodes"]
        assert figures["tree_nodes_max"] <= figures["tree_nodes_total"] <= figures["rrt_queries"] * figures[
            "tree_nodes_max"]
    else:
        assert figures["tree_nodes_total"] == figures["tree_nodes_max"] == 0
    assert 0 <= figures["line_failures"] <= figures["line_queries"]
    assert figures["ik_queries"] > 0 and figures["failed_calls"] <= figures["calls"]


# --- counting -------------------------------------------------------------------------------

def test_each_ending_of_a_path_query_is_counted_once() -> None:
    motion = MotionStats()
    for ended, nodes in [(DIRECT, 2), (DIRECT, 2), (ENDS_INVALID, 0), (SOLVED, 40), (NODE_LIMIT, 500),
                         (EXTENSION_LIMIT, 120), (TIME_LIMIT, 7), ("something-new", 9)]:
        motion.add_path(ended, nodes)
    motion.add_line(True)
    motion.add_line(False)
    assert (motion.path_queries, motion.direct_paths, motion.invalid_ends, motion.rrt_queries) == (8, 2, 1, 5)
    assert motion.tree_sizes == [40, 500, 120, 7, 9]  # the trees only: no direct answer or rejected end
    assert (motion.rrt_solved, motion.failed_node_limit, motion.failed_extension_limit, motion.failed_time_limit,
            motion.failed_other) == (1, 1, 1, 1, 1)
    total = MotionStats()
    total.merge(motion)
    total.merge(motion)
    assert (total.path_queries, total.rrt_queries, total.line_queries, total.line_failures) == (16, 10, 4, 2)


# --- the options ----------------------------------------------------------------------------

def test_the_options_reach_the_motion_settings() -> None:
    assert settings_from_options({}) == PrimitiveSettings()
    settings = settings_from_options({"rrt-nodes": "40", "rrt-extensions": "300", "rrt-time": "2.5",
                                      "rrt-range": "0.3", "check-resolution": "0.01", "line-step": "0.005",
                                      "placement": "border"})
    motion = settings.motion
    assert (motion.max_nodes, motion.max_extensions, motion.time_limit, motion.rrt_range,
            motion.check_resolution) == (40, 300, 2.5, 0.3, 0.01)
    assert settings.cartesian_step == 0.005 and settings.placement == "border"
    assert set(MOTION_OPTIONS) <= set(robot.options)  # listed by `tamp attachments`


@pytest.mark.parametrize("name, value", [
    ("rrt-nodes", "1"), ("rrt-nodes", "abc"), ("rrt-nodes", "2.5"), ("rrt-nodes", "-3"),
    ("rrt-extensions", "0"), ("rrt-time", "0"), ("rrt-time", "inf"), ("rrt-range", "-0.1"),
    ("check-resolution", "nan"), ("check-resolution", "0"), ("check-resolution", "3"), ("line-step", "x"),
])
def test_a_bad_option_value_names_the_option_and_what_is_allowed(name: str, value: str) -> None:
    with pytest.raises(InputError, match=f"--option {name}={value}: .* must be (an integer|a number of)"):
        settings_from_options({name: value})


def test_a_bad_option_value_on_the_command_line_exits_2() -> None:
    done = tamp("solve", DOMAIN, PDDL / "demo1.pddl", "--option", "rrt-nodes=0")
    assert done.returncode == 2 and done.stdout == ""
    assert "--option rrt-nodes=0" in done.stderr and "from 2 to" in done.stderr and "Traceback" not in done.stderr


def test_tamp_attachments_lists_the_motion_options() -> None:
    done = tamp("attachments")
    assert done.returncode == 0
    for name in MOTION_OPTIONS:
        assert f"robot: {name} -- " in done.stdout


def test_other_settings_get_their_own_workcell() -> None:
    """The process keeps a workcell per scene, seed and settings: a run with another node limit
    must not get a workcell (nor, by RobotState.cell_id, memoised answers) made for the default."""
    scene = load_scene_file(ROOT / "scenes" / "demo1.toml")
    default = workcell(scene, int(SEED))
    assert workcell(scene, int(SEED), PrimitiveSettings()) is default
    limited = workcell(scene, int(SEED), settings_from_options({"rrt-nodes": "3"}))
    assert limited is not default and limited.settings.motion.max_nodes == 3
    assert workcell(scene, int(SEED), settings_from_options({"rrt-nodes": "3"})) is limited


# --- the statistics of runs -----------------------------------------------------------------

def test_p1_reports_its_paths_in_json() -> None:
    code, answer = solve_json("p1_box")
    assert code == 0
    figures = robot_figures(answer)
    assert_consistent(figures)
    assert figures["rrt_queries"] >= 1 and figures["direct_paths"] >= 1  # carried around the box, the rest direct
    assert figures["line_queries"] >= 3 * answer["statistics"]["plan_length"] // 2
    assert (figures["rrt_nodes"], figures["rrt_extensions"], figures["check_resolution"]) == (500, 1500, 0.02)


def test_a_three_node_limit_makes_trees_fail_at_the_limit() -> None:
    code, answer = solve_json("p1_box", "--option", "rrt-nodes=3")
    figures = robot_figures(answer)
    assert_consistent(figures)
    assert figures["rrt_nodes"] == 3 and figures["tree_nodes_max"] <= 3
    assert answer["status"] == "unsolvable" or figures["failed_node_limit"] >= 1, figures
    assert code in (0, 3)  # solved, or unsolvable


def test_the_block_has_a_robot_section_that_quiet_hides() -> None:
    done = tamp("solve", DOMAIN, PDDL / "p1_box.pddl")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    section = lines.index("robot:")
    assert lines[section + 1].startswith("  paths: ") and " direct, " in lines[section + 1]
    assert "RRT-Connect (tree nodes median " in lines[section + 1]
    assert "failed at the 500-node limit" in lines[section + 1]
    assert lines[section + 2].startswith("  straight lines: ")
    assert lines[section + 3].startswith("  limits: rrt-nodes 500, ")
    assert lines[-1].startswith("Total time: ")
    quiet = tamp("solve", DOMAIN, PDDL / "p1_box.pddl", "--quiet")
    assert quiet.returncode == 0 and "robot:" not in quiet.stdout and "paths:" not in quiet.stdout


def test_two_runs_in_one_process_count_apart() -> None:
    """The tally belongs to the run (its states), not to the workcell the process keeps: a second
    run of demo1 (all of whose paths are direct, so OMPL's generator plays no part) reports the
    same figures, not twice them."""
    options = {"seed": SEED}
    first = solve_in_process(DOMAIN, PDDL / "demo1.pddl", options=options).statistics["packages"]["robot"]
    second = solve_in_process(DOMAIN, PDDL / "demo1.pddl", options=options).statistics["packages"]["robot"]
    assert first == second and first["path_queries"] == first["direct_paths"] > 0


# --- the RA-L 2018 Hanoi --------------------------------------------------------------------

@pytest.mark.rss2018
@pytest.mark.parametrize("nodes", ["500", "3"])  # about 1.5 and 3 s
def test_hanoi3_reports_its_trees(nodes: str) -> None:
    """Hanoi 3's carry paths need RRT-Connect; with 3 nodes those trees fail at the limit (and the
    plan, if any, is found through moves whose paths are direct)."""
    folder = helpers.rss2018_file("problem1")
    code, answer = solve_json(folder / "hanoi_pb_3.pddl", "--scene", folder / "hanoi_xml" / "hanoi3.xml",
                              "--option", f"rrt-nodes={nodes}", domain=HANOI)
    figures = robot_figures(answer)
    assert_consistent(figures)
    assert figures["rrt_queries"] >= 1 and figures["rrt_nodes"] == int(nodes)
    if nodes == "3":
        assert answer["status"] == "unsolvable" or figures["failed_node_limit"] >= 1, figures
    else:
        assert code == 0 and answer["status"] == "solved"
