"""Measure the seed paper's Table 1 (Karlsson et al. 2012) with ``tamp solve`` and print it
next to the paper's figures.

Each row is one problem at one resolution ("6 x 60": 6 grasp yaws per pick, 60 poses per
place).  The script runs ``tamp solve pddl/robot/domain.pddl pddl/robot/<problem>.pddl
--json --resolution can-move-pick=A,can-move-place=B`` in a fresh process ``--runs`` times
and reports the median of every column.

The planner is deterministic: with one seed every run makes the same choices and gives the
same counters, so the medians of repeated runs measure only timing noise.  ``--vary-seed``
gives run k the seed k (environment variable TAMP_ROBOT_SEED), which changes IK restarts
and RRT-Connect; the Halton samples, which decide most counters, stay the same.  A run that
hits ``--time-limit`` is shown with ">" before its time; with one seed it is not repeated,
since it would time out again.

    python scripts/table1.py --runs 5 --time-limit 600 --save table1.json
    python scripts/table1.py --load table1.json --markdown
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DOMAIN = ROOT / "pddl" / "robot" / "domain.pddl"
PROBLEM_FILES = {"P1": "p1_box", "P2": "p2_tray2", "P3": "p3_tray3", "P4": "p4_tray4", "P5": "p5_tray4",
                 "P6": "p6_tray4"}
COLUMNS = ["time", "plans", "sym_bt", "acts", "attachment_time", "conf", "fail_conf", "conf_bt", "fail_conf_bt"]
HEADERS = ["Time", "#plans", "#sym bt", "#acts", "Time attach", "#conf", "#fail conf", "#conf bt", "#fail c bt"]


@dataclass(frozen=True)
class PaperRow:
    """One line of the paper's Table 1 (averages of 10 runs; 'Time path' is its path-planning time)."""

    problem: str
    picks: int
    places: int
    figures: tuple[float, ...]  # in the order of COLUMNS


# Karlsson et al. 2012, Table 1.
PAPER = [
    PaperRow("P1", 6, 60, (17.3638, 10, 5, 5, 17.3597, 225.2, 1087, 215.2, 950.8)),
    PaperRow("P1", 2, 60, (5.4522, 10, 5, 5, 5.4479, 73.6, 221.8, 63.6, 93.4)),
    PaperRow("P2", 16, 120, (4.7092, 4, 0, 4, 4.7053, 26.1, 2484.1, 23.1, 2362.9)),
    PaperRow("P2", 6, 60, (1.7159, 4, 0, 4, 1.7129, 13.6, 484.4, 10.6, 423.4)),
    PaperRow("P2", 2, 30, (0.7986, 4, 0, 4, 0.7962, 8.4, 82, 5.4, 50.9)),
    PaperRow("P3", 16, 120, (11.9506, 6, 0, 6, 11.9467, 59.2, 6064.6, 55.2, 5822.6)),
    PaperRow("P3", 6, 60, (4.1042, 6, 0, 6, 4.1006, 30.4, 1253.7, 26.2, 1143.1)),
    PaperRow("P3", 2, 60, (2.2240, 6, 0, 6, 2.2215, 19.6, 461.8, 15.6, 339.8)),
    PaperRow("P4", 16, 120, (1056.9276, 8, 0, 8, 1056.9241, 4193.7, 459769.7, 4186.7, 459564.7)),
    PaperRow("P4", 12, 60, (154.1280, 8, 0, 8, 154.1246, 716, 37909.4, 709.1, 37819.7)),
    PaperRow("P4", 6, 60, (15.0828, 8, 0, 8, 15.0792, 84, 3647, 77, 3562)),
    PaperRow("P5", 16, 120, (0.3184, 4, 0, 4, 0.3162, 4, 9, 0, 0)),
    PaperRow("P5", 6, 60, (0.3420, 4, 0, 4, 0.3393, 4, 9, 0, 0)),
    PaperRow("P5", 2, 30, (0.3175, 4, 0, 4, 0.3145, 4, 9, 0, 0)),
    PaperRow("P6", 16, 120, (0.7151, 6, 0, 6, 0.7121, 6.1, 89.4, 0.2, 2.2)),
    PaperRow("P6", 6, 60, (0.5324, 6, 0, 6, 0.5284, 6.1, 30.5, 0.2, 2.3)),
    PaperRow("P6", 2, 60, (0.6374, 6, 0, 6, 0.6349, 6.6, 40.6, 0.7, 12.4)),
]


@dataclass
class Run:
    seed: int
    exit_code: int
    status: str
    geometry: dict[str, Any]


@dataclass
class Measured:
    problem: str
    picks: int
    places: int
    runs: list[Run] = field(default_factory=list)

    def median(self, column: str) -> float | None:
        values = [run.geometry.get(column) for run in self.runs]
        numbers = [v for v in values if isinstance(v, int | float)]
        return statistics.median(numbers) if numbers else None

    @property
    def timed_out(self) -> bool:
        return any(run.status == "timeout" for run in self.runs)

    @property
    def status(self) -> str:
        counts: dict[str, int] = {}
        for run in self.runs:
            counts[run.status] = counts.get(run.status, 0) + 1
        return ", ".join(f"{status} {n}/{len(self.runs)}" for status, n in sorted(counts.items()))


def run_once(row: PaperRow, seed: int, time_limit: float | None) -> Run:
    """One ``tamp solve --json`` in a fresh process (a fresh process is a fresh OMPL seed)."""
    command = [sys.executable, "-m", "cli.main", "solve", str(DOMAIN),
               str(ROOT / "pddl" / "robot" / f"{PROBLEM_FILES[row.problem]}.pddl"), "--json",
               "--resolution", f"can-move-pick={row.picks},can-move-place={row.places}"]
    if time_limit is not None:
        command += ["--time-limit", str(time_limit)]
    env = {**os.environ, "TAMP_ROBOT_SEED": str(seed)}
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    try:
        answer = json.loads(done.stdout)
    except json.JSONDecodeError:
        return Run(seed, done.returncode, "error", {"message": done.stderr.strip()[-500:]})
    return Run(seed, done.returncode, answer["status"], answer["statistics"].get("geometry", {}))


def measure(rows: list[PaperRow], runs: int, time_limit: float | None, vary_seed: bool) -> list[Measured]:
    results = []
    for row in rows:
        measured = Measured(row.problem, row.picks, row.places)
        for k in range(runs):
            seed = k + 1 if vary_seed else 1
            run = run_once(row, seed, time_limit)
            measured.runs.append(run)
            print(f"{row.problem} {row.picks}x{row.places} run {k + 1}/{runs} (seed {seed}): {run.status} "
                  f"{run.geometry.get('time', '?')} s", file=sys.stderr, flush=True)
            if run.status == "timeout" and not vary_seed:
                break  # the same deterministic run would time out again
        results.append(measured)
    return results


def _number(value: float | None, column: str) -> str:
    if value is None:
        return "-"
    if column in ("time", "attachment_time"):
        return f"{value:.4f}" if value < 10 else f"{value:.1f}"
    return f"{value:g}" if value != int(value) else f"{int(value)}"


def table_rows(rows: list[PaperRow], results: list[Measured]) -> list[list[str]]:
    """Two lines per row: what we measured (median) and the paper's average."""
    by_key = {(m.problem, m.picks, m.places): m for m in results}
    lines = []
    for row in rows:
        measured = by_key.get((row.problem, row.picks, row.places))
        resolution = f"{row.picks} x {row.places}"
        if measured is not None and measured.runs:
            cells = [_number(measured.median(c), c) for c in COLUMNS]
            if measured.timed_out:
                cells[0] = ">" + cells[0]
            lines.append([row.problem, resolution, "tamp", *cells, measured.status])
        else:
            lines.append([row.problem, resolution, "tamp", *["-"] * len(COLUMNS), "not run"])
        lines.append(["", "", "paper", *[_number(v, c) for v, c in zip(row.figures, COLUMNS)], "avg of 10"])
    return lines


def render(lines: list[list[str]], markdown: bool) -> str:
    header = ["Problem", "Resol", "Source", *HEADERS, "Runs"]
    if markdown:
        out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        out += ["| " + " | ".join(line) + " |" for line in lines]
        return "\n".join(out)
    widths = [max(len(r[i]) for r in [header, *lines]) for i in range(len(header))]
    def fmt(cells: list[str]) -> str:
        return "  ".join(c.rjust(w) if i > 2 else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths)))
    return "\n".join([fmt(header), fmt(["-" * w for w in widths]), *map(fmt, lines)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per row (default 5)")
    parser.add_argument("--time-limit", type=float, default=600.0, help="seconds per run (default 600)")
    parser.add_argument("--problems", default="", help="only these problems, e.g. P2,P5")
    parser.add_argument("--vary-seed", action="store_true", help="run k uses seed k (TAMP_ROBOT_SEED)")
    parser.add_argument("--markdown", action="store_true", help="print a markdown table")
    parser.add_argument("--save", type=Path, help="write the raw runs as JSON")
    parser.add_argument("--load", type=Path, help="print a table from runs saved with --save (runs nothing)")
    args = parser.parse_args(argv)
    wanted = {p.strip().upper() for p in args.problems.split(",") if p.strip()}
    rows = [row for row in PAPER if not wanted or row.problem in wanted]
    if args.load:
        results = [Measured(m["problem"], m["picks"], m["places"], [Run(**r) for r in m["runs"]])
                   for m in json.loads(args.load.read_text())]
    else:
        results = measure(rows, args.runs, args.time_limit, args.vary_seed)
        if args.save:
            args.save.write_text(json.dumps([asdict(m) for m in results], indent=1))
    print(render(table_rows(rows, results), args.markdown))
    return 0


if __name__ == "__main__":
    sys.exit(main())
