"""The seed paper's scenarios, solved by ``tamp solve`` in a fresh process with default settings.

Real PyBullet, FCL and OMPL.  Each test checks the exit code, the plan's shape and the
Table 1 counters' claims: the tight trays (P2-P4) need geometric backtracking, the roomy
tray (P5) does not, and without geometric backtracking the tight trays have no plan.  P3 and P4 take
tens of seconds to minutes and are marked slow.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
PDDL = ROOT / "pddl" / "robot"
DOMAIN = PDDL / "domain.pddl"
SEED = os.environ.get("ROBOT_TEST_SEED", "1")


def tamp(*args: str | Path, timeout: float = 900) -> tuple[int, dict[str, Any]]:
    """Run ``tamp ARGS --json`` in a new process; its exit code and JSON answer."""
    env = {**os.environ, "TAMP_ROBOT_SEED": SEED}
    done = subprocess.run([sys.executable, "-m", "cli.main", *map(str, args), "--json"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)
    assert done.stdout.strip(), done.stderr
    return done.returncode, json.loads(done.stdout)


def solve(problem: str, *options: str) -> tuple[int, dict[str, Any]]:
    return tamp("solve", DOMAIN, PDDL / f"{problem}.pddl", *options)


def plan_of(answer: dict[str, Any]) -> list[tuple[str, ...]]:
    return [tuple(step.strip("()").split()) for step in answer["plan"]]


def geometry(answer: dict[str, Any]) -> dict[str, Any]:
    return answer["statistics"]["geometry"]


def tray_plan(cans: int) -> list[tuple[str, ...]]:
    """The paper's P3-style plan: the right arm picks and places each can in turn."""
    steps: list[tuple[str, ...]] = []
    for k in range(1, cans + 1):
        steps += [("pick", "right", "top", f"can{k}"), ("place", "right", "tray", f"can{k}")]
    return steps


def moves(plan: list[tuple[str, ...]]) -> list[tuple[str, ...]]:
    """The picks and places: the default heuristic (the landmark count) may also send an
    empty hand home where hFF's plan leaves it (demo1: after cup1's place)."""
    return [step for step in plan if step[0] != "move-hand-away"]


@pytest.mark.parametrize("heuristic", ["default", "hff"])
def test_demo1_two_cups_into_red_with_the_left_arm(heuristic: str) -> None:
    code, answer = solve("demo1", *(("--heuristic", heuristic) if heuristic != "default" else ()))
    assert code == 0
    plan = plan_of(answer)
    assert sorted(moves(plan)) == sorted([("pick", "left", "top", "cup1"), ("place", "left", "red-left", "cup1"),
                                          ("pick", "left", "top", "cup2"), ("place", "left", "red-left", "cup2")])
    assert [step[0] for step in moves(plan)] == ["pick", "place", "pick", "place"]
    assert geometry(answer)["acts"] == len(plan)
    if heuristic == "hff":  # the paper's plan, step for step
        assert len(plan) == 4


@pytest.mark.parametrize("heuristic", ["default", "hff"])
def test_demo2_hands_cup1_over_through_grey(heuristic: str) -> None:
    code, answer = solve("demo2", *(("--heuristic", heuristic) if heuristic != "default" else ()))
    assert code == 0
    plan = plan_of(answer)
    cup1 = [step for step in plan if step[-1] == "cup1"]
    assert cup1[:5] == [("pick", "right", "top", "cup1"), ("place", "right", "grey-front", "cup1"),
                        ("move-hand-away", "right", "cup1"), ("pick", "left", "top", "cup1"),
                        ("place", "left", "red-left", "cup1")]  # the right arm must leave before the left takes it
    assert moves(cup1[5:]) == []
    assert [step for step in plan if step[-1] == "cup2"] == [("pick", "right", "top", "cup2"),
                                                             ("place", "right", "green-right", "cup2")]
    if heuristic == "hff":  # the paper's plan
        assert len(plan) == 7


def test_p1_the_cup_crosses_over_the_box_top() -> None:
    """Carrying the cup straight across is allowed symbolically and fails geometrically."""
    code, answer = solve("p1_box", "--trace")
    assert code == 0
    assert plan_of(answer) == [("pick", "right", "top", "cup1"), ("place", "right", "box-top", "cup1"),
                               ("move-hand-away", "right", "cup1"), ("pick", "left", "top", "cup1"),
                               ("place", "left", "red-left", "cup1")]
    direct = [event for event in answer["statistics"]["trace"]
              if event["action"] == "(place right red-left cup1)"]
    # Informed backtracking screens samples with the cheap tests first: a sample that passes them
    # is refuted when its IK and paths are run ("deferred" failure) before the sequence is accepted.
    passed = {(e["step"], e["index"]) for e in direct if e["success"]}
    refuted = {(e["step"], e["index"]) for e in direct if not e["success"] and e["source"] == "deferred"}
    assert direct and passed <= refuted
    assert geometry(answer)["fail_conf"] >= 60
    code, answer = solve("p1_box", "--trace", "--backtracking", "chronological")
    direct = [event for event in answer["statistics"]["trace"]
              if event["action"] == "(place right red-left cup1)"]
    assert code == 0 and direct and not any(event["success"] for event in direct)


def test_p2_needs_geometric_backtracking() -> None:
    """In the paper's cursor order; the informed mode's value ordering (spots that leave the
    most room first) packs the two cans without revisiting a choice."""
    code, answer = solve("p2_tray2", "--backtracking", "chronological")
    assert code == 0
    assert plan_of(answer) == tray_plan(2)
    assert geometry(answer)["conf_bt"] > 0 and geometry(answer)["geometric_backtracks"] > 0
    code, answer = solve("p2_tray2")
    assert code == 0 and plan_of(answer) == tray_plan(2)
    assert geometry(answer)["fail_conf"] == 0 and geometry(answer)["geometric_backtracks"] == 0


@pytest.mark.parametrize("problem", ["p2_tray2", "p3_tray3", "p4_tray4"])
def test_tight_trays_without_geometric_backtracking_have_no_plan(problem: str) -> None:
    """The paper: "Without geometric backtracking, the problems could not be solved"."""
    code, answer = solve(problem, "--no-geometric-backtracking")
    assert code == 3 and answer["status"] == "unsolvable"
    assert geometry(answer)["conf_bt"] == 0 and not geometry(answer)["geometric_backtracking"]


def test_p5_roomy_tray_needs_no_backtracking() -> None:
    code, answer = solve("p5_tray4")
    assert code == 0
    assert plan_of(answer) == tray_plan(2)
    assert geometry(answer)["conf_bt"] == 0 and geometry(answer)["fail_conf_bt"] == 0


def test_p6_three_cans_on_the_roomy_tray() -> None:
    code, answer = solve("p6_tray4")
    assert code == 0
    assert plan_of(answer) == tray_plan(3)
    assert geometry(answer)["acts"] == 6


def test_same_run_twice_same_plan_and_counters() -> None:
    runs = [solve("p1_box") for _ in range(2)]
    counted = [{k: v for k, v in geometry(answer).items() if "time" not in k} for _, answer in runs]
    assert runs[0][1]["plan"] == runs[1][1]["plan"]
    assert counted[0] == counted[1]
    assert [s["cursor_index"] for s in runs[0][1]["steps"]] == [s["cursor_index"] for s in runs[1][1]["steps"]]


def test_tamp_solve_without_files_runs_demo1() -> None:
    code, answer = tamp("solve")
    assert code == 0
    assert {step[1] for step in plan_of(answer)} == {"left"} and len(moves(plan_of(answer))) == 4


def test_p3_needs_geometric_backtracking() -> None:
    code, answer = solve("p3_tray3")
    assert code == 0
    assert plan_of(answer) == tray_plan(3)
    assert geometry(answer)["conf_bt"] > 0


# (#acts, #conf, #fail conf, #conf bt, #fail c bt, #sym bt) at default settings (6 x 60, seed 1).
# The chronological figures are the seed paper's odometer as it was before informed backtracking;
# the informed ones try each place's spots that leave the most room first (its value ordering).
# The demos' chronological rows take hFF's order (HEURISTIC_OF): with the landmark count's, the
# first pick tried at demo2's step 7 is one the left arm cannot reach, and the odometer then
# runs through every sample of the 6 steps before it (README, "Solving problems").
PINNED = {
    ("demo1", "informed"): (5, 5, 1, 0, 0, 0),
    ("demo1", "chronological"): (4, 9, 37, 5, 30, 0),
    ("demo2", "informed"): (8, 8, 18, 0, 0, 0),
    ("demo2", "chronological"): (7, 12, 48, 5, 30, 0),
    ("p1_box", "informed"): (5, 15, 307, 10, 241, 0),  # 366 and 300 before the budget was looked at in settling
    ("p1_box", "chronological"): (5, 10, 366, 5, 300, 0),
    ("p2_tray2", "informed"): (4, 4, 0, 0, 0, 0),
    ("p2_tray2", "chronological"): (4, 53, 2550, 50, 2490, 0),
    ("p3_tray3", "informed"): (6, 7, 62, 2, 0, 0),
    ("p5_tray4", "informed"): (4, 4, 0, 0, 0, 0),
    ("p5_tray4", "chronological"): (4, 4, 3, 0, 0, 0),
    ("p6_tray4", "informed"): (6, 6, 0, 0, 0, 0),
    ("p6_tray4", "chronological"): (6, 6, 9, 0, 0, 0),
}
HEURISTIC_OF = {("demo1", "chronological"): ("--heuristic", "hff"), ("demo2", "chronological"): ("--heuristic", "hff")}
SLOW_PINNED = {
    ("p3_tray3", "chronological"): (6, 1183, 60447, 1178, 60371, 0),
    ("p4_tray4", "chronological"): (8, 5416, 277478, 5411, 277298, 0),
}


def _counters(answer: dict[str, Any]) -> tuple[int, ...]:
    g = geometry(answer)
    return g["acts"], g["conf"], g["fail_conf"], g["conf_bt"], g["fail_conf_bt"], g["sym_bt"]


@pytest.mark.parametrize("problem, mode", sorted(PINNED), ids=[f"{p}-{m}" for p, m in sorted(PINNED)])
def test_scenario_counters_are_pinned(problem: str, mode: str) -> None:
    code, answer = solve(problem, "--backtracking", mode, *HEURISTIC_OF.get((problem, mode), ()))
    assert code == 0 and _counters(answer) == PINNED[problem, mode]


@pytest.mark.slow
@pytest.mark.parametrize("problem, mode", sorted(SLOW_PINNED), ids=[f"{p}-{m}" for p, m in sorted(SLOW_PINNED)])
def test_slow_scenario_counters_are_pinned(problem: str, mode: str) -> None:
    code, answer = solve(problem, "--backtracking", mode)
    assert code == 0 and _counters(answer) == SLOW_PINNED[problem, mode]


def test_informed_backtracking_needs_far_fewer_calls_than_the_odometer_on_p2() -> None:
    calls = {}
    for mode in ("informed", "chronological"):
        code, answer = solve("p2_tray2", "--backtracking", mode)
        assert code == 0 and plan_of(answer) == tray_plan(2)
        calls[mode] = geometry(answer)["conf"] + geometry(answer)["fail_conf"]
    assert calls["chronological"] >= 5 * calls["informed"]


@pytest.mark.slow
def test_p4_needs_geometric_backtracking() -> None:
    code, answer = solve("p4_tray4")
    assert code == 0
    assert plan_of(answer) == tray_plan(4)
    assert geometry(answer)["conf_bt"] > 0


def test_border_placement_packs_the_tight_tray_with_fewer_calls() -> None:
    """In the paper's cursor order (chronological), where the informed mode's value ordering
    does not hide what the border samples change."""
    calls = {}
    for placement in ("uniform", "border"):
        code, answer = solve("p3_tray3", "--option", f"placement={placement}", "--backtracking", "chronological")
        assert code == 0 and plan_of(answer) == tray_plan(3)
        calls[placement] = geometry(answer)["conf"] + geometry(answer)["fail_conf"]
    assert calls["border"] * 3 <= calls["uniform"]


def test_resolution_auto_deepens_until_the_tray_is_packed() -> None:
    code, answer = solve("p2_tray2", "--resolution", "auto")
    assert code == 0 and plan_of(answer) == tray_plan(2)
    g = geometry(answer)
    assert g["passes"] > 1 and g["resolution"].startswith("6 x ")  # picks at their maximum by then


def test_package_options_are_checked_and_listed() -> None:
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(PDDL / "p5_tray4.pddl"),
                           "--option", "placement=sideways"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "placement=sideways" in done.stderr and "uniform, border" in done.stderr
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(PDDL / "p5_tray4.pddl"),
                           "--option", "colour=red"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "colour" in done.stderr and "placement (robot)" in done.stderr
    done = subprocess.run([sys.executable, "-m", "cli.main", "attachments"], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0 and "robot: placement" in done.stdout and "robot: seed" in done.stdout
    assert "Traceback" not in done.stderr


def test_the_seed_option_is_the_environment_variable() -> None:
    by_option = tamp("solve", DOMAIN, PDDL / "p1_box.pddl", "--option", "seed=3")[1]
    env = {**os.environ, "TAMP_ROBOT_SEED": "3"}
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(PDDL / "p1_box.pddl"),
                           "--json"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    def paths(answer: dict[str, Any]) -> list:  # the witnesses without their timing counters
        return [(step["cursor_index"], {k: v for k, v in step["witness"].items() if k != "counters"})
                for step in answer["steps"]]
    by_variable = json.loads(done.stdout)
    assert paths(by_variable) == paths(by_option)
    # Seed 1: another RRT-Connect path (P1 has one query that needs it; IK answers do not
    # depend on the seed where the closed form or the seed's own branch gives them).
    default = tamp("solve", DOMAIN, PDDL / "p1_box.pddl")[1]
    assert paths(default) != paths(by_option)
