"""What preferred operators bring: expansions and search time of eager and lazy greedy
search with hFF, with its preferred operators (hff) and without (hff-nopref), on every
problem of a benchmark set (the IPC dev set: --benchmarks DIR).

    python scripts/preferred_operators.py --benchmarks ../shared/benchmarks/classical/dev [--per-domain 3]

Expansions are deterministic; the seconds are the planner's own search timer, in this
process (not whole-process times), and so only comparable within one run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tamp.planner import solve  # noqa: E402

CONFIGURATIONS = [("gbfs", "hff"), ("gbfs", "hff-nopref"), ("lazy-gbfs", "hff"), ("lazy-gbfs", "hff-nopref")]


def problems(folder: Path, per_domain: int) -> list[tuple[str, Path, Path]]:
    found = []
    for domain_file in sorted(folder.glob("*/domain.pddl")):
        tasks = sorted(p for p in domain_file.parent.glob("*.pddl") if p.name != "domain.pddl")
        found.extend((domain_file.parent.name, domain_file, task) for task in tasks[:per_domain])
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--benchmarks", type=Path, default=os.environ.get("TAMP_BENCHMARKS"),
                        help="the benchmark folder, one subfolder per domain (default: $TAMP_BENCHMARKS)")
    parser.add_argument("--per-domain", type=int, default=3, help="problems per domain, first by name (default 3)")
    parser.add_argument("--time-limit", type=float, default=30.0, help="seconds per run (default 30)")
    arguments = parser.parse_args()
    if arguments.benchmarks is None or not Path(arguments.benchmarks).is_dir():
        parser.error("give the benchmark folder: --benchmarks DIR (or set TAMP_BENCHMARKS)")
    rows: dict[str, dict[tuple[str, str], list[tuple[str, int, float]]]] = {}
    for domain, domain_file, problem_file in problems(Path(arguments.benchmarks), arguments.per_domain):
        for search, heuristic in CONFIGURATIONS:
            result = solve(domain_file, problem_file, search=search, heuristic=heuristic,
                           time_limit=arguments.time_limit)
            figures = (result.status, result.statistics["expansions"], result.statistics["search_time"] or 0.0)
            rows.setdefault(domain, {}).setdefault((search, heuristic), []).append(figures)
            print(f"{domain}/{problem_file.stem} {search} {heuristic}: {figures[0]}, {figures[1]} expanded, "
                  f"{figures[2]:.2f} s", file=sys.stderr)
    header = " | ".join(f"{search} {heuristic}" for search, heuristic in CONFIGURATIONS)
    print(f"| domain | {header} |")
    print("|---|" + "---|" * len(CONFIGURATIONS))
    for domain, by_configuration in rows.items():
        cells = []
        for configuration in CONFIGURATIONS:
            runs = by_configuration[configuration]
            solved = [run for run in runs if run[0] == "solved"]
            median = statistics.median(run[1] for run in solved) if solved else "-"
            cells.append(f"{len(solved)}/{len(runs)} solved, median {median} expanded, "
                         f"{sum(run[2] for run in runs):.1f} s")
        print(f"| {domain} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
