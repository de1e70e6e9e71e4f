"""Lab parsers: what a run's files say, as properties (status, whole-process time, the plan's verdict).

The planner's wall-clock time and exit code come from ``experiments.timed`` around it
(launch to exit, the figure a user waits for); a run Lab killed at the limit has Lab's.
The plan is checked while parsing, in the parse step's process (never the planner's), by
unified-planning's own parser and simulator (``tamp.validation``), which reads each task
once for all of its plans.  The status folds the verdict in: a plan counts only if
unified-planning accepts it.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

from lab.parser import Parser

from experiments.planners import PLAN_FILE, PYPERPLAN_PLAN, parse_plan, plan_file_of
from experiments.timed import TIMING_FILE

SOLVED = "solved"
INVALID = "invalid"  # a plan was printed but unified-planning rejects it
UNSOLVABLE = "unsolvable"
TIMEOUT = "timeout"
FAILED = "failed"  # the planner gave up without a plan or a proof (task-first: its one plan did not refine)
ERROR = "error"

PLANNER_COMMAND = "planner"
# Lab sends every command's output to the run's run.log and run.err.
PLANNER_OUT = "run.log"
PLANNER_ERR = "run.err"
FINISHED = f"{PLANNER_COMMAND} exit code:"  # Lab's driver.log line once the planner has ended


def make_parser(validate: bool = True) -> Parser:
    """The experiment's parser; ``validate`` False leaves the plan unchecked (``plan_found`` only)."""
    parser = Parser()
    parser.add_pattern("wall_time", rf"{PLANNER_COMMAND} wall-clock time: ([\d.]+)s", file="driver.log",
                       type=float)
    parser.add_pattern("exit_code", rf"{PLANNER_COMMAND} exit code: (-?\d+)", file="driver.log", type=int)
    parser.add_function(_static, file="static-properties")
    parser.add_function(_limit, file="driver.log")
    parser.add_function(_timing, file=TIMING_FILE)
    for plan_file in (PLAN_FILE, PYPERPLAN_PLAN):
        parser.add_function(_plan_reader(plan_file, validate), file=plan_file)
    parser.add_function(_last_error_line, file=PLANNER_ERR)
    parser.add_function(_tamp_statistics, file=PLANNER_OUT)
    parser.add_function(_task_first_answer, file=PLANNER_OUT)
    parser.add_function(_says_no_solution, file=PLANNER_OUT)
    parser.add_function(_says_no_solution, file=PLANNER_ERR)
    parser.add_function(_status, file="driver.log")
    return parser


def _static(content: str, props) -> None:
    """The run's own properties (planner, task files): Lab merges them only when fetching."""
    for name, value in json.loads(content).items():
        props.setdefault(name, value)


def _limit(content: str, props) -> None:
    props["killed"] = f"{PLANNER_COMMAND} exceeded wall-clock time limit" in content \
        or f"{PLANNER_COMMAND} exceeded CPU time limit" in content


def _timing(content: str, props) -> None:
    if not content:  # Lab passes "" for a missing file: the run was killed before the wrapper wrote it
        return
    try:
        timing = json.loads(content)
    except json.JSONDecodeError:  # not expected (the file is written whole); a report must not stop here
        props.add_unexplained_error(f"{TIMING_FILE} is not JSON")
        return
    props["wall_time"] = timing["wall_time"]
    props["exit_code"] = timing["exit_code"]


def _plan_reader(plan_file: str, validate: bool):
    def read(content: str, props) -> None:
        # Lab runs parser functions in the run directory, with "" for a missing file.
        if plan_file_of(_planner(props)) != plan_file or not Path(plan_file).is_file():
            return
        plan = parse_plan(content)
        props["plan_found"] = True
        props["plan_length"] = len(plan)
        if validate:
            from tamp.sexpr import InputError
            from tamp.validation import validate_plan

            try:
                verdict = validate_plan(props["domain_file"], props["problem_file"], plan,
                                        observed_init(props["domain_file"], props["problem_file"]))
            except InputError as error:  # the task's files cannot be read: nothing is checked
                props["valid"], props["validation"] = False, str(error)
                return
            props["valid"] = verdict.valid
            props["validation"] = verdict.reason
            props["plan_cost"] = verdict.cost

    return read


@functools.lru_cache(maxsize=32)
def observed_init(domain_file: str, problem_file: str) -> "dict[str, frozenset[tuple[str, ...]]] | None":
    """The initial atoms of the domain's observed fluents as the problem's scene shows them, or
    None when it has none.  Planners with attachments start from these (the problem file may
    say otherwise, and they warn), so their plans are checked from there; read once per task."""
    from tamp.attachment import OBSERVER
    from tamp.modules import split_modules
    from tamp.sexpr import parse_file

    if not any(declaration.kind == OBSERVER for declaration in split_modules(parse_file(domain_file))[1]):
        return None
    from tamp.refinement import hybrid_setup

    return hybrid_setup(domain_file, problem_file, {})[2]


def last_line(text: str) -> str:
    """The last non-blank line of a program's output (at most 300 characters): its error, mostly."""
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:300] if lines else ""


def _last_error_line(content: str, props) -> None:
    if last_line(content):
        props["stderr_last_line"] = last_line(content)


def _says_no_solution(content: str, props) -> None:
    """pyperplan's word for a search space exhausted without a plan."""
    if "no solution" in content.lower():
        props["says_no_solution"] = True


def _planner(props) -> str:
    """Which program the run ran: ``planner``, else the algorithm's name (they differ when an
    experiment names its algorithms otherwise, as Table 1's backtracking modes)."""
    return props.get("planner") or props.get("algorithm", "")


def _tamp_statistics(content: str, props) -> None:
    """tamp's --json answer: its search figures (Lab reports can show them)."""
    if _planner(props) != "tamp" or not content.strip():
        return
    try:
        answer = json.loads(content)
    except json.JSONDecodeError:
        return
    statistics = answer.get("statistics", {})
    for name in ("expansions", "evaluations", "generations", "search_time", "total_time"):
        if statistics.get(name) is not None:
            props[f"tamp_{name}"] = statistics[name]
    props["tamp_status"] = answer.get("status")
    if answer.get("status") == "solved":
        props["tamp_plan_length"] = len(answer.get("plan", []))
    if "valid" in statistics:  # --validate's verdict
        props["tamp_valid"] = statistics["valid"]
    if statistics.get("packages"):  # the attachment packages' own figures (the robot's paths and trees)
        props["tamp_packages"] = statistics["packages"]
    geometry = statistics.get("geometry")
    if geometry:  # a domain with attachments: Table 1's counters, and the rest of them
        props["geometry"] = geometry
        for name in ("conf", "fail_conf", "conf_bt", "fail_conf_bt"):
            if name in geometry:
                props[name] = geometry[name]


def _task_first_answer(content: str, props) -> None:
    """experiments.task_first's JSON line: refined, or where the refinement failed."""
    if _planner(props) != "task-first" or not content.strip():
        return
    try:
        answer = json.loads(content.strip().splitlines()[-1])
    except json.JSONDecodeError:
        return
    for name in ("symbolic_plan_length", "failed_step", "failed_action", "reason"):
        if answer.get(name) not in (None, ""):
            props[f"task_first_{name}"] = answer[name]
    for name, value in answer.get("geometry", {}).items():
        props[name] = value


def _status(content: str, props) -> None:
    status, note = run_status(_planner(props), props.get("exit_code"), bool(props.get("killed")),
                              props.get("plan_found"), props.get("valid"), props.get("stderr_last_line", ""),
                              bool(props.get("says_no_solution")))
    if status == FAILED and props.get("task_first_failed_step"):
        note = f"its plan failed at step {props['task_first_failed_step']} {props.get('task_first_failed_action', '')}"
    props["status"] = status
    props["note"] = note
    props["coverage"] = int(status == SOLVED)
    if status in (ERROR, INVALID):  # a wrong plan is an error of the planner, as a crash is
        props.add_unexplained_error(f"{props.get('algorithm')} {'printed a plan that unified-planning rejects' if status == INVALID else 'ended in an error'}: {note}")


def run_status(planner: str, exit_code: int | None, killed: bool, plan_found: bool | None,
               valid: bool | None, last_line: str, says_no_solution: bool = False) -> tuple[str, str]:
    """A run's status and a note, from how its planner ended and what the validator said
    (``valid`` None: not checked, as in the progress lines)."""
    if killed:
        return TIMEOUT, "killed at the time limit"
    if plan_found and not (planner in ("tamp", "task-first") and exit_code != 0):
        if valid is None:
            return SOLVED, "not validated yet"
        return (SOLVED, "") if valid else (INVALID, "plan rejected by unified-planning")
    if exit_code is None:
        return ERROR, "the run did not finish (see driver.log)"
    if planner in ("tamp", "task-first") and exit_code in (3, 4):
        return (UNSOLVABLE if exit_code == 3 else TIMEOUT), ""
    if planner == "task-first" and exit_code == 1:
        return FAILED, "its plan did not refine"
    if planner == "fd":
        if exit_code in (10, 11, 12):
            return UNSOLVABLE, f"Fast Downward exit code {exit_code}"
        if exit_code in (21, 23, 24):
            return TIMEOUT, f"Fast Downward exit code {exit_code}"
    if planner == "pyperplan" and exit_code == 0 and says_no_solution:
        return UNSOLVABLE, ""
    return ERROR, last_line or f"exit code {exit_code}"
