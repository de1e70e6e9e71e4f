"""``python -m experiments.validate DOMAIN PROBLEM PLAN``: a run's plan checked in a process of its own.

The verdict goes to ``validation.json`` in the current directory, where the Lab parser
reads it.  The check is unified-planning's (``tamp.validation``): its own parser and
simulator, not the grounding that produced the plan.  No plan file: nothing to check.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from experiments.planners import read_plan_file

VERDICT_FILE = "validation.json"


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print("usage: python -m experiments.validate DOMAIN PROBLEM PLAN", file=sys.stderr)
        return 2
    domain, problem, plan_file = (Path(arg) for arg in argv)
    if not plan_file.is_file():
        verdict = {"plan_found": False}
    else:
        from tamp.validation import validate_plan

        plan = read_plan_file(plan_file)
        checked = validate_plan(domain, problem, plan)
        verdict = {"plan_found": True, "plan_length": len(plan), "valid": checked.valid,
                   "validation": checked.reason, "plan_cost": checked.cost}
    Path(VERDICT_FILE).write_text(json.dumps(verdict) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
