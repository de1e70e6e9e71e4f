"""``tamp compare``: this planner against Fast Downward (lama-first) and pyperplan (GBFS + hFF).

Why whole processes: a user runs a planner as a command, so the figure that matters is
the wall time from launch to exit, start-up included; all three planners are measured the
same way, one subprocess per run, under the same wall-clock limit (the process group is
killed at the limit).  Every plan is replayed by unified-planning (``tamp.validation``)
before it counts: a planner that prints a wrong plan has not solved the problem.
"""

from __future__ import annotations

import csv
import datetime
import importlib.util
import json
import os
import platform
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

PLANNERS = ("tamp", "fd", "pyperplan")
PLANNER_TITLES = {"tamp": "tamp (lazy GBFS, hFF)", "fd": "Fast Downward lama-first",
                  "pyperplan": "pyperplan GBFS hFF"}
SLOW_REFERENCE_SECONDS = 1.0  # pyperplan time that separates "small" from "large" problems

SOLVED = "solved"
INVALID = "invalid"  # a plan was printed but unified-planning rejects it
UNSOLVABLE = "unsolvable"
TIMEOUT = "timeout"
ERROR = "error"

CSV_FIELDS = ("domain", "problem", "planner", "run", "status", "wall_time", "plan_length", "plan_cost",
              "valid", "validation", "exit_code", "note")


@dataclass(frozen=True)
class BenchmarkTask:
    domain: str
    problem: str  # file stem, e.g. "p03"
    domain_file: Path
    problem_file: Path

    @property
    def label(self) -> str:
        return f"{self.domain}/{self.problem}"


@dataclass
class RunRecord:
    domain: str
    problem: str
    planner: str
    run: int
    status: str
    wall_time: float
    plan_length: int | None = None
    plan_cost: float | None = None
    valid: bool | None = None
    validation: str = ""
    exit_code: int | None = None
    note: str = ""

    @property
    def solved(self) -> bool:
        return self.status == SOLVED


@dataclass
class ProblemSummary:
    """One planner on one problem over its ``--repeat`` runs."""

    domain: str
    problem: str
    planner: str
    runs: int
    solved: bool  # solved, with a valid plan, in more than half of the runs
    time: float  # median wall time; a run that did not solve counts as the time limit
    plan_length: float | None
    plan_cost: float | None
    flagged: bool  # some run printed a plan that failed validation


@dataclass
class ComparisonConfig:
    bench_dir: Path
    time_limit: float = 60.0
    planners: Sequence[str] = PLANNERS
    domains: Sequence[str] | None = None
    max_problems: int | None = None
    repeat: int = 1
    tamp_options: Sequence[str] = ()
    out_dir: Path | None = None


@dataclass
class ComparisonResult:
    config: ComparisonConfig
    machine: dict[str, Any]
    records: list[RunRecord] = field(default_factory=list)
    summaries: list[ProblemSummary] = field(default_factory=list)

    def report(self) -> str:
        return format_report(self)


# --- the benchmark set --------------------------------------------------------------------

def natural_key(text: str) -> list:
    """p2 before p10."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def find_tasks(bench_dir: Path, domains: Sequence[str] | None = None,
               max_problems: int | None = None) -> list[BenchmarkTask]:
    """Every ``<domain>/domain.pddl`` with the other ``.pddl`` files of its folder as problems.

    The paths are absolute (resolved against the current directory now): every run starts
    in a temporary working directory of its own, where a relative path would name nothing.
    """
    bench_dir = Path(bench_dir).absolute()
    if not bench_dir.is_dir():
        raise ValueError(f"{bench_dir} is not a folder")
    folders = sorted((path for path in bench_dir.iterdir() if (path / "domain.pddl").is_file()),
                     key=lambda path: natural_key(path.name))
    if domains:
        known = {folder.name for folder in folders}
        missing = [name for name in domains if name not in known]
        if missing:
            raise ValueError(f"no domain folder {', '.join(missing)} in {bench_dir} "
                             f"(there are: {', '.join(sorted(known))})")
        folders = [folder for folder in folders if folder.name in domains]
    tasks = []
    for folder in folders:
        problems = sorted((path for path in folder.glob("*.pddl") if path.name != "domain.pddl"),
                          key=lambda path: natural_key(path.name))
        if max_problems is not None:
            problems = problems[:max_problems]
        tasks.extend(BenchmarkTask(folder.name, problem.stem, folder / "domain.pddl", problem)
                     for problem in problems)
    return tasks


# --- running one planner on one problem --------------------------------------------------

def _console_script(name: str) -> Path | None:
    """The console script installed next to this Python, so the run is what a user types."""
    candidate = Path(sys.executable).parent / name
    return candidate if candidate.is_file() else None


def fast_downward_driver() -> Path:
    """The driver script bundled with up-fast-downward (it runs the bundled binaries)."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("up-fast-downward is not installed: pip install up-fast-downward")
    driver = Path(list(spec.submodule_search_locations)[0]) / "downward" / "fast-downward.py"
    if not driver.is_file():
        raise RuntimeError(f"the Fast Downward driver is missing: {driver}")
    return driver


def planner_command(planner: str, task: BenchmarkTask, work_dir: Path, plan_file: Path,
                    time_limit: float, tamp_options: Sequence[str] = ()) -> list[str]:
    """The command line of one run; it runs in ``work_dir`` and leaves its plan in ``plan_file``.

    The task's files are named by absolute paths: ``work_dir`` is not the caller's directory.
    """
    task = BenchmarkTask(task.domain, task.problem, Path(task.domain_file).absolute(),
                         Path(task.problem_file).absolute())
    if planner == "tamp":
        script = _console_script("tamp")
        start = [str(script)] if script else [sys.executable, "-m", "cli.main"]
        return [*start, "solve", str(task.domain_file), str(task.problem_file), "--json",
                "--plan-file", str(plan_file), "--time-limit", f"{time_limit:g}", *tamp_options]
    if planner == "fd":
        return [sys.executable, str(fast_downward_driver()), "--alias", "lama-first",
                "--plan-file", str(plan_file), str(task.domain_file), str(task.problem_file)]
    if planner == "pyperplan":
        # pyperplan writes PROBLEM.soln next to the problem: it gets copies in work_dir.
        domain_copy = work_dir / "domain.pddl"
        problem_copy = work_dir / task.problem_file.name
        shutil.copyfile(task.domain_file, domain_copy)
        shutil.copyfile(task.problem_file, problem_copy)
        script = _console_script("pyperplan")
        start = [str(script)] if script else [sys.executable, "-m", "pyperplan"]
        return [*start, "-s", "gbf", "-H", "hff", str(domain_copy), str(problem_copy)]
    raise ValueError(f"unknown planner '{planner}'; choose from {', '.join(PLANNERS)}")


def _plan_file_of(planner: str, task: BenchmarkTask, work_dir: Path) -> Path:
    if planner == "pyperplan":
        return work_dir / (task.problem_file.name + ".soln")
    return work_dir / "plan.txt"


@dataclass
class ProcessOutcome:
    exit_code: int | None  # None: killed at the time limit
    wall_time: float
    stdout: str
    stderr: str


def run_process(command: list[str], work_dir: Path, time_limit: float) -> ProcessOutcome:
    """Run ``command`` in its own process group and kill the whole group at the limit.

    Fast Downward's driver starts the translator and the search as children: killing
    only the driver would leave the search running and distort the next measurements.
    """
    start = time.perf_counter()
    process = subprocess.Popen(command, cwd=work_dir, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    try:
        stdout, stderr = process.communicate(timeout=time_limit)
        exit_code: int | None = process.returncode
    except subprocess.TimeoutExpired:
        _kill_group(process)
        stdout, stderr = process.communicate()
        exit_code = None
    wall_time = time.perf_counter() - start
    return ProcessOutcome(exit_code, wall_time, stdout or "", stderr or "")


def _kill_group(process: subprocess.Popen) -> None:
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def read_plan_file(path: Path) -> list[tuple[str, ...]]:
    """IPC plan text (``(action arg ...)`` per line, ';' comments) -> steps."""
    steps = []
    for line in path.read_text().splitlines():
        line = line.split(";", 1)[0].strip()
        if not line:
            continue
        words = line.strip("()").split()
        if words:
            steps.append(tuple(word.lower() for word in words))
    return steps


def _status_without_plan(planner: str, outcome: ProcessOutcome) -> tuple[str, str]:
    """Status and a note for a run that left no plan file."""
    code = outcome.exit_code
    if code is None:
        return TIMEOUT, "killed at the time limit"
    if planner == "tamp":
        by_code = {3: UNSOLVABLE, 4: TIMEOUT}
        if code in by_code:
            return by_code[code], ""
    elif planner == "fd":
        if code in (10, 11, 12):
            return UNSOLVABLE, f"Fast Downward exit code {code}"
        if code in (21, 23, 24):
            return TIMEOUT, f"Fast Downward exit code {code}"
    elif planner == "pyperplan" and code == 0:
        if "no solution" in (outcome.stdout + outcome.stderr).lower():
            return UNSOLVABLE, ""
    return ERROR, _last_line(outcome.stderr) or _last_line(outcome.stdout) or f"exit code {code}"


def _last_line(text: str) -> str:
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:300] if lines else ""


Validator = Callable[[Path, Path, list[tuple[str, ...]]], Any]


def run_planner(planner: str, task: BenchmarkTask, run: int, time_limit: float,
                tamp_options: Sequence[str] = (), validator: Validator | None = None) -> RunRecord:
    """One run, measured and validated."""
    if validator is None:
        from tamp.validation import validate_plan as validator
    with tempfile.TemporaryDirectory(prefix=f"tamp-compare-{planner}-") as folder:
        work_dir = Path(folder)
        plan_file = _plan_file_of(planner, task, work_dir)
        try:
            command = planner_command(planner, task, work_dir, plan_file, time_limit, tamp_options)
        except OSError as error:  # pyperplan's copies of the task files could not be made
            return RunRecord(task.domain, task.problem, planner, run, ERROR, 0.0,
                             note=f"cannot read {error.filename}: {error.strerror}")
        outcome = run_process(command, work_dir, time_limit)
        record = RunRecord(task.domain, task.problem, planner, run, ERROR, round(outcome.wall_time, 4),
                           exit_code=outcome.exit_code)
        if not plan_file.is_file() or (planner == "tamp" and outcome.exit_code != 0):
            record.status, record.note = _status_without_plan(planner, outcome)
            return record
        plan = read_plan_file(plan_file)
    record.plan_length = len(plan)
    verdict = validator(task.domain_file, task.problem_file, plan)
    record.valid = verdict.valid
    record.validation = verdict.reason
    if verdict.valid:
        record.status = SOLVED
        record.plan_cost = verdict.cost
    else:
        record.status = INVALID
        record.note = "plan rejected by unified-planning"
    return record


# --- the whole comparison ------------------------------------------------------------------

def run_comparison(config: ComparisonConfig, progress: Callable[[str], None] | None = None) -> ComparisonResult:
    for planner in config.planners:
        if planner not in PLANNERS:
            raise ValueError(f"unknown planner '{planner}'; choose from {', '.join(PLANNERS)}")
    if "fd" in config.planners:
        fast_downward_driver()  # fail before the first run, not in the middle
    tasks = find_tasks(config.bench_dir, config.domains, config.max_problems)
    if not tasks:
        raise ValueError(f"no <domain>/domain.pddl with problems found in {config.bench_dir}")
    result = ComparisonResult(config, machine_description())
    csv_writer = _CsvLog(config.out_dir / "results.csv") if config.out_dir else None
    total = len(tasks) * len(config.planners) * config.repeat
    done = 0
    try:
        for task in tasks:
            for planner in config.planners:
                for run in range(1, config.repeat + 1):
                    record = run_planner(planner, task, run, config.time_limit, config.tamp_options,
                                         validator=validate_once)
                    result.records.append(record)
                    done += 1
                    if csv_writer:
                        csv_writer.write(record)
                    if progress:
                        progress(progress_line(done, total, task, record))
    finally:
        if csv_writer:
            csv_writer.close()
    result.summaries = summarize(result.records, config.time_limit)
    if config.out_dir:
        write_json(result, config.out_dir / "results.json")
    return result


_VALIDATION_CACHE: dict[tuple, Any] = {}


def validate_once(domain: Path, problem: Path, plan: list[tuple[str, ...]]) -> Any:
    """``validate_plan``, once per task and plan: ``--repeat`` gives the same plan many times."""
    from tamp.validation import validate_plan

    key = (str(domain), str(problem), tuple(plan))
    if key not in _VALIDATION_CACHE:
        _VALIDATION_CACHE[key] = validate_plan(domain, problem, plan)
    return _VALIDATION_CACHE[key]


class _CsvLog:
    """results.csv, a row written as soon as its run ends, so a long run can be read early."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file = path.open("w", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=CSV_FIELDS)
        self._writer.writeheader()
        self._file.flush()

    def write(self, record: RunRecord) -> None:
        self._writer.writerow(asdict(record))
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def progress_line(done: int, total: int, task: BenchmarkTask, record: RunRecord) -> str:
    width = len(str(total))
    parts = [f"[{done:>{width}}/{total}]", f"{record.planner:<9}", task.label, record.status,
             f"{record.wall_time:.2f} s"]
    if record.plan_length is not None:
        parts.append(f"len {record.plan_length}")
    if record.valid is not None:
        parts.append("valid" if record.valid else "INVALID")
    if record.note and record.status != SOLVED:
        parts.append(f"({record.note})")
    return " ".join(parts)


def summarize(records: list[RunRecord], time_limit: float) -> list[ProblemSummary]:
    groups: dict[tuple[str, str, str], list[RunRecord]] = {}
    for record in records:
        groups.setdefault((record.domain, record.problem, record.planner), []).append(record)
    summaries = []
    for (domain, problem, planner), runs in groups.items():
        solved_runs = [run for run in runs if run.solved]
        times = [run.wall_time if run.solved else max(run.wall_time, time_limit) for run in runs]
        solved = len(solved_runs) * 2 > len(runs)
        summaries.append(ProblemSummary(
            domain, problem, planner, len(runs), solved,
            round(statistics.median(times), 4),
            statistics.median(run.plan_length for run in solved_runs) if solved else None,
            _median([run.plan_cost for run in solved_runs if run.plan_cost is not None]) if solved else None,
            any(run.status == INVALID for run in runs)))
    return summaries


# --- the report -----------------------------------------------------------------------------

def machine_description() -> dict[str, Any]:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu_count": os.cpu_count(), "cpu_model": model, "python": platform.python_version(),
            "platform": platform.platform(), "date": datetime.datetime.now().isoformat(timespec="seconds")}


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _number(value: float | None, digits: int = 2) -> str:
    if value is None:
        return "-"
    if float(value).is_integer() and digits == 0:
        return str(int(value))
    return f"{value:.{digits}f}"


def _seconds(value: float | None, digits: int = 2) -> str:
    """A time in seconds, or "n/a" when there is none (a median over no solved problem)."""
    return "n/a" if value is None else f"{value:.{digits}f} s"


def error_records(result: ComparisonResult) -> list[RunRecord]:
    """The runs that ended in an error: no plan, no proof of unsolvability, no timeout.

    A planner that could not read its input, crashed or was given a bad option belongs
    here; such a comparison measured nothing for those runs.
    """
    return [record for record in result.records if record.status == ERROR]


def format_report(result: ComparisonResult) -> str:
    config = result.config
    planners = list(config.planners)
    by_key = {(s.domain, s.problem, s.planner): s for s in result.summaries}
    domains = list(dict.fromkeys(s.domain for s in result.summaries))
    lines = [f"Machine: {result.machine['cpu_count']} CPU(s), {result.machine['cpu_model']}; "
             f"Python {result.machine['python']}; {result.machine['date']}",
             f"Time limit {config.time_limit:g} s per run (whole process, wall clock); "
             f"{config.repeat} run(s) per problem, median shown.",
             "Planners: " + "; ".join(f"{name} = {PLANNER_TITLES[name]}" for name in planners)
             + (f" (tamp options: {' '.join(config.tamp_options)})" if config.tamp_options else ""),
             "Coverage = problems solved with a plan that unified-planning validates; "
             "time and length are medians over the problems that planner solved.", ""]
    header = f"{'domain':<16}{'probs':>6}"
    for planner in planners:
        header += f" | {planner:>9} {'time s':>7} {'len':>6}"
    lines.append(header)
    lines.append("-" * len(header))
    problems_of = {domain: sorted({s.problem for s in result.summaries if s.domain == domain}, key=natural_key)
                   for domain in domains}
    for domain in [*domains, None]:
        names = [(d, p) for d in (domains if domain is None else [domain]) for p in problems_of[d]]
        row = f"{'all' if domain is None else domain:<16}{len(names):>6}"
        for planner in planners:
            summaries = [by_key[(d, p, planner)] for d, p in names if (d, p, planner) in by_key]
            solved = [s for s in summaries if s.solved]
            coverage = f"{len(solved)}/{len(summaries)}"
            row += (f" | {coverage:>9} {_number(_median([s.time for s in solved])):>7} "
                    f"{_number(_median([s.plan_length for s in solved]), 1):>6}")
        if domain is None:
            lines.append("-" * len(header))
        lines.append(row)
    flagged = [s for s in result.summaries if s.flagged]
    if flagged:
        lines.append("")
        lines.append("Plans rejected by validation: " + ", ".join(
            f"{s.planner} {s.domain}/{s.problem}" for s in flagged))
    errors = error_records(result)
    if errors:
        lines.append("")
        lines.append(f"Runs that ended in an error ({len(errors)} of {len(result.records)}; not counted as solved):")
        lines.extend(f"  {r.planner} {r.domain}/{r.problem} run {r.run}: {r.note or 'exit code ' + str(r.exit_code)}"
                     for r in errors[:20])
        if len(errors) > 20:
            lines.append(f"  ... and {len(errors) - 20} more (see results.csv)")
    lines.append("")
    lines.extend(summary_lines(result))
    return "\n".join(lines)


def summary_lines(result: ComparisonResult) -> list[str]:
    planners = set(result.config.planners)
    if not {"tamp", "pyperplan"} <= planners:
        return ["(the tamp vs pyperplan summary needs both planners)"]
    by_problem: dict[tuple[str, str], dict[str, ProblemSummary]] = {}
    for s in result.summaries:
        by_problem.setdefault((s.domain, s.problem), {})[s.planner] = s
    pairs = [(runs["tamp"], runs["pyperplan"]) for runs in by_problem.values()
             if "tamp" in runs and "pyperplan" in runs]
    large = [(ours, theirs) for ours, theirs in pairs
             if ours.solved and theirs.solved and theirs.time >= SLOW_REFERENCE_SECONDS]
    ratios = [theirs.time / ours.time for ours, theirs in large]
    small = [(ours, theirs) for ours, theirs in pairs if theirs.solved and theirs.time < SLOW_REFERENCE_SECONDS]
    lines = []
    if ratios:
        lines.append(f"(a) Problems both solve where pyperplan needs >= {SLOW_REFERENCE_SECONDS:g} s: "
                     f"median pyperplan time / tamp time = {statistics.median(ratios):.2f} "
                     f"over {len(ratios)} problem(s) (min {min(ratios):.2f}, max {max(ratios):.2f}).")
    else:
        lines.append(f"(a) No problem that both solve takes pyperplan >= {SLOW_REFERENCE_SECONDS:g} s.")
    if small:
        # Over the problems tamp solved: an unsolved run's time is the time limit, no measurement.
        times = [ours.time for ours, _ in small if ours.solved]
        lines.append(f"(b) Small problems (pyperplan solves in < {SLOW_REFERENCE_SECONDS:g} s): tamp median "
                     f"whole-process time {_seconds(_median(times), 3)} over the {len(times)} of {len(small)} "
                     f"problem(s) tamp solved (pyperplan median {statistics.median(t.time for _, t in small):.3f} s).")
    else:
        lines.append(f"(b) No problem that pyperplan solves in < {SLOW_REFERENCE_SECONDS:g} s.")
    coverage = []
    for domain in dict.fromkeys(s.domain for s in result.summaries):
        ours = [o for o, _ in pairs if o.domain == domain]
        theirs = [t for _, t in pairs if t.domain == domain]
        coverage.append(f"{domain} {sum(o.solved for o in ours)}/{len(ours)} vs "
                        f"{sum(t.solved for t in theirs)}/{len(theirs)}")
    lines.append("(c) Coverage tamp vs pyperplan: " + "; ".join(coverage) + ".")
    return lines


def write_json(result: ComparisonResult, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    config = asdict(result.config)
    config["bench_dir"] = str(result.config.bench_dir)
    config["out_dir"] = str(result.config.out_dir) if result.config.out_dir else None
    config["planners"] = list(result.config.planners)
    config["tamp_options"] = list(result.config.tamp_options)
    document = {"machine": result.machine, "config": config,
                "runs": [asdict(record) for record in result.records],
                "problems": [asdict(summary) for summary in result.summaries],
                "report": format_report(result).splitlines()}
    path.write_text(json.dumps(document, indent=2) + "\n")
