"""Measure the seed paper's Table 1 (Karlsson et al. 2012) with ``tamp solve``, in the informed
and the chronological backtracking modes, and print both next to the paper's figures.

Each row is one problem at one resolution ("6 x 60": 6 grasp yaws per pick, 60 poses per
place).  For every mode of ``--modes`` the script runs ``tamp solve pddl/robot/domain.pddl
pddl/robot/<problem>.pddl --json --backtracking MODE --resolution
can-move-pick=A,can-move-place=B`` in a fresh process (``--runs`` times for informed,
``--chronological-runs`` times for chronological), each as a run of one Downward Lab
experiment (``experiments.lab_experiment``; needs the extra ``compare``), and prints three
lines per row: the median of every column for informed, the same for chronological, and
the paper's average of 10 runs.  Beside the medians, the mean and the range (min-max) of
Time and Checker calls over the runs.

Columns:

* Time: the whole-process wall time, measured around the process by ``experiments.timed``
  (``time.perf_counter()``): Python start-up, imports, parsing, grounding, building the
  PyBullet/FCL/OMPL world and planning -- what a user of ``tamp solve`` waits for.  The
  paper's Time is its planner's total time.
* Time plan: ``planning_time``, the seconds spent after the geometric world was built.
* Checker calls: ``conf + fail_conf``, every call of a geometric checker (the paper's
  #conf + #fail conf).
* #plans, #sym bt, #acts, Time attach, #conf, #fail conf, #conf bt, #fail c bt: the
  paper's Table 1 counters as ``statistics.geometry`` reports them.
* Runs: the statuses of the runs (e.g. "solved 5/5").

Every figure is the median of the runs of its mode (of the per-run sums for Checker calls),
so one slow run on a shared machine does not move it.  The planner is deterministic: with
one seed every run makes the same choices and gives the same counters, so repeated runs
measure only timing noise; that is why chronological, which is deterministic and slow
(minutes on the largest rows: about 220 s on P4, 294 s on P3 16 x 120), runs once by
default.  ``--vary-seed`` gives run k the seed k (``--option seed=k``),
which changes IK restarts and RRT-Connect; the Halton samples, which decide most counters,
stay the same.  A run that hits ``--time-limit`` is shown with ">" before its time; with
one seed it is not repeated, since it would time out again.

A higher resolution only adds samples: sample i of a pick or place is the same point
whatever the resolution.  So a counter that is not monotone in the resolution (more calls at a
lower resolution, or the same calls at two resolutions) comes from the order in which the
samples are enumerated, not from different samples.

The last three columns, on the informed line, are the project's targets for the informed
mode; each prints "ok" or "MISS" with its figure:

* Target time: bound = min(paper Time / 5, 3 s), except P4 16 x 120 whose bound is 10 s.
  The whole-process Time is held to it, except where paper Time / 5 is below the
  process start-up -- the median over the informed runs of whole-process time minus
  planning_time, i.e. Python start-up + parsing + grounding + ``setup_time`` -- where no
  process could meet it; there the bound applies to Time plan.  The cell names the rule
  ("process" or "planning", with the start-up).  The start-up measured on the development
  machine (2 shared cores) was 0.7 to 1.3 s, depending on its load, so: the process rule
  applies to P1 6 x 60 (paper / 5 = 3.47 s), P3 16 x 120 (2.39 s) and the three P4 rows;
  the planning rule to P2 6 x 60 and 2 x 30, P3 2 x 60, P5 and P6 (paper / 5 <= 0.44 s);
  P1 2 x 60 (1.09 s), P2 16 x 120 (0.94 s) and P3 6 x 60 (0.82 s) are within the start-up's
  spread and go by the start-up measured in the runs (P3 6 x 60 took the planning rule at
  1.0 s).
* Target calls: informed Checker calls <= the paper's #conf + #fail conf.
* Chrono/informed: on P3 6 x 60 and P4 6 x 60, chronological Checker calls / informed
  Checker calls >= 20 (">=" when chronological timed out: its calls are then a lower
  bound).

A target counts as met only when every run of the mode solved the problem.

    python scripts/table1.py --runs 5 --time-limit 600 --save table1.json
    python scripts/table1.py --load table1.json --markdown
    python scripts/table1.py --problems P2,P5 --runs 1
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # experiments/ (needs the extra 'compare')
DOMAIN = ROOT / "pddl" / "robot" / "domain.pddl"
PROBLEM_FILES = {"P1": "p1_box", "P2": "p2_tray2", "P3": "p3_tray3", "P4": "p4_tray4", "P5": "p5_tray4",
                 "P6": "p6_tray4"}
MODES = ("informed", "chronological")
# The paper's figures, in the order of PaperRow.figures.
PAPER_COLUMNS = ["time", "plans", "sym_bt", "acts", "attachment_time", "conf", "fail_conf", "conf_bt",
                 "fail_conf_bt"]
# Printed columns: "wall_time", "planning_time" and "calls" are derived per run (Run.value).
COLUMNS = ["wall_time", "planning_time", "calls", "plans", "sym_bt", "acts", "attachment_time", "conf", "fail_conf",
           "conf_bt", "fail_conf_bt"]
HEADERS = ["Time", "Time plan", "Checker calls", "#plans", "#sym bt", "#acts", "Time attach", "#conf",
           "#fail conf", "#conf bt", "#fail c bt"]
SECONDS = {"wall_time", "planning_time", "attachment_time"}
# Beside the medians: mean and range over the runs of Time and Checker calls.
SPREAD_COLUMNS = ["wall_time", "calls"]
SPREAD_HEADERS = ["Time mean (min-max)", "Calls mean (min-max)"]
TIME_CAP = 3.0  # seconds: the time target is min(paper / 5, 3 s) ...
TIME_BOUNDS = {("P4", 16, 120): 10.0}  # ... except on these rows
RATIO_ROWS = {("P3", 6, 60), ("P4", 6, 60)}  # where chronological / informed calls must be >= RATIO_TARGET
RATIO_TARGET = 20.0


@dataclass(frozen=True)
class PaperRow:
    """One line of the paper's Table 1 (averages of 10 runs; 'Time path' is its path-planning time)."""

    problem: str
    picks: int
    places: int
    figures: tuple[float, ...]  # in the order of PAPER_COLUMNS

    @property
    def key(self) -> tuple[str, int, int]:
        return self.problem, self.picks, self.places

    def value(self, column: str) -> float | None:
        """The paper's figure for a printed column (it has no planning-only time)."""
        figures = dict(zip(PAPER_COLUMNS, self.figures))
        if column == "wall_time":
            return figures["time"]
        if column == "calls":
            return figures["conf"] + figures["fail_conf"]
        return figures.get(column)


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
    """One ``tamp solve`` process: its answer's geometry statistics and the wall time we measured."""

    seed: int
    exit_code: int
    status: str
    geometry: dict[str, Any]
    wall_time: float | None = None  # None in files saved before the whole-process time was measured

    def value(self, column: str) -> float | None:
        """A printed column's figure for this run (derived columns computed here, per run)."""
        if column == "wall_time":
            return self.wall_time
        if column == "calls":
            conf, fail = self.value("conf"), self.value("fail_conf")
            return None if conf is None or fail is None else conf + fail
        if column == "startup":
            planning = self.value("planning_time")
            return None if self.wall_time is None or planning is None else self.wall_time - planning
        value = self.geometry.get(column)
        return value if isinstance(value, int | float) and not isinstance(value, bool) else None


@dataclass
class Measured:
    """The runs of one row in one backtracking mode."""

    problem: str
    picks: int
    places: int
    mode: str = "informed"  # files saved before the modes existed hold informed runs
    runs: list[Run] = field(default_factory=list)

    @property
    def key(self) -> tuple[str, int, int]:
        return self.problem, self.picks, self.places

    def numbers(self, column: str) -> list[float]:
        return [v for v in (run.value(column) for run in self.runs) if v is not None]

    def median(self, column: str) -> float | None:
        numbers = self.numbers(column)
        return statistics.median(numbers) if numbers else None

    def spread(self, column: str) -> str:
        """mean (min-max) over the runs: the paper gave averages of 10 runs."""
        numbers = self.numbers(column)
        if not numbers:
            return "-"
        mean = statistics.mean(numbers)
        return f"{_number(mean, column)} ({_number(min(numbers), column)}-{_number(max(numbers), column)})"

    @property
    def timed_out(self) -> bool:
        return any(run.status == "timeout" for run in self.runs)

    @property
    def all_solved(self) -> bool:
        return bool(self.runs) and all(run.status == "solved" for run in self.runs)

    @property
    def status(self) -> str:
        counts: dict[str, int] = {}
        for run in self.runs:
            counts[run.status] = counts.get(run.status, 0) + 1
        return ", ".join(f"{status} {n}/{len(self.runs)}" for status, n in sorted(counts.items()))


# --- running -----------------------------------------------------------------------------------

def run_specs(rows: list[PaperRow], modes: list[str], runs: dict[str, int], time_limit: float | None,
              vary_seed: bool) -> list:
    """One Lab run per row, mode and repetition: ``tamp solve --json`` in a fresh process (a fresh
    process is a fresh OMPL seed), timed whole by ``experiments.timed``."""
    from experiments.lab_experiment import RunSpec

    specs = []
    for row in rows:
        problem = ROOT / "pddl" / "robot" / f"{PROBLEM_FILES[row.problem]}.pddl"
        for mode in modes:
            for k in range(runs[mode]):
                seed = k + 1 if vary_seed else 1
                command = [sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(problem), "--json",
                           "--plan-file", "plan.txt",
                           "--backtracking", mode, "--option", f"seed={seed}",
                           "--resolution", f"can-move-pick={row.picks},can-move-place={row.places}"]
                if time_limit is not None:
                    command += ["--time-limit", f"{time_limit:g}"]
                specs.append(RunSpec(mode, f"{row.problem}-{row.picks}x{row.places}", f"seed{seed}", command,
                                     str(DOMAIN), str(problem), k + 1,
                                     properties=(("row", [row.problem, row.picks, row.places]), ("seed", seed)),
                                     planner="tamp"))
    return specs


def measure(rows: list[PaperRow], modes: list[str], runs: dict[str, int], time_limit: float | None,
            vary_seed: bool, lab_dir: Path | None = None) -> list[Measured]:
    """Every row in every mode, ``runs[mode]`` fresh processes each, as a Downward Lab experiment
    (in ``lab_dir``, else a temporary folder); a line per run ended goes to stderr."""
    import tempfile

    from experiments.lab_experiment import run_specs_here

    with tempfile.TemporaryDirectory(prefix="table1-") as folder:
        where = lab_dir or Path(folder)
        if (where / "lab").exists():
            raise SystemExit(f"table1: {where / 'lab'} exists; give another --lab-dir or remove it")
        # Lab's limit a little above tamp's own, so that tamp ends itself and reports what it did.
        properties = run_specs_here(run_specs(rows, modes, runs, time_limit, vary_seed), where,
                                    None if time_limit is None else time_limit + 30)
    measured = {(row.key, mode): Measured(row.problem, row.picks, row.places, mode) for row in rows for mode in modes}
    for props in sorted(properties, key=lambda props: props["repeat"]):
        key = (tuple(props["row"]), props["algorithm"])
        status = props.get("tamp_status") or ("timeout" if props.get("status") == "timeout" else "error")
        measured[key].runs.append(Run(props["seed"], props.get("exit_code", -1), status, props.get("geometry", {}),
                                      props.get("wall_time")))
    return [measured[(row.key, mode)] for row in rows for mode in modes]


# --- targets -------------------------------------------------------------------------------------

def time_verdict(row: PaperRow, informed: Measured | None) -> str:
    """Whole process (or, where paper / 5 is below the start-up, planning) <= min(paper / 5, 3 s)."""
    if informed is None or not informed.runs:
        return "-"
    paper_fifth = row.figures[0] / 5
    bound = TIME_BOUNDS.get(row.key, min(paper_fifth, TIME_CAP))
    startup = informed.median("startup")
    use_planning = startup is not None and paper_fifth < startup
    value = informed.median("planning_time" if use_planning else "wall_time")
    rule = f"planning; start-up {_seconds(startup)} s" if use_planning else "process"
    if value is None:
        return f"MISS no figure ({rule})"
    ok = informed.all_solved and value <= bound
    shown = (">" if informed.timed_out else "") + _seconds(value)
    return f"{'ok' if ok else 'MISS'} {shown} {'<=' if value <= bound else '>'} {_seconds(bound)} s ({rule})"


def calls_verdict(row: PaperRow, informed: Measured | None) -> str:
    """Informed checker calls <= the paper's #conf + #fail conf."""
    value = informed.median("calls") if informed is not None else None
    if informed is None or not informed.runs:
        return "-"
    bound = row.value("calls") or 0.0
    if value is None:
        return "MISS no figure"
    ok = informed.all_solved and value <= bound
    shown = (">" if informed.timed_out else "") + _number(value, "calls")
    return f"{'ok' if ok else 'MISS'} {shown} {'<=' if value <= bound else '>'} {_number(bound, 'calls')}"


def ratio_verdict(row: PaperRow, informed: Measured | None, chronological: Measured | None) -> str:
    """On P3 6x60 and P4 6x60: chronological calls / informed calls >= 20."""
    if row.key not in RATIO_ROWS:
        return ""
    if informed is None or not informed.runs or chronological is None or not chronological.runs:
        return "unchecked: needs both modes"
    slow, fast = chronological.median("calls"), informed.median("calls")
    if slow is None or not fast:
        return "MISS no figure"
    ratio = slow / fast
    # A timed-out chronological run made at least these calls, so the ratio is a lower bound.
    lower_bound = chronological.timed_out
    finished = all(run.status in ("solved", "timeout") for run in chronological.runs)
    ok = informed.all_solved and finished and ratio >= RATIO_TARGET
    shown = (">=" if lower_bound else "") + f"{ratio:.1f}"
    return f"{'ok' if ok else 'MISS'} {shown} {'>=' if ratio >= RATIO_TARGET else '<'} {RATIO_TARGET:g}"


# --- the table -----------------------------------------------------------------------------------

def _seconds(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.3f}" if value < 10 else f"{value:.1f}"


def _number(value: float | None, column: str) -> str:
    if value is None:
        return "-"
    if column in SECONDS:
        return _seconds(value)
    return f"{value:g}" if value != int(value) else f"{int(value)}"


def measured_line(row: PaperRow, mode: str, measured: Measured | None) -> list[str]:
    """The medians of one mode, or dashes when that mode was not run."""
    if measured is None or not measured.runs:
        return [mode, *["-"] * len(COLUMNS), "not run", "-", "-"]
    cells = [_number(measured.median(c), c) for c in COLUMNS]
    if measured.timed_out:
        cells[0] = ">" + cells[0]
    return [mode, *cells, measured.status, *(measured.spread(c) for c in SPREAD_COLUMNS)]


def table_rows(rows: list[PaperRow], results: list[Measured], modes: list[str]) -> list[list[str]]:
    """Per row: one line per mode (medians), the paper's line (averages), the informed mode's targets."""
    by_key = {(m.key, m.mode): m for m in results}
    lines = []
    for row in rows:
        informed, chronological = by_key.get((row.key, "informed")), by_key.get((row.key, "chronological"))
        targets = [time_verdict(row, informed), calls_verdict(row, informed),
                   ratio_verdict(row, informed, chronological)]
        for k, mode in enumerate(modes):
            label = [row.problem, f"{row.picks} x {row.places}"] if k == 0 else ["", ""]
            verdicts = targets if mode == "informed" else [""] * len(targets)
            lines.append([*label, *measured_line(row, mode, by_key.get((row.key, mode))), *verdicts])
        lines.append(["", "", "paper", *[_number(row.value(c), c) for c in COLUMNS], "avg of 10",
                      *([""] * len(SPREAD_COLUMNS)), *([""] * len(targets))])
    return lines


def render(lines: list[list[str]], markdown: bool) -> str:
    header = ["Problem", "Resol", "Source", *HEADERS, "Runs", *SPREAD_HEADERS, "Target time", "Target calls",
              "Chrono/informed"]
    if markdown:
        out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        out += ["| " + " | ".join(line) + " |" for line in lines]
        return "\n".join(out)
    widths = [max(len(r[i]) for r in [header, *lines]) for i in range(len(header))]
    numeric = range(3, 3 + len(HEADERS))

    def fmt(cells: list[str]) -> str:
        return "  ".join(c.rjust(w) if i in numeric else c.ljust(w)
                         for i, (c, w) in enumerate(zip(cells, widths))).rstrip()
    return "\n".join([fmt(header), fmt(["-" * w for w in widths]), *map(fmt, lines)])


# --- command line ----------------------------------------------------------------------------------

def load(path: Path) -> list[Measured]:
    """Runs saved with --save (files from before the modes existed read as informed runs)."""
    return [Measured(m["problem"], m["picks"], m["places"], m.get("mode", "informed"),
                     [Run(**r) for r in m["runs"]]) for m in json.loads(path.read_text())]


def parse_modes(text: str) -> list[str]:
    modes = [m.strip().lower() for m in text.split(",") if m.strip()]
    unknown = [m for m in modes if m not in MODES]
    if unknown or not modes:
        raise argparse.ArgumentTypeError(f"choose among {', '.join(MODES)} (got {text!r})")
    return list(dict.fromkeys(modes))


def positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--modes", type=parse_modes, default=list(MODES), metavar="MODE,...",
                        help="backtracking modes to run and print, passed as tamp solve --backtracking MODE "
                             "(default: informed,chronological)")
    parser.add_argument("--runs", type=positive, default=5, metavar="N",
                        help="fresh processes per row in the informed mode (default 5)")
    parser.add_argument("--chronological-runs", type=positive, default=1, metavar="N",
                        help="fresh processes per row in the chronological mode (default 1: it is deterministic "
                             "and slow, minutes on the largest rows)")
    parser.add_argument("--time-limit", type=float, default=600.0, metavar="SECONDS",
                        help="tamp solve --time-limit of each run (default 600); a run that hits it shows '>'")
    parser.add_argument("--problems", default="", metavar="P,...",
                        help="only the rows of these problems, e.g. P2,P5 (default: all of P1-P6); also filters "
                             "--load")
    parser.add_argument("--vary-seed", action="store_true",
                        help="run k uses seed k (tamp solve --option seed=k) instead of seed 1 for every run")
    parser.add_argument("--markdown", action="store_true", help="print a markdown table instead of aligned text")
    parser.add_argument("--save", type=Path, metavar="FILE",
                        help="also write the raw runs of every mode (statuses, geometry statistics, wall times) "
                             "as JSON")
    parser.add_argument("--lab-dir", type=Path, metavar="DIR",
                        help="keep the Downward Lab experiment in DIR/lab (and its properties in DIR/lab-eval)")
    parser.add_argument("--load", type=Path, metavar="FILE",
                        help="print the table from runs saved with --save, without running anything")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    wanted = {p.strip().upper() for p in args.problems.split(",") if p.strip()}
    unknown = wanted - set(PROBLEM_FILES)
    if unknown:
        print(f"table1: unknown problems {', '.join(sorted(unknown))} (choose among P1-P6)", file=sys.stderr)
        return 2
    rows = [row for row in PAPER if not wanted or row.problem in wanted]
    if args.load:
        results = load(args.load)
    else:
        runs = {"informed": args.runs, "chronological": args.chronological_runs}
        results = measure(rows, args.modes, runs, args.time_limit, args.vary_seed, args.lab_dir)
        if args.save:
            args.save.write_text(json.dumps([asdict(m) for m in results], indent=1))
    print(render(table_rows(rows, results, args.modes), args.markdown))
    return 0


if __name__ == "__main__":
    sys.exit(main())
