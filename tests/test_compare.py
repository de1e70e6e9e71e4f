"""``tamp compare`` with the real planners: tamp, Fast Downward lama-first and pyperplan."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tamp.comparison import (INVALID, SOLVED, TIMEOUT, BenchmarkTask, RunRecord, find_tasks, read_plan_file,
                             run_planner, run_process, summarize)

BENCHMARKS = Path("/work/shared/benchmarks/classical/dev")
DOMAINS = {"blocks": ["probBLOCKS-4-0.pddl", "probBLOCKS-4-1.pddl"],
           "logistics00": ["probLOGISTICS-4-0.pddl", "probLOGISTICS-4-1.pddl"]}


@pytest.fixture
def small_bench(tmp_path: Path) -> Path:
    """2 domains x 2 problems, copied so that the test can check nothing is written into it."""
    bench = tmp_path / "bench"
    for domain, problems in DOMAINS.items():
        (bench / domain).mkdir(parents=True)
        for name in ["domain.pddl", *problems]:
            shutil.copyfile(BENCHMARKS / domain / name, bench / domain / name)
    return bench


def files_under(folder: Path) -> set[Path]:
    return {path.relative_to(folder) for path in folder.rglob("*")}


def test_compare_runs_all_planners_and_writes_results(small_bench: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    before = files_under(small_bench)
    run = subprocess.run([sys.executable, "-m", "cli.main", "compare", str(small_bench), "--time-limit", "20",
                          "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert files_under(small_bench) == before  # pyperplan's .soln files went to temporary folders

    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 2 * 2 * 3
    assert {(row["planner"], row["domain"]) for row in rows} == {
        (planner, domain) for planner in ("tamp", "fd", "pyperplan") for domain in DOMAINS}
    assert all(row["status"] == SOLVED and row["valid"] == "True" for row in rows), rows
    assert all(float(row["wall_time"]) > 0 and int(row["plan_length"]) > 0 for row in rows)

    document = json.loads((out / "results.json").read_text())
    assert len(document["runs"]) == 12 and len(document["problems"]) == 12
    assert document["machine"]["cpu_count"] >= 1 and document["machine"]["cpu_model"]

    progress = [line for line in run.stderr.splitlines() if line.startswith("[")]
    assert len(progress) == 12
    assert progress[0].startswith("[ 1/12] tamp") and progress[0].endswith("valid")
    for expected in ("domain", "blocks", "logistics00", "all", "2/2", "4/4", "(a)", "(b)", "(c)", "Machine:"):
        assert expected in run.stdout
    assert "blocks 2/2 vs 2/2" in run.stdout


def test_options_select_planners_domains_problems_and_repeats(small_bench: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "cli.main", "compare", str(small_bench), "--planners", "tamp,fd",
                          "--domains", "blocks", "--max-problems", "1", "--repeat", "2", "--time-limit", "20",
                          "--tamp-option", "--search gbfs", "--out", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(row["planner"], row["problem"], row["run"]) for row in rows] == [
        ("tamp", "probBLOCKS-4-0", "1"), ("tamp", "probBLOCKS-4-0", "2"),
        ("fd", "probBLOCKS-4-0", "1"), ("fd", "probBLOCKS-4-0", "2")]
    document = json.loads((out / "results.json").read_text())
    assert document["config"]["tamp_options"] == ["--search", "gbfs"]
    assert len(document["problems"]) == 2  # one median per planner and problem
    assert "needs both planners" in run.stdout


def test_unknown_planner_or_domain_is_a_usage_error(small_bench: Path) -> None:
    for option in (["--planners", "tamp,ff"], ["--domains", "nowhere"]):
        run = subprocess.run([sys.executable, "-m", "cli.main", "compare", str(small_bench), *option],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 2, run.stderr
        assert "Error" in run.stderr


def test_time_limit_kills_each_planner() -> None:
    task = BenchmarkTask("visitall-sat11", "problem30", BENCHMARKS / "visitall-sat11" / "domain.pddl",
                         BENCHMARKS / "visitall-sat11" / "problem30.pddl")  # no planner solves it in 0.3 s
    for planner in ("tamp", "fd", "pyperplan"):
        start = time.perf_counter()
        record = run_planner(planner, task, 1, time_limit=0.3)
        assert record.status == TIMEOUT, record
        assert time.perf_counter() - start < 5


def test_run_process_kills_the_whole_process_group(tmp_path: Path) -> None:
    marker = tmp_path / "late"
    start = time.perf_counter()
    outcome = run_process(["sh", "-c", f"(sleep 2; touch {marker}) & sleep 30"], tmp_path, time_limit=0.3)
    assert outcome.exit_code is None and time.perf_counter() - start < 5
    time.sleep(2.5)
    assert not marker.exists()  # the background child died with the group


def test_find_tasks_in_natural_order(tmp_path: Path) -> None:
    for name in ("domain.pddl", "p10.pddl", "p2.pddl", "p1.pddl"):
        (tmp_path / "d" / name).parent.mkdir(exist_ok=True)
        (tmp_path / "d" / name).write_text("(define)")
    (tmp_path / "not-a-domain").mkdir()
    tasks = find_tasks(tmp_path)
    assert [task.problem for task in tasks] == ["p1", "p2", "p10"]
    assert [task.problem for task in find_tasks(tmp_path, max_problems=2)] == ["p1", "p2"]


def test_read_plan_file_takes_ipc_plans(tmp_path: Path) -> None:
    plan = tmp_path / "plan"
    plan.write_text("(PICK-UP b)\n; a comment\n(stack b a)  ; trailing\n\n; cost = 2 (unit cost)\n")
    assert read_plan_file(plan) == [("pick-up", "b"), ("stack", "b", "a")]


def test_a_wrong_plan_is_flagged_and_not_counted(small_bench: Path, tmp_path: Path) -> None:
    """The status a run gets when its plan fails validation, through the real validator."""
    from tamp.validation import validate_plan

    task = find_tasks(small_bench, ["blocks"], 1)[0]
    shortened = validate_plan(task.domain_file, task.problem_file, [("pick-up", "b")])
    assert not shortened.valid
    records = [RunRecord("blocks", "p", "tamp", 1, INVALID, 0.2, 1, None, False, shortened.reason),
               RunRecord("blocks", "p", "fd", 1, SOLVED, 0.3, 6, 6.0, True, "valid")]
    summaries = {summary.planner: summary for summary in summarize(records, time_limit=10)}
    assert not summaries["tamp"].solved and summaries["tamp"].flagged and summaries["tamp"].time == 10
    assert summaries["fd"].solved and not summaries["fd"].flagged


def test_median_over_repeats_needs_a_majority(small_bench: Path) -> None:
    runs = [RunRecord("d", "p", "tamp", run, status, time_taken, 5 if status == SOLVED else None, 5.0)
            for run, (status, time_taken) in enumerate([(SOLVED, 1.0), (SOLVED, 3.0), (TIMEOUT, 10.0)], start=1)]
    summary = summarize(runs, time_limit=10)[0]
    assert summary.solved and summary.time == 3.0 and summary.plan_length == 5
    assert not summarize(runs[1:], time_limit=10)[0].solved  # one of two runs is no majority


def test_benchmark_task_label() -> None:
    task = BenchmarkTask("depot", "p03", Path("d"), Path("p"))
    assert task.label == "depot/p03"
