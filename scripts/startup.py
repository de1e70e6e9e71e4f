"""Whole-process start-up of ``tamp solve`` against pyperplan on small problems.

A user waits for the whole process, so each planner is run as a process of its own and
timed from launch to exit, with the command lines of ``tamp compare`` (``tamp solve --json
--plan-file --time-limit``; pyperplan's GBFS with hFF; this project's bytecode compiled
first, as ``tamp compare`` does), in a scratch folder that holds
copies of the files (pyperplan writes its plan beside the problem).  The two planners
alternate run by run on the same problem, so that the load of a shared machine falls on
both alike; the figure is the median of ``--runs`` runs per problem and planner, and the
ratio of the two medians.

    python scripts/startup.py                       # the shipped gripper and blocks examples
    python scripts/startup.py --benchmarks DIR      # the first problem of each DIR/<domain>

A problem counts as small, as in ``tamp compare``'s summary, when pyperplan solves it in
less than a second; the others are left out.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from experiments.planners import compile_own_bytecode, planner_command  # noqa: E402  (after the path: runs from a checkout)
from experiments.reports import SLOW_REFERENCE_SECONDS  # noqa: E402

TIME_LIMIT = 60.0
SHIPPED = [REPO / "pddl" / "classical" / "examples" / name for name in ("gripper", "blocks", "delivery")]


def first_problem(domain_dir: Path) -> Path | None:
    problems = sorted(path for path in domain_dir.glob("*.pddl") if path.name != "domain.pddl")
    return problems[0] if problems else None


def wall_time(command: list[str], folder: Path, timeout: float = TIME_LIMIT) -> float:
    """Seconds from launch to exit; ``inf`` past ``timeout``."""
    started = time.perf_counter()
    try:
        done = subprocess.run(command, cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return float("inf")
    elapsed = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} ended with exit {done.returncode}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--benchmarks", type=Path, default=None,
                        help="A folder of <domain>/domain.pddl: the first problem of each domain is run.")
    parser.add_argument("--runs", type=int, default=11, help="Runs per planner and problem (default 11).")
    args = parser.parse_args()
    if shutil.which("pyperplan") is None:
        raise SystemExit("needs pyperplan: pip install '.[compare]'")
    compile_own_bytecode()  # as an installed wheel has it (see experiments.planners)
    folders = sorted(p for p in args.benchmarks.iterdir() if (p / "domain.pddl").is_file()) if args.benchmarks \
        else SHIPPED
    print(f"{'problem':<32} {'tamp s':>8} {'pyperplan s':>12} {'ratio':>6}   (medians of {args.runs} runs each)")
    ratios = []
    for folder in folders:
        problem = first_problem(folder)
        if problem is None:
            continue
        with tempfile.TemporaryDirectory(prefix="tamp-startup-") as scratch:
            work = Path(scratch)
            shutil.copy(folder / "domain.pddl", work / "domain.pddl")
            shutil.copy(problem, work / "problem.pddl")
            if wall_time(planner_command("pyperplan", "domain.pddl", "problem.pddl", TIME_LIMIT), work,
                         timeout=2 * SLOW_REFERENCE_SECONDS) > SLOW_REFERENCE_SECONDS:
                print(f"{folder.name + '/' + problem.name:<32} (not small: pyperplan takes more than "
                      f"{SLOW_REFERENCE_SECONDS:g} s)")
                continue
            ours, theirs = [], []
            for _ in range(args.runs):
                ours.append(wall_time(planner_command("tamp", "domain.pddl", "problem.pddl", TIME_LIMIT), work))
                theirs.append(wall_time(planner_command("pyperplan", "domain.pddl", "problem.pddl", TIME_LIMIT),
                                        work))
        a, b = statistics.median(ours), statistics.median(theirs)
        ratios.append(a / b)
        print(f"{folder.name + '/' + problem.name:<32} {a:>8.3f} {b:>12.3f} {a / b:>6.2f}")
    if ratios:
        print(f"median ratio tamp/pyperplan: {statistics.median(ratios):.2f} over {len(ratios)} problem(s)")
    sys.exit(0)


if __name__ == "__main__":
    main()
