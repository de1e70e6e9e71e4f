"""``python -m experiments.task_first DOMAIN PROBLEM``: the task-first baseline the seed paper argues against.

1. A classical planner (Fast Downward lama-first, or pyperplan) plans the symbolic task,
   with every external precondition taken as true (``tamp.refinement.symbolic_task``).
2. That one plan is refined with the same attachments and geometric backtracking as
   ``tamp solve``, and no symbolic backtracking (``tamp.refinement.refine``).

It prints one JSON object: the outcome (refined, or failed and at which step), the
symbolic plan's length, the checker counters and the times.  Exit status: 0 refined (the
plan is written to ``--plan-file``), 1 the refinement failed, 3 the classical planner
found no symbolic plan, 4 the time limit, 2 bad input (or a classical planner that cannot
read the symbolic task: pyperplan reads no ``forall`` effects).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from experiments.parsers import UNSOLVABLE, last_line, run_status
from experiments.planners import COPIED_DOMAIN, COPIED_PROBLEM, plan_file_of, planner_command, read_plan_file

REFINED_EXIT, FAILED_EXIT, INPUT_EXIT, NO_PLAN_EXIT, TIMEOUT_EXIT = 0, 1, 2, 3, 4
CLASSICAL = ("fd", "pyperplan")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.task_first", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("domain", type=Path)
    parser.add_argument("problem", type=Path)
    parser.add_argument("--classical", choices=CLASSICAL, default="fd", help="the symbolic planner (default: fd)")
    parser.add_argument("--scene", default=None, help="the geometric scene (default: the problem's own)")
    parser.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                        help="an option of the attachment packages, as for tamp solve")
    parser.add_argument("--time-limit", type=float, default=None, metavar="SECONDS")
    parser.add_argument("--plan-file", type=Path, default=None, help="write the refined plan here (IPC format)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    options = dict(option.split("=", 1) for option in args.option if "=" in option)
    if args.scene:
        options["scene"] = str(Path(args.scene).absolute())
    from tamp.refinement import FAILED, REFINED, refine, symbolic_task
    from tamp.sexpr import InputError

    try:
        domain_text, problem_text = symbolic_task(args.domain, args.problem, options)
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return INPUT_EXIT
    answer: dict = {"classical": args.classical}
    with tempfile.TemporaryDirectory(prefix="task-first-") as folder:
        work = Path(folder)
        # The names planner_command's plan files assume (pyperplan writes beside the problem).
        domain, problem = work / COPIED_DOMAIN, work / COPIED_PROBLEM
        domain.write_text(domain_text)
        problem.write_text(problem_text)
        plan_file = work / plan_file_of(args.classical)
        remaining = None if args.time_limit is None else max(0.1, args.time_limit - (time.perf_counter() - start))
        symbolic_start = time.perf_counter()
        try:
            done = subprocess.run(planner_command(args.classical, str(domain), str(problem), remaining or 0.0),
                                  cwd=work, capture_output=True, text=True, timeout=remaining)
        except subprocess.TimeoutExpired:
            answer.update(status="timeout", phase="symbolic planning")
            print(json.dumps(answer))
            return TIMEOUT_EXIT
        answer["symbolic_time"] = round(time.perf_counter() - symbolic_start, 4)
        if not plan_file.is_file():
            status, _ = run_status(args.classical, done.returncode, False, False, None, last_line(done.stderr),
                                   "no solution" in (done.stdout + done.stderr).lower())
            if status == UNSOLVABLE:
                answer.update(status="no-symbolic-plan")
                print(json.dumps(answer))
                return NO_PLAN_EXIT
            # The classical planner failed on the symbolic task (pyperplan reads no forall effects, say).
            answer.update(status="error", reason=f"{args.classical}: {last_line(done.stderr) or done.returncode}")
            print(json.dumps(answer))
            print(f"error: {answer['reason']}", file=sys.stderr)
            return INPUT_EXIT
        plan = read_plan_file(plan_file)
    answer["symbolic_plan_length"] = len(plan)
    remaining = None if args.time_limit is None else max(0.1, args.time_limit - (time.perf_counter() - start))
    outcome = refine(args.domain, args.problem, plan, options, time_limit=remaining)
    answer.update(status=outcome.status, refined_steps=outcome.steps, failed_step=outcome.failed_step,
                  failed_action=outcome.failed_action, reason=outcome.reason, geometry=outcome.geometry,
                  refinement_time=outcome.time, total_time=round(time.perf_counter() - start, 4))
    if outcome.status == REFINED and args.plan_file is not None:
        args.plan_file.write_text("".join("(" + " ".join(step) + ")\n" for step in plan) + f"; cost = {len(plan)}\n")
    print(json.dumps(answer))
    return {REFINED: REFINED_EXIT, FAILED: FAILED_EXIT}.get(outcome.status, TIMEOUT_EXIT)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
