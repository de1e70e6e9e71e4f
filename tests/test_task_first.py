"""The task-first baseline: Fast Downward plans the symbolic task, then that one plan is refined with the
robot's attachments (real PyBullet, FCL, OMPL) and geometric backtracking, and no symbolic backtracking."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

from experiments.planners import fast_downward_driver, read_plan_file
from tamp.refinement import FAILED, REFINED, refine, symbolic_task
from tamp.validation import validate_plan

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "pddl" / "robot"
DOMAIN = ROBOT / "domain.pddl"
TRAY_PLAN = [("pick", "right", "top", "can1"), ("place", "right", "tray", "can1"),
             ("pick", "right", "top", "can2"), ("place", "right", "tray", "can2")]


def test_the_symbolic_task_has_no_attachments_and_fast_downward_plans_it(tmp_path: Path) -> None:
    domain_text, problem_text = symbolic_task(DOMAIN, ROBOT / "demo1.pddl")
    assert ":modules" not in domain_text and "can-move-pick" not in domain_text
    assert "(pick" in domain_text.replace(":action pick", "(pick")  # the actions stay
    (tmp_path / "domain.pddl").write_text(domain_text)
    (tmp_path / "problem.pddl").write_text(problem_text)
    subprocess.run([sys.executable, str(fast_downward_driver()), "--alias", "lama-first", "--plan-file", "plan",
                    "domain.pddl", "problem.pddl"], cwd=tmp_path, capture_output=True, timeout=120, check=True)
    plan = read_plan_file(tmp_path / "plan")
    assert [step[0] for step in plan] == ["pick", "place", "pick", "place"]
    assert validate_plan(DOMAIN, ROBOT / "demo1.pddl", plan).valid  # symbolically the plan is fine


def test_a_plan_the_geometry_allows_is_refined_and_one_it_does_not_fails_at_its_step() -> None:
    refined = refine(DOMAIN, ROBOT / "p2_tray2.pddl", TRAY_PLAN)
    assert refined.status == REFINED and refined.steps == 4 and refined.geometry["conf"] >= 4
    # P1: cup1 is out of the left arm's reach, so the left arm's pick can never be realised.
    failed = refine(DOMAIN, ROBOT / "p1_box.pddl", [("pick", "left", "top", "cup1"),
                                                   ("place", "left", "red-left", "cup1")])
    assert failed.status == FAILED and failed.failed_step == 1 and failed.steps == 0
    assert failed.failed_action == "(pick left top cup1)" and "geometric" in failed.reason
    wrong = refine(DOMAIN, ROBOT / "p2_tray2.pddl", [("place", "right", "tray", "can1")])
    assert wrong.status == FAILED and wrong.reason == "not applicable"


def test_task_first_on_demo1_fails_where_the_integrated_planner_succeeds(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "experiments.task_first", str(DOMAIN), str(ROBOT / "demo1.pddl"),
                           "--time-limit", "60"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr
    answer = json.loads(done.stdout)
    assert answer["status"] == FAILED and answer["symbolic_plan_length"] == 4
    # The right arm reaches the far cup, but not the red region on the left with it.
    assert answer["failed_step"] == 4 and answer["failed_action"] == "(place right red-left cup2)"
    plan_file = tmp_path / "plan.txt"
    done = subprocess.run([sys.executable, "-m", "experiments.task_first", str(DOMAIN), str(ROBOT / "p2_tray2.pddl"),
                           "--plan-file", str(plan_file)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["status"] == REFINED
    assert validate_plan(DOMAIN, ROBOT / "p2_tray2.pddl", read_plan_file(plan_file)).valid


def test_a_classical_planner_that_cannot_read_the_task_is_an_error_not_a_missing_plan() -> None:
    """pyperplan reads no forall effects, which the robot domain's pick has."""
    done = subprocess.run([sys.executable, "-m", "experiments.task_first", str(DOMAIN), str(ROBOT / "demo1.pddl"),
                           "--classical", "pyperplan"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stdout + done.stderr
    answer = json.loads(done.stdout)
    assert answer["status"] == "error" and "forall" in answer["reason"]


def test_compare_runs_the_baseline_beside_the_integrated_planner(tmp_path: Path) -> None:
    bench = tmp_path / "bench" / "robot"
    bench.mkdir(parents=True)
    for name in ("domain.pddl", "demo1.pddl", "p2_tray2.pddl"):
        shutil.copyfile(ROBOT / name, bench / name)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "cli.main", "compare", str(tmp_path / "bench"), "--planners",
                           "tamp,task-first", "--time-limit", "60", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr  # a plan that does not refine is no error
    rows = {(row["problem"], row["planner"]): row for row in csv.DictReader((out / "results.csv").open())}
    assert rows["demo1", "tamp"]["status"] == "solved"
    assert rows["demo1", "task-first"]["status"] == "failed"
    assert "failed at step 4 (place right red-left cup2)" in rows["demo1", "task-first"]["note"]
    assert rows["p2_tray2", "task-first"]["status"] == "solved" and rows["p2_tray2", "task-first"]["valid"] == "True"
