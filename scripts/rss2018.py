"""Run the RA-L 2018 TAMP benchmark instances and print what the issue's targets ask for.

For every instance found in the benchmark folder (``--benchmarks DIR``, else the
environment variable ``TAMP_RSS2018``), laid out as distributed (``problem1/hanoi_pb_3.pddl``
with ``problem1/hanoi_xml/hanoi3.xml``, ...), it runs

    tamp solve pddl/rss2018/<family>/domain.pddl PROBLEM --scene XML --json --validate

``--runs`` times in fresh processes (default settings, ``--time-limit`` each) and, for the
first solved run, the robot program it wrote (``--program``) in a fresh process.  It prints
per instance: the statuses, the median whole-process wall time (measured here around the
subprocess: what a user waits for), the median planning time inside the process, the plan
length, unified-planning's verdict, the replay's collisions and goal verdict, and the
motion figures of the robot package (path queries, how many needed RRT-Connect, the largest
tree, failures at the node limit), beside the issue's time target for the family.  The
planner is deterministic for a seed, so a run that reached the time limit is not repeated.

    python scripts/rss2018.py --benchmarks ../shared/benchmarks/tamp-rss2018
    python scripts/rss2018.py --only hanoi3,C --runs 5 --json rss2018.json
"""

from __future__ import annotations

import argparse
import json
import os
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
TARGETS = {"hanoi3": 10.0, "hanoi4": 30.0, "blocksworld": 60.0, "clutter": 120.0}  # seconds, whole process


@dataclass(frozen=True)
class Instance:
    name: str  # hanoi3, C, ..., clutter7
    family: str  # hanoi, blocksworld, clutter
    problem: Path
    scene: Path

    @property
    def target(self) -> float:
        return TARGETS.get(self.name, TARGETS.get(self.family, 120.0))


@dataclass
class Outcome:
    instance: str
    statuses: list[str] = field(default_factory=list)
    wall: list[float] = field(default_factory=list)
    planning: list[float] = field(default_factory=list)
    plan_length: int | None = None
    valid: bool | None = None
    replay: str = "not run"
    motion: dict[str, Any] = field(default_factory=dict)


def instances(folder: Path) -> list[Instance]:
    """Every instance of the three shipped families that the folder holds."""
    found = []
    for problem in sorted((folder / "problem1").glob("hanoi_pb_*.pddl")):
        discs = problem.stem.rsplit("_", 1)[1]
        found.append(Instance(f"hanoi{discs}", "hanoi", problem, folder / "problem1" / "hanoi_xml" / f"hanoi{discs}.xml"))
    for problem in sorted((folder / "problem2").glob("blocksworld_pb_*.pddl")):
        letter = problem.stem.rsplit("_", 1)[1]
        found.append(Instance(letter, "blocksworld", problem,
                              folder / "problem2" / "blocksworld_xml" / f"blocksworld{letter}.xml"))
    for problem in sorted((folder / "problem3").glob("clutter_pb*.pddl")):
        number = re.sub(r"\D", "", problem.stem)
        found.append(Instance(f"clutter{number}", "clutter", problem, folder / "problem3" / "clutter.xml"))
    return [instance for instance in found if instance.scene.exists()]


def run_instance(instance: Instance, runs: int, time_limit: float, work: Path) -> Outcome:
    outcome = Outcome(instance.name)
    domain = ROOT / "pddl" / "rss2018" / instance.family / "domain.pddl"
    if not domain.exists():
        outcome.statuses.append("no domain")
        return outcome
    program = work / f"{instance.name}.py"
    for run in range(runs):
        command = [sys.executable, "-m", "cli.main", "solve", str(domain), str(instance.problem), "--scene",
                   str(instance.scene), "--json", "--time-limit", str(time_limit)]
        if run == 0:
            command += ["--validate", "--program", str(program)]
        started = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=time_limit + 120)
        outcome.wall.append(time.perf_counter() - started)
        try:
            result = json.loads(done.stdout)
        except json.JSONDecodeError:
            outcome.statuses.append(f"exit {done.returncode}")
            break
        outcome.statuses.append(result["status"])
        geometry = result["statistics"].get("geometry") or {}
        if geometry.get("planning_time") is not None:
            outcome.planning.append(float(geometry["planning_time"]))
        if run == 0:
            outcome.motion = (result["statistics"].get("packages") or {}).get("robot", {})
            if result["status"] == "solved":
                outcome.plan_length = len(result["plan"])
                outcome.valid = result["statistics"].get("valid")
                outcome.replay = replay(program)
        if result["status"] != "solved":
            break  # deterministic: the same run again would end the same way
    return outcome


def replay(program: Path) -> str:
    """The replay's collisions and goal lines, in a fresh process."""
    if not program.exists():
        return "no program written"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, str(program)], cwd=program.parent, env=env, capture_output=True,
                          text=True, timeout=1800)
    lines = [line for line in done.stdout.splitlines() if line.startswith(("collisions:", "goal:", "faults:"))]
    return "; ".join(lines) or f"exit {done.returncode}"


def row(instance: Instance, outcome: Outcome) -> str:
    wall = statistics.median(outcome.wall) if outcome.wall else None
    planning = statistics.median(outcome.planning) if outcome.planning else None
    solved = outcome.statuses.count("solved")
    shown = "-" if wall is None else (f"{wall:.1f}" if solved == len(outcome.statuses) else f">{wall:.0f}")
    verdict = "ok" if wall is not None and solved == len(outcome.statuses) and wall <= instance.target else "MISS"
    motion = outcome.motion
    paths = (f"{motion.get('path_queries', 0)} paths, {motion.get('rrt_queries', 0)} RRT, "
             f"max tree {motion.get('tree_nodes_max', 0)}, {motion.get('failed_node_limit', 0)} at limit") \
        if motion else "-"
    return (f"| {instance.family} {instance.name} | {solved}/{len(outcome.statuses)} | {shown} | "
            f"{'-' if planning is None else f'{planning:.1f}'} | {outcome.plan_length or '-'} | "
            f"{'-' if outcome.valid is None else ('yes' if outcome.valid else 'NO')} | {outcome.replay} | {paths} | "
            f"{verdict} (<= {instance.target:.0f} s) |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--benchmarks", type=Path, default=os.environ.get("TAMP_RSS2018"),
                        help="the tamp-rss2018 folder (default: $TAMP_RSS2018)")
    parser.add_argument("--runs", type=int, default=3, help="whole-process runs per instance (default 3)")
    parser.add_argument("--time-limit", type=float, default=120.0, help="seconds per run (default 120)")
    parser.add_argument("--only", default="", help="comma-separated instance names (hanoi3, C, clutter7, ...)")
    parser.add_argument("--json", type=Path, help="also write the outcomes here")
    args = parser.parse_args(argv)
    if args.benchmarks is None or not Path(args.benchmarks).is_dir():
        parser.error("give the benchmark folder with --benchmarks DIR or TAMP_RSS2018")
    chosen = {name for name in args.only.split(",") if name}
    selected = [i for i in instances(Path(args.benchmarks)) if not chosen or i.name in chosen]
    if not selected:
        parser.error("no instance found (or none of --only)")
    print(f"RA-L 2018 benchmarks, {args.runs} run(s) each, time limit {args.time_limit:g} s, "
          f"load average {os.getloadavg()[0]:.1f}")
    print("| instance | solved | wall s (median) | planning s | steps | valid | replay | motion | target |")
    print("|---|---|---|---|---|---|---|---|---|")
    outcomes = []
    with tempfile.TemporaryDirectory() as work:
        for instance in selected:
            outcome = run_instance(instance, args.runs, args.time_limit, Path(work))
            outcomes.append(outcome)
            print(row(instance, outcome), flush=True)
    if args.json:
        args.json.write_text(json.dumps([asdict(o) for o in outcomes], indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
