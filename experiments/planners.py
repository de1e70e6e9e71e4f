"""The planners a comparison runs, as the commands a user would type.

Each run happens in a Lab run directory of its own and names the task's files by absolute
path, so that a problem's relative references (a ``; scene:`` line) still resolve.
pyperplan writes its plan beside the problem, so it gets copies in the run directory
instead (``COPIES_TASK``).  Every planner leaves its plan in the run directory
(``plan_file_of``).
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Sequence
from pathlib import Path

PLANNERS = ("tamp", "fd", "pyperplan", "task-first")
PLANNER_TITLES = {"tamp": "tamp", "fd": "Fast Downward lama-first", "pyperplan": "pyperplan GBFS hFF",
                  "task-first": "task-first (lama-first, then refined)"}
COPIES_TASK = {"pyperplan"}  # planners that get the task's files copied into the run directory
COPIED_DOMAIN, COPIED_PROBLEM = "domain.pddl", "problem.pddl"
PLAN_FILE = "plan.txt"
PYPERPLAN_PLAN = COPIED_PROBLEM + ".soln"


# The packages of this project that the planner processes import.
OWN_PACKAGES = ("tamp", "cli", "attachments", "experiments")


def compile_own_bytecode() -> None:
    """Byte-compile this project's packages before their processes are timed.

    An installed wheel has its bytecode from the installation, as pyperplan and Fast
    Downward's driver have.  An editable checkout gets it on first import, except under
    PYTHONDONTWRITEBYTECODE=1, where every process would compile the modules again (about
    60 ms on a small problem) and the comparison would time the compiler.  A folder that
    cannot be written is left as it is.
    """
    import compileall

    for name in OWN_PACKAGES:
        spec = importlib.util.find_spec(name)
        for folder in (spec.submodule_search_locations or []) if spec is not None else []:
            compileall.compile_dir(folder, quiet=2)


def console_script(name: str) -> Path | None:
    """The console script installed next to this Python, so the run is what a user types."""
    candidate = Path(sys.executable).parent / name
    return candidate if candidate.is_file() else None


def fast_downward_driver() -> Path:
    """The driver script bundled with up-fast-downward (it runs the bundled binaries)."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("up-fast-downward is not installed: pip install up-fast-downward")
    driver = Path(list(spec.submodule_search_locations)[0]) / "downward" / "fast-downward.py"
    if not driver.is_file():
        raise RuntimeError(f"the Fast Downward driver is missing: {driver}")
    return driver


def planner_command(planner: str, domain: str, problem: str, time_limit: float,
                    tamp_options: Sequence[str] = ()) -> list[str]:
    """The command line of one run on the files ``domain`` and ``problem`` (module docstring)."""
    if planner == "tamp":
        script = console_script("tamp")
        start = [str(script)] if script else [sys.executable, "-m", "cli.main"]
        return [*start, "solve", domain, problem, "--json", "--plan-file", PLAN_FILE,
                "--time-limit", f"{time_limit:g}", *tamp_options]
    if planner == "fd":
        return [sys.executable, str(fast_downward_driver()), "--alias", "lama-first", "--plan-file", PLAN_FILE,
                domain, problem]
    if planner == "task-first":  # attachment domains: experiments.task_first
        return [sys.executable, "-m", "experiments.task_first", domain, problem, "--plan-file", PLAN_FILE,
                "--time-limit", f"{time_limit:g}"]
    if planner == "pyperplan":
        script = console_script("pyperplan")
        start = [str(script)] if script else [sys.executable, "-m", "pyperplan"]
        return [*start, "-s", "gbf", "-H", "hff", domain, problem]
    raise ValueError(f"unknown planner '{planner}'; choose from {', '.join(PLANNERS)}")


def plan_file_of(planner: str) -> str:
    return PYPERPLAN_PLAN if planner == "pyperplan" else PLAN_FILE


def read_plan_file(path: Path) -> list[tuple[str, ...]]:
    return parse_plan(path.read_text())


def parse_plan(text: str) -> list[tuple[str, ...]]:
    """IPC plan text (``(action arg ...)`` per line, ';' comments) -> steps."""
    steps = []
    for line in text.splitlines():
        line = line.split(";", 1)[0].strip()
        if not line:
            continue
        words = line.strip("()").split()
        if words:
            steps.append(tuple(word.lower() for word in words))
    return steps
