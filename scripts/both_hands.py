"""Measure what declaring both hands costs: the tray problems solved with one hand and with two.

The shipped P2, P3 and P4 (``pddl/robot/p2_tray2.pddl``, ``p3_tray3.pddl``,
``p4_tray4.pddl``) declare only ``right - hand`` and ``(empty right)``, although their scenes
have both arms.  A second hand gives the symbolic search more actions (a pick, place and
move-hand-away with either hand) and the geometric checkers more calls, so a user who simply
declares both hands pays for it; this script measures how much.

For every problem it writes into a temporary directory a variant declaring ``left right -
hand`` and ``(empty left) (empty right)``, with a first line ``; scene: NAME.toml`` so that
the robot package (``attachments/robot/package.py``, ``scene_path``) finds the same scene
although the file no longer sits beside the shipped ones.  A problem file that already has
a ``; scene:`` line keeps it; when that line names a scene beside the original file, the
variant names it by its absolute path (or, if that path has a space, the run gets
``--scene PATH``), since the variant lives elsewhere.  The variant drops the original's
comments: it is only read by the planner.

It then runs ``tamp solve pddl/robot/domain.pddl FILE --json --backtracking MODE`` on both
files (one hand = the file as given, two hands = the variant) ``--runs`` times each in fresh
processes at the package's default resolution (6 x 60), alternating the two so that the
load of a shared machine falls on both alike.  It prints per problem and variant: the
statuses, the plan length, the median whole-process wall time (measured here around the
subprocess: Python start-up, parsing, grounding, building the PyBullet/FCL/OMPL world and
planning -- what a user waits for), the median ``planning_time`` (after the world was
built), the median checker calls (``conf + fail_conf``), and on the two-hands line the
ratios two hands / one hand of the whole-process medians and of the planning-time medians.
The verdict is "ok" when the whole-process ratio is <= 2 and both variants solved every run,
else "MISS".  The planner is deterministic for a seed, so a run that times out is not
repeated and its time is shown with ">".

    python scripts/both_hands.py
    python scripts/both_hands.py --problems P2 --runs 1
    python scripts/both_hands.py --problem-file my_problem.pddl --json both_hands.json
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DOMAIN = ROOT / "pddl" / "robot" / "domain.pddl"
SHIPPED = {"P2": "p2_tray2", "P3": "p3_tray3", "P4": "p4_tray4"}
DEFAULT_PROBLEMS = "P2,P3,P4"
# The line attachments/robot/package.py reads to find a problem's scene.
SCENE_LINE = re.compile(r"^\s*;+\s*scene\s*:\s*(\S+)\s*$", re.IGNORECASE | re.MULTILINE)
HANDS = ("left", "right")  # the arms of the shipped scenes
RATIO_TARGET = 2.0


class VariantError(Exception):
    """A problem file whose two-hand variant cannot be written (not a one-hand robot problem)."""


# --- the two-hand variant ----------------------------------------------------------------------

def _without_comments(text: str) -> str:
    """PDDL code only: a ';' starts a comment to the end of its line (PDDL has no strings)."""
    return "\n".join(line.split(";", 1)[0].rstrip() for line in text.splitlines())


def typed_names(block: str, kind: str) -> list[str]:
    """The names a PDDL typed list (``a b - t c - u``) gives the type ``kind``."""
    tokens, names, pending = block.split(), [], []
    k = 0
    while k < len(tokens):
        if tokens[k] == "-" and k + 1 < len(tokens):
            if tokens[k + 1].lower() == kind:
                names += pending
            pending, k = [], k + 2
        else:
            pending.append(tokens[k].lower())
            k += 1
    return names


def scene_line(text: str, source: Path) -> tuple[str, Path | None]:
    """The variant's first line, and a ``--scene`` path when the line alone cannot name the scene.

    Without a ``; scene:`` line the package takes the shipped scene named like the problem,
    so the variant names it.  A line naming a shipped scene works from anywhere and is kept;
    one naming a file beside the original is made absolute, because the variant is elsewhere.
    """
    found = SCENE_LINE.search(text)
    if found is None:
        return f"; scene: {source.stem}.toml", None
    name = found.group(1)
    local = source.parent / name
    if not local.is_file():
        return f"; scene: {name}", None
    path = local.resolve()
    if re.search(r"\s", str(path)):  # the package's pattern takes no spaces: pass the file itself
        return f"; scene: {name}", path
    return f"; scene: {path}", None


def two_hand_variant(text: str, source: Path) -> tuple[str, Path | None]:
    """The problem with both hands declared and empty (and a ``--scene`` path if needed)."""
    code = _without_comments(text)
    objects = re.search(r"\(\s*:objects\b([^()]*)\)", code, re.IGNORECASE)
    if objects is None:
        raise VariantError(f"{source}: no (:objects ...) section")
    hands = typed_names(objects.group(1), "hand")
    if len(hands) != 1:
        raise VariantError(f"{source}: declares the hands {', '.join(hands) or '(none)'}; "
                           f"this script compares a one-hand problem with its two-hand variant")
    hand = hands[0]
    if hand not in HANDS:
        raise VariantError(f"{source}: its hand '{hand}' is not one of {', '.join(HANDS)}, the scenes' arms, "
                           f"so the other hand's name is unknown")
    both = list(HANDS)
    declaration = re.compile(rf"(?<![\w-]){re.escape(hand)}\s+-\s+hand(?![\w-])", re.IGNORECASE)
    block = declaration.sub(f"{' '.join(both)} - hand", objects.group(1), count=1)
    code = code[:objects.start(1)] + block + code[objects.end(1):]
    empties = " ".join(f"(empty {h})" for h in both)
    empty = re.compile(rf"\(\s*empty\s+{re.escape(hand)}\s*\)", re.IGNORECASE)
    if empty.search(code):
        code = empty.sub(empties, code, count=1)
    else:  # the one hand is not declared empty: add only the new hand's fact, and let the planner judge
        added = " ".join(f"(empty {h})" for h in both if h != hand)
        code, n = re.subn(r"\(\s*:init\b", lambda m: f"{m.group(0)} {added}", code, count=1, flags=re.IGNORECASE)
        if n == 0:
            raise VariantError(f"{source}: no (:init ...) section")
    first, scene = scene_line(text, source)
    note = f"; Both hands: variant of {source.name} written by scripts/both_hands.py."
    return "\n".join([first, note, code.strip(), ""]), scene


# --- running -----------------------------------------------------------------------------------

@dataclass
class Run:
    """One ``tamp solve --json`` process."""

    status: str
    exit_code: int
    wall_time: float  # whole process, measured here
    planning_time: float | None
    calls: int | None  # conf + fail_conf
    plan_length: int | None
    message: str = ""


@dataclass
class Variant:
    """The runs of one problem file (one hand or two)."""

    hands: int
    file: str
    scene: str | None = None  # passed as --scene
    runs: list[Run] = field(default_factory=list)

    def median(self, column: str) -> float | None:
        numbers = [getattr(run, column) for run in self.runs if getattr(run, column) is not None]
        return statistics.median(numbers) if numbers else None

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


@dataclass
class Comparison:
    name: str
    one: Variant
    two: Variant

    def ratio(self, column: str) -> float | None:
        one, two = self.one.median(column), self.two.median(column)
        return None if one is None or two is None or one <= 0 else two / one

    @property
    def verdict(self) -> str:
        ratio = self.ratio("wall_time")
        if ratio is None:
            return "MISS no figure"
        ok = ratio <= RATIO_TARGET and self.one.all_solved and self.two.all_solved
        unsolved = "" if self.one.all_solved and self.two.all_solved else " (not solved every run)"
        return f"{'ok' if ok else 'MISS'} {ratio:.2f} {'<=' if ratio <= RATIO_TARGET else '>'} " \
               f"{RATIO_TARGET:g}{unsolved}"


def run_once(problem: Path, scene: Path | None, backtracking: str, time_limit: float) -> Run:
    """One fresh process, timed whole (start-up and world building are part of what a user waits for)."""
    command = [sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(problem), "--json",
               "--backtracking", backtracking, "--time-limit", str(time_limit)]
    if scene is not None:
        command += ["--scene", str(scene)]
    start = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    wall_time = time.perf_counter() - start
    try:
        answer: dict[str, Any] = json.loads(done.stdout)
    except json.JSONDecodeError:
        return Run("error", done.returncode, wall_time, None, None, None, done.stderr.strip()[-500:])
    stats = answer.get("statistics", {})
    geometry = stats.get("geometry", {})
    conf, fail = geometry.get("conf"), geometry.get("fail_conf")
    plan = answer.get("plan")
    length = stats.get("plan_length", len(plan) if isinstance(plan, list) else None)
    return Run(answer["status"], done.returncode, wall_time, geometry.get("planning_time"),
               None if conf is None or fail is None else conf + fail,
               length if answer["status"] == "solved" else None)


def measure(comparison: Comparison, runs: int, backtracking: str, time_limit: float) -> Comparison:
    """Alternate one hand and two hands, so that a slow spell of a shared machine hits both alike."""
    for k in range(runs):
        for variant in (comparison.one, comparison.two):
            if variant.timed_out:
                continue  # deterministic: it would time out again
            scene = Path(variant.scene) if variant.scene else None
            run = run_once(Path(variant.file), scene, backtracking, time_limit)
            variant.runs.append(run)
            detail = run.message or f"process {_seconds(run.wall_time)} s, planning " \
                                    f"{_seconds(run.planning_time)} s, calls {_count(run.calls)}"
            print(f"{comparison.name} {variant.hands} hand{'s' if variant.hands > 1 else ''} run {k + 1}/{runs}: "
                  f"{run.status}, {detail}", file=sys.stderr, flush=True)
    return comparison


# --- the table -----------------------------------------------------------------------------------

HEADER = ["Problem", "Hands", "Status", "Plan length", "Time", "Time plan", "Checker calls",
          "Ratio time", "Ratio plan", "Verdict"]


def _seconds(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.3f}" if value < 10 else f"{value:.1f}"


def _count(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{int(value)}" if value == int(value) else f"{value:g}"


def _ratio(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def table_lines(comparisons: list[Comparison]) -> list[list[str]]:
    """Two lines per problem: one hand, two hands (with the ratios and the verdict)."""
    lines = []
    for comparison in comparisons:
        for variant in (comparison.one, comparison.two):
            late = ">" if variant.timed_out else ""
            cells = [comparison.name if variant.hands == 1 else "", str(variant.hands), variant.status or "not run",
                     _count(variant.median("plan_length")), late + _seconds(variant.median("wall_time")),
                     late + _seconds(variant.median("planning_time")), late + _count(variant.median("calls"))]
            if variant.hands == 1:
                cells += ["", "", ""]
            else:
                cells += [_ratio(comparison.ratio("wall_time")), _ratio(comparison.ratio("planning_time")),
                          comparison.verdict]
            lines.append(cells)
    return lines


def render(lines: list[list[str]]) -> str:
    widths = [max(len(row[i]) for row in [HEADER, *lines]) for i in range(len(HEADER))]
    numeric = range(3, 9)

    def fmt(cells: list[str]) -> str:
        return "  ".join(c.rjust(w) if i in numeric else c.ljust(w)
                         for i, (c, w) in enumerate(zip(cells, widths))).rstrip()
    return "\n".join([fmt(HEADER), fmt(["-" * w for w in widths]), *map(fmt, lines)])


def figures(comparisons: list[Comparison], args: argparse.Namespace) -> dict[str, Any]:
    """What --json writes: the settings, every run, the medians, the ratios and the verdicts."""
    def medians(variant: Variant) -> dict[str, float | None]:
        return {c: variant.median(c) for c in ("wall_time", "planning_time", "calls", "plan_length")}
    return {"backtracking": args.backtracking, "runs": args.runs, "time_limit": args.time_limit,
            "ratio_target": RATIO_TARGET,
            "problems": [{"name": c.name, "one_hand": {**asdict(c.one), "medians": medians(c.one)},
                          "two_hands": {**asdict(c.two), "medians": medians(c.two)},
                          "ratio_wall_time": c.ratio("wall_time"), "ratio_planning_time": c.ratio("planning_time"),
                          "verdict": c.verdict} for c in comparisons]}


# --- command line ----------------------------------------------------------------------------------

def positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--problems", default=None, metavar="P,...",
                        help=f"shipped problems to compare, among {', '.join(SHIPPED)} (default: {DEFAULT_PROBLEMS}, "
                             f"or none when --problem-file is given)")
    parser.add_argument("--problem-file", type=Path, action="append", default=[], metavar="FILE.pddl",
                        help="also compare this one-hand problem of the robot domain with its two-hand variant "
                             "(repeatable)")
    parser.add_argument("--runs", type=positive, default=3, metavar="N",
                        help="fresh processes per problem and variant (default 3)")
    parser.add_argument("--time-limit", type=float, default=300.0, metavar="SECONDS",
                        help="tamp solve --time-limit of each run (default 300)")
    parser.add_argument("--backtracking", default="informed", choices=["informed", "chronological", "off"],
                        help="tamp solve --backtracking of every run (default informed)")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="also write the runs, medians, ratios and verdicts as JSON to FILE")
    return parser


def problem_files(args: argparse.Namespace) -> list[tuple[str, Path]] | str:
    """(name, file) pairs to compare, or an error message."""
    text = args.problems if args.problems is not None else ("" if args.problem_file else DEFAULT_PROBLEMS)
    wanted = [p.strip().upper() for p in text.split(",") if p.strip()]
    unknown = [p for p in wanted if p not in SHIPPED]
    if unknown:
        return f"unknown problems {', '.join(unknown)} (choose among {', '.join(SHIPPED)})"
    chosen = [(p, ROOT / "pddl" / "robot" / f"{SHIPPED[p]}.pddl") for p in dict.fromkeys(wanted)]
    for path in args.problem_file:
        if not path.is_file():
            return f"--problem-file {path}: no such file"
        chosen.append((path.stem, path.resolve()))
    return chosen or "nothing to compare: give --problems or --problem-file"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    chosen = problem_files(args)
    if isinstance(chosen, str):
        print(f"both_hands: {chosen}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="both_hands_") as folder:
        pairs = []
        for k, (name, path) in enumerate(chosen):
            try:
                text, scene = two_hand_variant(path.read_text(encoding="utf-8"), path)
            except VariantError as error:
                print(f"both_hands: {error}", file=sys.stderr)
                return 2
            variant = Path(folder) / str(k) / path.name  # same name: the problem's stem stays its own
            variant.parent.mkdir()
            variant.write_text(text, encoding="utf-8")
            pairs.append((name, Variant(1, str(path), str(scene) if scene else None),
                          Variant(2, str(variant), str(scene) if scene else None)))
        comparisons = [measure(Comparison(name, one, two), args.runs, args.backtracking, args.time_limit)
                       for name, one, two in pairs]
    print(render(table_lines(comparisons)))
    if args.json:
        args.json.write_text(json.dumps(figures(comparisons, args), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
