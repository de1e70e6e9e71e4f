"""``tamp compare`` with the real planners (tamp, Fast Downward lama-first, pyperplan) as a Downward Lab
experiment: local runs, Lab's parsers and reports, the plots, and the Slurm job files Lab writes."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from experiments.parsers import ERROR, INVALID, SOLVED, TIMEOUT, UNSOLVABLE, run_status
from experiments.planners import read_plan_file
from experiments.reports import RunRecord, summarize
from experiments.suite import BenchmarkTask, find_tasks
from helpers import EXAMPLES

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# Two of the shipped examples (pddl/classical/examples), two problems each.
DOMAINS = {"blocks": ["p01.pddl", "p02.pddl"], "delivery": ["p01.pddl", "p02.pddl"]}


@pytest.fixture
def small_bench(tmp_path: Path) -> Path:
    """2 domains x 2 problems, copied so that the test can check nothing is written into it."""
    bench = tmp_path / "bench"
    for domain, problems in DOMAINS.items():
        (bench / domain).mkdir(parents=True)
        for name in ["domain.pddl", *problems]:
            shutil.copyfile(EXAMPLES / domain / name, bench / domain / name)
    return bench


def compare(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """``tamp compare ARGS`` as a user runs it, in a fresh process."""
    return subprocess.run([sys.executable, "-m", "cli.main", "compare", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def grid_visit_task(folder: Path, side: int = 40) -> BenchmarkTask:
    """A visit-every-cell task on a side x side grid: grounding alone takes any of the three
    planners well over a second, and plans are side*side - 1 steps long."""
    cells = [f"c{x}-{y}" for x in range(side) for y in range(side)]
    roads = [f"(road c{x}-{y} c{x + dx}-{y + dy})" for x in range(side) for y in range(side)
             for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)) if 0 <= x + dx < side and 0 <= y + dy < side]
    folder.mkdir(parents=True, exist_ok=True)
    domain, problem = folder / "domain.pddl", folder / "p01.pddl"
    domain.write_text("(define (domain grid-visit) (:requirements :strips)"
                      " (:predicates (at ?c) (road ?a ?b) (visited ?c))"
                      " (:action move :parameters (?a ?b) :precondition (and (at ?a) (road ?a ?b))"
                      " :effect (and (at ?b) (visited ?b) (not (at ?a)))))")
    problem.write_text(f"(define (problem grid-{side}) (:domain grid-visit) (:objects {' '.join(cells)})"
                       f" (:init (at c0-0) (visited c0-0) {' '.join(roads)})"
                       f" (:goal (and {' '.join(f'(visited {cell})' for cell in cells)})))")
    return BenchmarkTask("grid-visit", "p01", domain, problem)


def files_under(folder: Path) -> set[Path]:
    return {path.relative_to(folder) for path in folder.rglob("*")}


def test_compare_runs_all_planners_and_writes_results(small_bench: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    before = files_under(small_bench)
    run = compare(small_bench, "--time-limit", "20", "--out", out)
    assert run.returncode == 0, run.stderr
    assert files_under(small_bench) == before  # pyperplan's .soln files went to its run directories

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
    assert progress[0].startswith("[ 1/12] tamp") and " solved " in progress[0] and " len " in progress[0]
    # Lab's experiment, its combined properties and HTML report, and the plots
    lab_runs = json.loads((out / "lab-eval" / "properties").read_text())
    assert len(lab_runs) == 12 and all(props["coverage"] == 1 for props in lab_runs.values())
    assert "coverage" in (out / "lab-eval" / "report.html").read_text()
    for picture in ("coverage.png", "scatter-tamp-fd.png", "scatter-tamp-pyperplan.png"):
        assert (out / picture).read_bytes()[:8] == PNG_SIGNATURE, picture
    assert (out / "report.txt").read_text().strip() in run.stdout
    assert run.stdout.startswith("Machine:")  # Lab's log lines go to stderr, stdout is the table's
    for expected in ("domain", "blocks", "delivery", "all", "2/2", "4/4", "(a)", "(b)", "(c)", "Machine:"):
        assert expected in run.stdout
    assert "blocks 2/2 vs 2/2" in run.stdout


def test_options_select_planners_domains_problems_and_repeats(small_bench: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    run = compare(small_bench, "--planners", "tamp,fd", "--domains", "blocks", "--max-problems", "1",
                  "--repeat", "2", "--time-limit", "20", "--tamp-option", "--search gbfs", "--out", out)
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(row["planner"], row["problem"], row["run"]) for row in rows] == [  # in the order asked for
        ("tamp", "p01", "1"), ("tamp", "p01", "2"), ("fd", "p01", "1"), ("fd", "p01", "2")]
    assert all(row["status"] == SOLVED for row in rows), rows
    document = json.loads((out / "results.json").read_text())
    assert document["config"]["tamp_options"] == ["--search", "gbfs"]
    assert len(document["problems"]) == 2  # one median per planner and problem
    assert "needs both planners" in run.stdout


def test_unknown_planner_or_domain_is_a_usage_error(small_bench: Path) -> None:
    for option in (["--planners", "tamp,ff"], ["--domains", "nowhere"], ["--jobs", "999"]):
        run = compare(small_bench, *option)
        assert run.returncode == 2, run.stderr
        assert "error:" in run.stderr, run.stderr


def test_time_limit_kills_each_planner(tmp_path: Path) -> None:
    grid_visit_task(tmp_path / "bench" / "grid-visit")  # no planner solves it in a second
    start = time.perf_counter()
    run = compare(tmp_path / "bench", "--time-limit", "1", "--out", tmp_path / "out")
    assert run.returncode == 0, run.stdout + run.stderr  # a timeout is no error
    rows = list(csv.DictReader((tmp_path / "out" / "results.csv").open()))
    assert [(row["planner"], row["status"]) for row in rows] == [
        ("tamp", TIMEOUT), ("fd", TIMEOUT), ("pyperplan", TIMEOUT)], rows
    assert all(float(row["wall_time"]) < 4 for row in rows), rows
    assert time.perf_counter() - start < 60


def test_a_run_status_folds_in_how_the_planner_ended_and_the_verdict() -> None:
    assert run_status("fd", 0, False, True, True, "") == (SOLVED, "")
    assert run_status("fd", 0, False, True, False, "")[0] == INVALID
    assert run_status("tamp", 3, False, False, None, "") == (UNSOLVABLE, "")
    assert run_status("tamp", 4, False, False, None, "") == (TIMEOUT, "")
    assert run_status("fd", 12, False, False, None, "")[0] == UNSOLVABLE
    assert run_status("pyperplan", 0, False, False, None, "", says_no_solution=True)[0] == UNSOLVABLE
    assert run_status("pyperplan", None, True, False, None, "")[0] == TIMEOUT
    assert run_status("tamp", 2, False, False, None, "error: cannot read x") == (ERROR, "error: cannot read x")
    assert run_status("tamp", 4, False, True, True, "")[0] == TIMEOUT  # a plan file from an anytime run cut short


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


def test_the_parser_makes_a_rejected_plan_an_error_of_the_run(small_bench: Path, tmp_path: Path) -> None:
    """A run directory as Lab leaves it, with a plan that does not reach the goal: Lab's parser
    (with unified-planning's validator) says invalid, and Lab counts it as an unexplained error."""
    from lab import tools

    from experiments.parsers import make_parser

    task = find_tasks(small_bench, ["blocks"], 1)[0]
    run = tmp_path / "run"
    run.mkdir()
    (run / "static-properties").write_text(json.dumps({"algorithm": "fd", "domain_file": str(task.domain_file),
                                                        "problem_file": str(task.problem_file)}))
    (run / "driver.log").write_text("planner wall-clock time: 1.00s\nplanner exit code: 0\n")
    (run / "timing.json").write_text(json.dumps({"wall_time": 0.25, "exit_code": 0}))
    (run / "plan.txt").write_text("(pick-up b)\n; cost = 1 (unit cost)\n")
    props = tools.Properties()
    make_parser().parse(run, props)
    assert props["status"] == INVALID and props["coverage"] == 0 and props["valid"] is False
    assert props["wall_time"] == 0.25 and props["plan_length"] == 1
    assert any("rejects" in error for error in props.get("unexplained_errors", []))


def test_median_over_repeats_needs_a_majority(small_bench: Path) -> None:
    runs = [RunRecord("d", "p", "tamp", run, status, time_taken, 5 if status == SOLVED else None, 5.0)
            for run, (status, time_taken) in enumerate([(SOLVED, 1.0), (SOLVED, 3.0), (TIMEOUT, 10.0)], start=1)]
    summary = summarize(runs, time_limit=10)[0]
    assert summary.solved and summary.time == 3.0 and summary.plan_length == 5
    assert not summarize(runs[1:], time_limit=10)[0].solved  # one of two runs is no majority


def test_benchmark_task_label() -> None:
    task = BenchmarkTask("depot", "p03", Path("d"), Path("p"))
    assert task.label == "depot/p03"


# --- paths and failed runs through the real command ----------------------------------------

def test_a_relative_bench_dir_works_from_any_directory(small_bench: Path, tmp_path: Path) -> None:
    """Every run starts in a temporary directory; relative paths are resolved before that."""
    work = tmp_path / "somewhere"
    work.mkdir()
    run = compare("../bench", "--domains", "blocks", "--max-problems", "1", "--time-limit", "20", "--out", "out",
                  cwd=work)
    assert run.returncode == 0, run.stdout + run.stderr
    rows = list(csv.DictReader((work / "out" / "results.csv").open()))
    assert [(row["planner"], row["status"]) for row in rows] == [
        ("tamp", SOLVED), ("fd", SOLVED), ("pyperplan", SOLVED)], rows
    assert "cannot read" not in run.stderr
    assert not any(line.lower().startswith("error") or " error " in line for line in run.stderr.splitlines())
    assert "It contains 0 runs with unexplained errors" in run.stderr  # Lab's own count


def test_a_run_that_cannot_read_its_input_makes_the_command_fail(small_bench: Path) -> None:
    (small_bench / "blocks" / "p03.pddl").symlink_to(small_bench / "blocks" / "gone.pddl")  # names no file
    run = compare(small_bench, "--domains", "blocks", "--time-limit", "20")
    assert run.returncode == 1, run.stdout + run.stderr
    progress = [line for line in run.stderr.splitlines() if line.startswith("[")]
    assert len(progress) == 9
    assert all(" error " in line for line in progress if "blocks/p03" in line)
    assert all(" solved " in line for line in progress if "blocks/p03" not in line)
    assert "error: 3 of 9 runs ended in an error, so the comparison is incomplete" in run.stderr
    assert "Runs that ended in an error or with a rejected plan (3 of 9; not counted as solved):" in run.stdout
    assert "tamp blocks/p03 run 1: " in run.stdout and "p03.pddl" in run.stdout


def test_summaries_over_no_solved_problem_print_no_number(small_bench: Path) -> None:
    """Every tamp run fails (a bad option): its medians are over nothing, so no number."""
    run = compare(small_bench, "--planners", "tamp,pyperplan", "--time-limit", "7",
                  "--tamp-option=--search no-such-engine")
    assert run.returncode == 1, run.stdout + run.stderr
    table = {line.split()[0]: line for line in run.stdout.splitlines() if "|" in line}
    for row in ("blocks", "delivery", "all"):
        tamp_cells = table[row].split("|")[1].split()
        assert tamp_cells[1:] == ["-", "-"], table[row]  # coverage 0/N, then no time and no length
        assert tamp_cells[0].startswith("0/")
    summary = next(line for line in run.stdout.splitlines() if line.startswith("(b)"))
    assert "tamp median whole-process time n/a over the 0 of 4 problem(s) tamp solved" in summary
    assert "7.000" not in summary and " 7.00" not in run.stdout  # the time limit is no measurement
    assert "argument --search: invalid choice: 'no-such-engine'" in run.stdout


# --- Slurm, and the optional extra -------------------------------------------------------------

def test_slurm_job_files_are_what_lab_writes_and_they_run_the_experiment(small_bench: Path, tmp_path: Path) -> None:
    """No cluster here: the job files are written without sbatch (--no-submit), read, and then run
    in order as Slurm would run them (each array task with its SLURM_ARRAY_TASK_ID)."""
    out = tmp_path / "cluster"
    run = compare(small_bench, "--domains", "blocks", "--max-problems", "1", "--time-limit", "20", "--slurm",
                  "--no-submit", "--partition", "infai_2", "--memory-per-cpu", "6G", "--time-limit-per-task",
                  "01:00:00", "--slurm-setup", "echo set up", "--out", out)
    assert run.returncode == 0, run.stdout + run.stderr
    jobs = sorted((out / "lab-grid-steps").iterdir())
    names = [job.name for job in jobs if not job.suffix]
    assert names == ["lab-01-build", "lab-02-start", "lab-03-parse", "lab-04-fetch", "lab-05-report"], names
    start = (out / "lab-grid-steps" / "lab-02-start").read_text()
    for line in ("#SBATCH --partition=infai_2", "#SBATCH --mem-per-cpu=6G", "#SBATCH --time=01:00:00",
                 "#SBATCH --array=1-3", "echo set up"):  # 3 runs: one per planner
        assert line in start, line
    assert str(out / "lab") in start
    build = (out / "lab-grid-steps" / "lab-01-build").read_text()
    assert f'"{out / "experiment.py"}" "build"' in build
    assert json.loads((out / "compare.json").read_text())["slurm"]["partition"] == "infai_2"
    assert "Wrote (not submitted) 5 Slurm job(s)" in run.stdout
    for name in names:
        for task in range(1, (3 if name == "lab-02-start" else 1) + 1):
            done = subprocess.run(["bash", str(out / "lab-grid-steps" / name)], capture_output=True, text=True,
                                  env={**os.environ, "SLURM_ARRAY_TASK_ID": str(task)}, timeout=300)
            assert done.returncode == 0, (name, done.stdout, done.stderr)
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(row["planner"], row["status"]) for row in rows] == [
        ("tamp", SOLVED), ("fd", SOLVED), ("pyperplan", SOLVED)], rows
    assert (out / "coverage.png").read_bytes()[:8] == PNG_SIGNATURE


def test_slurm_needs_an_output_folder_and_no_submit_needs_slurm(small_bench: Path) -> None:
    assert compare(small_bench, "--slurm").returncode == 2
    assert compare(small_bench, "--no-submit").returncode == 2


def test_without_the_compare_extra_the_command_says_what_to_install(small_bench: Path, tmp_path: Path) -> None:
    blocker = tmp_path / "no-lab"
    (blocker / "lab").mkdir(parents=True)
    (blocker / "lab" / "__init__.py").write_text("raise ImportError('lab is not installed', name='lab')\n")
    done = subprocess.run([sys.executable, "-m", "cli.main", "compare", str(small_bench)], capture_output=True,
                          text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(blocker)},
                          cwd=Path(__file__).resolve().parents[1])
    assert done.returncode == 1, done.stdout + done.stderr
    assert "needs the optional extra 'compare'" in done.stderr and "[compare]" in done.stderr
