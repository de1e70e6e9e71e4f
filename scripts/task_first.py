"""The task-first baseline beside the integrated planner, as a Markdown table (a Downward Lab experiment).

    python scripts/task_first.py [--rss2018 DIR] [--time-limit S] [--repeat K] [--out DIR]

Runs ``tamp solve`` (symbolic search with the attachments inside) and
``experiments.task_first`` (lama-first on the symbolic task, then that one plan refined
with the same attachments and geometric backtracking, no symbolic backtracking) on
demo1, demo2, P1-P6 and, with ``--rss2018``, the RA-L 2018 benchmark problems.  Each run
is a Lab run, as in ``tamp compare``; the benchmark's problem files are copied beside
our domain with a ``; scene:`` line naming their XML scene.  Needs the extra ``compare``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from experiments.lab_experiment import CompareConfig, run_locally  # noqa: E402
from experiments.reports import Findings  # noqa: E402
from experiments.suite import natural_key  # noqa: E402

# family folder -> (our domain, [(benchmark problem, its scene)]) relative to the benchmark's folder
RSS2018 = {
    "rss-hanoi": ("rss2018/hanoi/domain.pddl",
                  [(f"problem1/hanoi_pb_{n}.pddl", f"problem1/hanoi_xml/hanoi{n}.xml") for n in (3, 4)]),
    "rss-blocksworld": ("rss2018/blocksworld/domain.pddl",
                        [(f"problem2/blocksworld_pb_{x}.pddl", f"problem2/blocksworld_xml/blocksworld{x}.xml")
                         for x in "CDEFGH"]),
    "rss-clutter": ("rss2018/clutter/domain.pddl", [("problem3/clutter_pb7.pddl", "problem3/clutter.xml")]),
}


def assemble(bench: Path, rss2018: Path | None) -> None:
    """BENCH/robot (the paper's scenarios) and, given the benchmark, one folder per RA-L family."""
    (bench / "robot").symlink_to(ROOT / "pddl" / "robot", target_is_directory=True)
    if rss2018 is None:
        return
    for family, (domain, problems) in RSS2018.items():
        folder = bench / family
        folder.mkdir()
        (folder / "domain.pddl").write_text((ROOT / "pddl" / domain).read_text())
        for problem, scene in problems:
            source = rss2018 / problem
            (folder / source.name).write_text(f"; scene: {(rss2018 / scene).absolute()}\n" + source.read_text())


def table(findings: Findings) -> list[str]:
    by_key = {(r.domain, r.problem, r.planner): r for r in findings.records if r.run == 1}
    problems = sorted({(r.domain, r.problem) for r in findings.records},
                      key=lambda item: (natural_key(item[0]), natural_key(item[1])))
    summaries = {(s.domain, s.problem, s.planner): s for s in findings.summaries}
    lines = ["| problem | integrated (tamp solve) | time s | task-first | time s |", "|---|---|---|---|---|"]
    for domain, problem in problems:
        cells = [f"{domain}/{problem}"]
        for planner in ("tamp", "task-first"):
            record, summary = by_key.get((domain, problem, planner)), summaries.get((domain, problem, planner))
            if record is None or summary is None:
                cells += ["–", "–"]
                continue
            if summary.solved:
                outcome = f"{'refined' if planner == 'task-first' else 'solved'}, {record.plan_length} steps"
            else:
                outcome = record.status + (f": {record.note}" if record.note else "")
            cells += [outcome, f"{summary.time if summary.solved else record.wall_time:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rss2018", type=Path, default=None, help="the RA-L 2018 benchmark folder")
    parser.add_argument("--time-limit", type=float, default=120.0)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--out", type=Path, default=None, help="keep the experiment and reports here")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="task-first-table-") as folder:
        bench = Path(folder) / "bench"
        bench.mkdir()
        assemble(bench, args.rss2018.absolute() if args.rss2018 else None)
        out = args.out.absolute() if args.out else Path(folder) / "out"
        config = CompareConfig(bench_dir=str(bench), out_dir=str(out), time_limit=args.time_limit,
                               planners=["tamp", "task-first"], repeat=args.repeat)
        findings = run_locally(config)
    print("\n".join(table(findings)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
