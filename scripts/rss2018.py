"""Run the RA-L 2018 TAMP benchmark instances and print what the issue's targets ask for.

For every instance found in the benchmark folder (``--benchmarks DIR``, else the
environment variable ``TAMP_RSS2018``), laid out as distributed (``problem1/hanoi_pb_3.pddl``
with ``problem1/hanoi_xml/hanoi3.xml``, ...), it runs

    tamp solve pddl/rss2018/<family>/domain.pddl PROBLEM --scene XML --json --validate

``--runs`` times in fresh processes (default settings, ``--time-limit`` each), each a run of
a Downward Lab experiment (``experiments.lab_experiment``; needs the extra ``compare``), and
for the first solved run, the robot program it wrote (``--program``) in a fresh process.
It prints per instance: the statuses; the median whole-process wall time (measured around
the process by ``experiments.timed``: what a user waits for), and its mean and range; the
median planning time inside the process; the plan length; unified-planning's verdict; the
replay's collisions and goal verdict; the motion figures of the robot package (path
queries, how many needed RRT-Connect, the largest tree, failures at the node limit); and
the issue's time target for the family.  With one seed the planner is deterministic, so
an instance whose first run did not solve is not run again; ``--vary-seed`` gives run k
the seed k.

    python scripts/rss2018.py --benchmarks ../shared/benchmarks/tamp-rss2018
    python scripts/rss2018.py --only hanoi3,C --runs 5 --json rss2018.json
    python scripts/rss2018.py --only hanoi3,hanoi4 --modes informed,chronological --runs 3 --vary-seed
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
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # experiments/ (needs the extra 'compare')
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
    mode: str = "informed"  # the geometric backtracking (tamp solve --backtracking MODE)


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


def run_specs(chosen: list[Instance], runs: range, time_limit: float, work: Path, vary_seed: bool,
              modes: list[str]) -> list:
    """The Lab runs of ``tamp solve`` on each instance, repetitions ``runs`` (1 is the first,
    which also validates and writes the robot program)."""
    from experiments.lab_experiment import RunSpec

    specs = []
    for instance in chosen:
        domain = ROOT / "pddl" / "rss2018" / instance.family / "domain.pddl"
        for mode in modes:
            for run in runs:
                command = [sys.executable, "-m", "cli.main", "solve", str(domain), str(instance.problem), "--scene",
                           str(instance.scene), "--json", "--plan-file", "plan.txt", "--time-limit",
                           f"{time_limit:g}", "--option", f"seed={run if vary_seed else 1}", "--backtracking", mode]
                if run == 1:
                    command += ["--validate", "--program", str(work / f"{instance.name}-{mode}.py")]
                specs.append(RunSpec(mode, instance.family, instance.name, command, str(domain),
                                     str(instance.problem), run, planner="tamp"))
    return specs


def run_lab(specs: list, folder: Path, time_limit: float) -> list[dict[str, Any]]:
    """The specs as one Downward Lab experiment in ``folder``; each run's properties.  Lab's
    limit is above tamp's own, so that tamp ends itself and says how far it got."""
    from experiments.lab_experiment import run_specs_here

    return run_specs_here(specs, folder, time_limit + 60)


def measure(chosen: list[Instance], runs: int, time_limit: float, work: Path, vary_seed: bool,
            modes: list[str] | None = None) -> list[Outcome]:
    """Every instance's first run in every mode, then the other runs of those that solved (with
    one seed the planner is deterministic: a run that reached the time limit would do so
    again), as two Downward Lab experiments; a line per run ended goes to stderr."""
    modes = modes or ["informed"]
    outcomes = {(instance.name, mode): Outcome(instance.name, mode=mode) for instance in chosen for mode in modes}
    known = [instance for instance in chosen if (ROOT / "pddl" / "rss2018" / instance.family / "domain.pddl").exists()]
    for instance in chosen:
        if instance not in known:
            for mode in modes:
                outcomes[instance.name, mode].statuses.append("no domain")
    first = run_lab(run_specs(known, range(1, 2), time_limit, work, vary_seed, modes), work / "first", time_limit)
    for props in first:
        outcome = outcomes[props["problem"], props["algorithm"]]
        _add_run(outcome, props)
        outcome.motion = props.get("tamp_packages", {}).get("robot", {})
        if props.get("tamp_status") == "solved":
            outcome.plan_length = props.get("tamp_plan_length")
            outcome.valid = props.get("tamp_valid")
            outcome.replay = replay(work / f"{props['problem']}-{props['algorithm']}.py")
    for mode in modes:
        again = [instance for instance in known if outcomes[instance.name, mode].statuses == ["solved"]]
        if runs > 1 and again:
            repeats = run_lab(run_specs(again, range(2, runs + 1), time_limit, work, vary_seed, [mode]),
                              work / f"again-{mode}", time_limit)
            for props in sorted(repeats, key=lambda props: props["repeat"]):
                _add_run(outcomes[props["problem"], mode], props)
    return [outcomes[instance.name, mode] for instance in chosen for mode in modes]


def _add_run(outcome: Outcome, props: dict[str, Any]) -> None:
    outcome.statuses.append(props.get("tamp_status") or props.get("status", "error"))
    if props.get("wall_time") is not None:
        outcome.wall.append(float(props["wall_time"]))
    planning = (props.get("geometry") or {}).get("planning_time")
    if planning is not None:
        outcome.planning.append(float(planning))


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
    spread = (f"{statistics.mean(outcome.wall):.1f} ({min(outcome.wall):.1f}-{max(outcome.wall):.1f})"
              if outcome.wall else "-")
    motion = outcome.motion
    paths = (f"{motion.get('path_queries', 0)} paths, {motion.get('rrt_queries', 0)} RRT, "
             f"max tree {motion.get('tree_nodes_max', 0)}, {motion.get('failed_node_limit', 0)} at limit") \
        if motion else "-"
    label = instance.name if outcome.mode == "informed" else f"{instance.name} ({outcome.mode})"
    return (f"| {instance.family} {label} | {solved}/{len(outcome.statuses)} | {shown} | "
            f"{'-' if planning is None else f'{planning:.1f}'} | {outcome.plan_length or '-'} | "
            f"{'-' if outcome.valid is None else ('yes' if outcome.valid else 'NO')} | {outcome.replay} | {paths} | "
            f"{spread} | {verdict} (<= {instance.target:.0f} s) |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--benchmarks", type=Path, default=os.environ.get("TAMP_RSS2018"),
                        help="the tamp-rss2018 folder (default: $TAMP_RSS2018)")
    parser.add_argument("--runs", type=int, default=3, help="whole-process runs per instance (default 3)")
    parser.add_argument("--time-limit", type=float, default=120.0, help="seconds per run (default 120)")
    parser.add_argument("--only", default="", help="comma-separated instance names (hanoi3, C, clutter7, ...)")
    parser.add_argument("--modes", default="informed", metavar="MODE,...",
                        help="geometric backtracking modes, side by side (tamp solve --backtracking MODE; "
                             "default: informed), e.g. informed,chronological")
    parser.add_argument("--vary-seed", action="store_true",
                        help="run k uses seed k (tamp solve --option seed=k) instead of seed 1 for every run")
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
    print("| instance | solved | wall s (median) | planning s | steps | valid | replay | motion | wall s mean (min-max) "
          "| target |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    modes = [mode.strip() for mode in args.modes.split(",") if mode.strip()]
    with tempfile.TemporaryDirectory() as work:
        outcomes = measure(selected, args.runs, args.time_limit, Path(work), args.vary_seed, modes)
    by_name = {instance.name: instance for instance in selected}
    for outcome in outcomes:
        print(row(by_name[outcome.instance], outcome), flush=True)
    if args.json:
        args.json.write_text(json.dumps([asdict(o) for o in outcomes], indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
