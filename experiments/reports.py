"""What a comparison found: runs read from Lab's combined properties, summarised, tabulated and plotted.

Lab's fetch step gathers every run's properties into ``<eval dir>/properties`` (JSON, one
entry per run id).  From there this module writes the per-domain table (stdout), a CSV row
and a JSON object per run, a cactus plot (problems solved within a time) and one scatter
plot of tamp against each other planner (matplotlib PNGs).
"""

from __future__ import annotations

import csv
import datetime
import json
import os
import platform
import statistics
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from experiments.parsers import ERROR, INVALID, SOLVED
from experiments.planners import PLANNER_TITLES
from experiments.suite import natural_key

SLOW_REFERENCE_SECONDS = 1.0  # pyperplan time that separates "small" from "large" problems
CSV_FIELDS = ("domain", "problem", "planner", "run", "status", "wall_time", "plan_length", "plan_cost",
              "valid", "validation", "exit_code", "note")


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
    """One planner on one problem over its repeated runs."""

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
class Findings:
    """The runs of one comparison and what they mean."""

    planners: list[str]
    time_limit: float
    repeat: int
    tamp_options: list[str]
    machine: dict[str, Any]
    records: list[RunRecord]
    summaries: list[ProblemSummary]

    @property
    def errors(self) -> list[RunRecord]:
        """Runs that ended in an error: no plan, no proof of unsolvability, no timeout; or
        a plan that unified-planning rejects.

        A planner that could not read its input, crashed, was given a bad option or printed
        a wrong plan belongs here; such a comparison measured nothing for those runs.
        """
        return [record for record in self.records if record.status in (ERROR, INVALID)]


def records_from_properties(path: Path) -> list[RunRecord]:
    """Lab's combined properties file -> one record per run (``findings_of`` orders them)."""
    runs = json.loads(Path(path).read_text())
    records = []
    for props in runs.values():
        records.append(RunRecord(
            domain=props["domain"], problem=props["problem"], planner=props["algorithm"], run=props["repeat"],
            status=props.get("status", ERROR), wall_time=round(float(props.get("wall_time", 0.0)), 4),
            plan_length=props.get("plan_length"), plan_cost=props.get("plan_cost"), valid=props.get("valid"),
            validation=props.get("validation", ""), exit_code=props.get("exit_code"),
            note=props.get("note", "the run left no properties (see its driver.log)")))
    return records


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
    return f"{value:.{digits}f}"


def _seconds(value: float | None, digits: int = 2) -> str:
    """A time in seconds, or "n/a" when there is none (a median over no solved problem)."""
    return "n/a" if value is None else f"{value:.{digits}f} s"


# --- the table ---------------------------------------------------------------------------------

def format_report(findings: Findings) -> str:
    planners = findings.planners
    by_key = {(s.domain, s.problem, s.planner): s for s in findings.summaries}
    domains = list(dict.fromkeys(s.domain for s in findings.summaries))
    machine = findings.machine
    lines = [f"Machine: {machine['cpu_count']} CPU(s), {machine['cpu_model']}; Python {machine['python']}; "
             f"{machine['date']}",
             f"Time limit {findings.time_limit:g} s per run (Downward Lab; whole process, wall clock from launch to exit); "
             f"{findings.repeat} run(s) per problem, median shown.",
             "Planners: " + "; ".join(f"{name} = {PLANNER_TITLES[name]}" for name in planners)
             + (f" (tamp options: {' '.join(findings.tamp_options)})" if findings.tamp_options else ""),
             "Coverage = problems solved with a plan that unified-planning validates; "
             "time and length are medians over the problems that planner solved.", ""]
    header = f"{'domain':<16}{'probs':>6}"
    for planner in planners:
        header += f" | {planner:>9} {'time s':>7} {'len':>6}"
    lines.append(header)
    lines.append("-" * len(header))
    problems_of = {domain: sorted({s.problem for s in findings.summaries if s.domain == domain}, key=natural_key)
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
    flagged = [s for s in findings.summaries if s.flagged]
    if flagged:
        lines.append("")
        lines.append("Plans rejected by validation: " + ", ".join(
            f"{s.planner} {s.domain}/{s.problem}" for s in flagged))
    errors = findings.errors
    if errors:
        lines.append("")
        lines.append(f"Runs that ended in an error or with a rejected plan ({len(errors)} of {len(findings.records)}; "
                     f"not counted as solved):")
        lines.extend(f"  {r.planner} {r.domain}/{r.problem} run {r.run}: {r.note or 'exit code ' + str(r.exit_code)}"
                     for r in errors[:20])
        if len(errors) > 20:
            lines.append(f"  ... and {len(errors) - 20} more (see results.csv)")
    lines.append("")
    lines.extend(summary_lines(findings))
    return "\n".join(lines)


def summary_lines(findings: Findings) -> list[str]:
    if not {"tamp", "pyperplan"} <= set(findings.planners):
        return ["(the tamp vs pyperplan summary needs both planners)"]
    by_problem: dict[tuple[str, str], dict[str, ProblemSummary]] = {}
    for s in findings.summaries:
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
    for domain in dict.fromkeys(s.domain for s in findings.summaries):
        ours = [o for o, _ in pairs if o.domain == domain]
        theirs = [t for _, t in pairs if t.domain == domain]
        coverage.append(f"{domain} {sum(o.solved for o in ours)}/{len(ours)} vs "
                        f"{sum(t.solved for t in theirs)}/{len(theirs)}")
    lines.append("(c) Coverage tamp vs pyperplan: " + "; ".join(coverage) + ".")
    return lines


# --- files ---------------------------------------------------------------------------------------

def write_csv(findings: Findings, path: Path) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for record in findings.records:
            writer.writerow(asdict(record))


def write_json(findings: Findings, path: Path) -> None:
    document = {"machine": findings.machine,
                "config": {"planners": findings.planners, "time_limit": findings.time_limit,
                           "repeat": findings.repeat, "tamp_options": findings.tamp_options},
                "runs": [asdict(record) for record in findings.records],
                "problems": [asdict(summary) for summary in findings.summaries],
                "report": format_report(findings).splitlines()}
    path.write_text(json.dumps(document, indent=2) + "\n")


def write_plots(findings: Findings, folder: Path) -> list[Path]:
    """coverage.png (problems solved within t, per planner) and one scatter per other planner."""
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt

    written = []
    figure, axes = plt.subplots(figsize=(6, 4))
    for planner in findings.planners:
        times = sorted(s.time for s in findings.summaries if s.planner == planner and s.solved)
        axes.step([0.0, *times], range(len(times) + 1), where="post", label=PLANNER_TITLES[planner])
    axes.set_xscale("symlog", linthresh=0.1)
    axes.set_xlim(0, findings.time_limit)
    axes.set_xlabel("whole-process wall time (s)")
    axes.set_ylabel("problems solved")
    axes.set_title(f"Coverage over time ({len({(s.domain, s.problem) for s in findings.summaries})} problems)")
    axes.legend(loc="lower right")
    axes.grid(True, alpha=0.3)
    figure.tight_layout()
    path = folder / "coverage.png"
    figure.savefig(path, dpi=120)
    plt.close(figure)
    written.append(path)
    if "tamp" not in findings.planners:
        return written
    by_key = {(s.domain, s.problem, s.planner): s for s in findings.summaries}
    for other in findings.planners:
        if other == "tamp":
            continue
        pairs = [(by_key[(d, p, "tamp")], s) for (d, p, planner), s in by_key.items()
                 if planner == other and (d, p, "tamp") in by_key]
        figure, axes = plt.subplots(figsize=(4.8, 4.8))
        limit = findings.time_limit

        def shown(summary: ProblemSummary) -> float:
            return summary.time if summary.solved else limit  # unsolved: at the limit, on the border

        axes.scatter([shown(theirs) for _, theirs in pairs], [shown(ours) for ours, _ in pairs], s=14)
        low = min([0.01] + [shown(s) for pair in pairs for s in pair])
        axes.plot([low, limit], [low, limit], color="grey", linewidth=0.8)
        axes.set_xscale("log")
        axes.set_yscale("log")
        axes.set_xlim(low, limit * 1.2)
        axes.set_ylim(low, limit * 1.2)
        axes.set_xlabel(f"{PLANNER_TITLES[other]} (s)")
        axes.set_ylabel(f"{PLANNER_TITLES['tamp']} (s)")
        axes.set_title("Whole-process time per problem (unsolved at the limit)", fontsize=9)
        figure.tight_layout()
        path = folder / f"scatter-tamp-{other}.png"
        figure.savefig(path, dpi=120)
        plt.close(figure)
        written.append(path)
    return written


__all__ = ["RunRecord", "ProblemSummary", "Findings", "records_from_properties", "summarize", "format_report",
           "write_csv", "write_json", "write_plots", "machine_description"]
