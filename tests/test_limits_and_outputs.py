"""Limits and outputs through the real command line: --time-limit holds whatever the run does,
--memory-limit ends in a clean message, an output that cannot be written never costs the
plan, attachments cannot end the run, and --json is always strict JSON.

Most cases use the misbehaving package (``tests/data/attachments/misbehaving_pkg.py``, its
domain in ``tests/data/misbehaving/``): ``--option mode=MODE`` says where it misbehaves.
"""

from __future__ import annotations

import gc
import json
import math
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tamp.planner import json_text, to_jsonable

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
MISBEHAVING = DATA / "misbehaving"
DOMAIN = MISBEHAVING / "domain.pddl"
ONE = MISBEHAVING / "one.pddl"
DONE_ALREADY = MISBEHAVING / "done-already.pddl"
PACKAGE = DATA / "attachments" / "misbehaving_pkg.py"
BLOCKS = ROOT / "pddl" / "classical" / "examples" / "blocks"
TRAYS = ROOT / "pddl" / "trays"
ROBOT = ROOT / "pddl" / "robot"
HAS_DEV_FULL = Path("/dev/full").exists() and stat.S_ISCHR(os.stat("/dev/full").st_mode)


class Run:
    def __init__(self, done: subprocess.CompletedProcess, seconds: float) -> None:
        self.code, self.stdout, self.stderr, self.seconds = done.returncode, done.stdout, done.stderr, seconds

    def __repr__(self) -> str:
        return f"exit {self.code} after {self.seconds:.2f} s\nstdout:\n{self.stdout}\nstderr:\n{self.stderr}"


def tamp(*args: object, timeout: float = 120) -> Run:
    """``tamp solve ARGS`` in a fresh process; no traceback unless --debug was given."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)
    run = Run(done, time.perf_counter() - start)
    if "--debug" not in args:
        assert "Traceback" not in run.stdout + run.stderr, run
    return run


def misbehaving(mode: str, *args: object, problem: Path = ONE, timeout: float = 120) -> Run:
    return tamp(DOMAIN, problem, "--attachments", PACKAGE, "--option", f"mode={mode}", *args, timeout=timeout)


def error_lines(run: Run) -> list[str]:
    return [line for line in run.stderr.splitlines() if line.strip()]


def assert_one_error(run: Run, code: int, *keywords: str) -> str:
    """Exit ``code``, exactly one message on stderr, holding every keyword."""
    assert run.code == code, run
    lines = error_lines(run)
    assert len(lines) == 1, run
    for keyword in keywords:
        assert keyword in lines[0], (keyword, run)
    return lines[0]


def assert_plan_printed(run: Run, *steps: str) -> None:
    lines = run.stdout.splitlines()
    assert "Solution found." in lines, run
    for step in steps:
        assert step in lines, run


def strict_json(text: str) -> dict:
    """Parse as JSON proper: a bare NaN or Infinity is an error."""
    def refuse(constant: str) -> None:
        raise AssertionError(f"not JSON: {constant}")
    return json.loads(text, parse_constant=refuse)


def wide_problem(folder: Path, objects: int) -> tuple[Path, Path]:
    """A ternary action over ``objects`` objects: objects**3 ground actions (slow and big to ground)."""
    folder.mkdir(parents=True, exist_ok=True)
    domain, problem = folder / "domain.pddl", folder / "problem.pddl"
    domain.write_text("(define (domain wide) (:requirements :strips :typing) (:types obj)\n"
                      " (:predicates (at ?a - obj) (seen ?a ?b ?c - obj))\n"
                      " (:action visit :parameters (?a ?b ?c - obj) :precondition (at ?a)\n"
                      "  :effect (and (seen ?a ?b ?c) (at ?b) (not (at ?a)))))\n")
    names = " ".join(f"o{i}" for i in range(objects))
    problem.write_text(f"(define (problem wide) (:domain wide) (:objects {names} - obj) (:init (at o0))\n"
                       f" (:goal (seen o{objects - 1} o{objects - 2} o{objects - 3})))\n")
    return domain, problem


def grid_problem(folder: Path, side: int) -> tuple[Path, Path]:
    """Visit every cell of a side x side grid: quick to ground, hopeless for blind A*."""
    cells = [f"c{x}-{y}" for x in range(side) for y in range(side)]
    roads = [f"(road c{x}-{y} c{x + dx}-{y + dy})" for x in range(side) for y in range(side)
             for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)) if 0 <= x + dx < side and 0 <= y + dy < side]
    folder.mkdir(parents=True, exist_ok=True)
    domain, problem = folder / "domain.pddl", folder / "problem.pddl"
    domain.write_text("(define (domain grid) (:requirements :strips) (:predicates (at ?c) (road ?a ?b) (visited ?c))"
                      " (:action move :parameters (?a ?b) :precondition (and (at ?a) (road ?a ?b))"
                      " :effect (and (at ?b) (visited ?b) (not (at ?a)))))")
    problem.write_text(f"(define (problem grid) (:domain grid) (:objects {' '.join(cells)})"
                       f" (:init (at c0-0) (visited c0-0) {' '.join(roads)})"
                       f" (:goal (and {' '.join(f'(visited {cell})' for cell in cells)})))")
    return domain, problem


def test_the_misbehaving_package_behaves_by_default(tmp_path: Path) -> None:
    run = misbehaving("ok", "--plan-file", tmp_path / "plan.txt")
    assert run.code == 0, run
    assert_plan_printed(run, "(go a)")
    assert (tmp_path / "plan.txt").read_text().splitlines()[0] == "(go a)"


# --- 1. the time limit holds for the whole run ----------------------------------------------

LIMIT = 1.0  # counted from the process's start: room for a start-up slowed by a busy machine
# (mode, the phase named in the message): attachments that never return, in every phase
NEVER_RETURNS = [("sleep", "while searching"), ("spin", "while searching"),
                 ("init-sleep", "while building the initial geometric state")]


@pytest.mark.parametrize("mode, phase", NEVER_RETURNS, ids=[mode for mode, _ in NEVER_RETURNS])
def test_an_attachment_that_never_returns_meets_the_time_limit(mode: str, phase: str) -> None:
    run = misbehaving(mode, "--time-limit", LIMIT, timeout=30)
    assert run.code == 4, run
    assert run.seconds < LIMIT + 1.0, run
    lines = run.stdout.splitlines()
    assert lines[0] == f"Time limit reached before a plan was found ({phase}).", run
    assert any(line.startswith("Parse time: ") for line in lines), run  # the statistics so far
    assert lines[-1].startswith("Total time: "), run
    assert run.stderr == "", run


@pytest.mark.parametrize("mode", ["sleep", "init-sleep"])
def test_the_time_limit_under_json_prints_the_timeout_object(mode: str) -> None:
    run = misbehaving(mode, "--time-limit", LIMIT, "--json", timeout=30)
    assert run.code == 4, run
    assert run.seconds < LIMIT + 1.0, run
    report = strict_json(run.stdout)
    assert report["status"] == "timeout" and report["plan"] == [] and report["cost"] is None
    assert report["statistics"]["timeout_phase"] in ("search", "setup")
    assert report["statistics"]["parse_time"] is not None


def test_the_time_limit_with_quiet_prints_one_line() -> None:
    run = misbehaving("spin", "--time-limit", LIMIT, "--quiet", timeout=30)
    assert run.code == 4, run
    assert run.stdout == "Time limit reached before a plan was found (while searching).\n", run


def test_a_plan_found_in_time_is_printed_when_its_outputs_never_end(tmp_path: Path) -> None:
    plan_file = tmp_path / "plan.txt"
    run = misbehaving("output-sleep", "--time-limit", LIMIT, "--plan-file", plan_file, timeout=30)
    assert run.code == 4, run
    assert run.seconds < LIMIT + 1.0, run
    assert_plan_printed(run, "(go a)")
    assert "Time limit reached while writing the plan's outputs" in run.stdout, run
    assert "Plan length: 1 step(s)." in run.stdout, run
    message = assert_one_error(run, 4, f"--plan-file {plan_file}", "not written", "printed on stdout")
    assert message.startswith("error: ")
    assert not plan_file.exists()

    run = misbehaving("output-sleep", "--time-limit", LIMIT, "--json", timeout=30)
    report = strict_json(run.stdout)
    assert run.code == 4 and report["status"] == "timeout", run
    assert report["plan"] == ["(go a)"] and report["statistics"]["timeout_phase"] == "outputs"


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_a_plan_file_that_blocks_for_ever_meets_the_time_limit(tmp_path: Path) -> None:
    fifo = tmp_path / "plan.fifo"
    os.mkfifo(fifo)  # nobody reads it: opening it for writing never returns
    run = misbehaving("ok", "--time-limit", LIMIT, "--plan-file", fifo, "--quiet", timeout=30)
    assert run.code == 4 and run.seconds < LIMIT + 1.0, run
    assert run.stdout.splitlines() == ["Solution found.", "(go a)", "Time limit reached while writing the plan "
                                       "file (the plan above was found in time)."], run
    assert_one_error(run, 4, f"--plan-file {fifo}", "not written", "printed on stdout")


def test_grounding_that_outlasts_the_limit_is_stopped(tmp_path: Path) -> None:
    domain, problem = wide_problem(tmp_path / "wide", 60)  # some seconds to ground
    run = tamp(domain, problem, "--time-limit", 0.5, "--json", timeout=60)
    assert run.code == 4, run
    assert run.seconds < 1.5, run  # loading watches the clock itself, and the watchdog backs it up
    report = strict_json(run.stdout)
    assert report["status"] == "timeout" and report["statistics"]["timeout_phase"] == "loading"
    assert report["statistics"]["parse_time"] is None  # not finished: not made up

    run = tamp(domain, problem, "--time-limit", 0.5, timeout=60)
    assert run.code == 4 and run.seconds < 1.5, run
    assert run.stdout.startswith("Time limit reached before a plan was found (while parsing and grounding"), run
    assert "Parse time: -" in run.stdout and "Total time: " in run.stdout, run


def test_a_search_that_outlasts_the_limit_stops_itself_with_full_statistics(tmp_path: Path) -> None:
    domain, problem = grid_problem(tmp_path / "grid", 6)
    # The limit counts from the process's start: 2 s leave room for a start-up slowed by a busy machine.
    run = tamp(domain, problem, "--search", "astar", "--heuristic", "blind", "--time-limit", 2, "--json",
               timeout=60)
    assert run.code == 4 and run.seconds < 3.0, run
    report = strict_json(run.stdout)
    assert report["status"] == "timeout" and report["statistics"]["timeout_phase"] == "search"
    assert report["statistics"]["expansions"] > 0 and report["statistics"]["facts"] > 0  # the search's own stop

    plan_file = tmp_path / "plan.txt"
    run = tamp(domain, problem, "--search", "astar", "--heuristic", "blind", "--time-limit", 0.5,
               "--plan-file", plan_file, timeout=60)
    assert run.code == 4, run
    assert run.stdout.startswith("Time limit reached before a plan was found (while "), run  # searching, or
    # still loading if start-up was slow
    assert "Expanded " in run.stdout and not plan_file.exists()


@pytest.mark.parametrize("value", ["nan", "NaN", "inf", "-inf", "Infinity", "1e400", "-1", "-0.5", "abc", ""])
def test_a_time_limit_that_is_no_finite_number_of_seconds_is_a_usage_error(value: str) -> None:
    run = tamp(BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", f"--time-limit={value}")
    assert run.code == 2, run
    assert run.stdout == "", run
    assert "argument --time-limit:" in run.stderr and repr(value) in run.stderr.replace('"', "'"), run


def test_a_huge_time_limit_is_no_limit() -> None:
    run = tamp(BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", "--time-limit", "1e300", "--quiet")
    assert run.code == 0, run
    assert_plan_printed(run)


# --- 2. memory ---------------------------------------------------------------------------------

def test_an_attachment_beyond_the_memory_limit_ends_with_out_of_memory() -> None:
    run = misbehaving("allocate", "--memory-limit", 200, timeout=60)
    message = assert_one_error(run, 5, "out of memory (limit 200 MB", "while searching")
    assert message.startswith("error: "), run
    assert run.stdout == "", run

    run = misbehaving("allocate", "--memory-limit", 200, "--json", "--debug", timeout=60)
    assert run.code == 5, run
    assert "MemoryError" in run.stderr and "Traceback" in run.stderr, run  # --debug shows where
    assert run.stderr.splitlines()[-1].startswith("error: out of memory (limit 200 MB"), run


def test_grounding_beyond_the_memory_limit_ends_with_out_of_memory(tmp_path: Path) -> None:
    domain, problem = wide_problem(tmp_path / "wide", 45)  # about 180 MB to ground (2026-12)
    run = tamp(domain, problem, "--memory-limit", 80, timeout=120)
    assert_one_error(run, 5, "out of memory (limit 80 MB", "while parsing and grounding")
    assert run.stdout == "", run


def test_an_attachment_module_that_runs_out_of_memory_on_import_is_out_of_memory(tmp_path: Path) -> None:
    hog = tmp_path / "hog.py"
    hog.write_text("blocks = [bytes(1 << 20) for _ in range(2000)]\n")
    run = tamp(DOMAIN, ONE, "--attachments", hog, "--memory-limit", 200, timeout=60)
    assert_one_error(run, 5, "out of memory (limit 200 MB")


@pytest.mark.parametrize("value, expected", [("5", "already uses"), ("0", "argument --memory-limit: expected integer >= 1"),
                                             ("-3", "argument --memory-limit:"), ("lots", "is not a valid integer"),
                                             ("999999999999999", "too large")])
def test_a_memory_limit_that_cannot_be_met_is_an_input_error(value: str, expected: str) -> None:
    run = tamp(BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", "--memory-limit", value)
    assert run.code == 2, run
    assert run.stdout == "", run
    assert expected in run.stderr and "--memory-limit" in run.stderr, run


def test_a_generous_memory_limit_changes_nothing() -> None:
    run = misbehaving("ok", "--memory-limit", 4000)
    assert run.code == 0, run
    assert_plan_printed(run, "(go a)")


# --- 3. outputs that cannot be written: refused before the search, or the plan printed anyway ---

def bad_places(tmp_path: Path) -> dict[str, Path]:
    regular = tmp_path / "regular-file"
    regular.write_text("not a folder\n")
    (tmp_path / "folder").mkdir()
    return {"missing-folder": tmp_path / "no-such-folder" / "out", "under-a-file": regular / "out",
            "deep-under-a-file": regular / "a" / "b" / "out", "a-folder": tmp_path / "folder",
            "a-file": regular}


# (option, place, words of the message); places that an option accepts are left out
REFUSED = [
    ("--plan-file", "missing-folder", "does not exist"),
    ("--plan-file", "under-a-file", "is a file, not a folder"),
    ("--plan-file", "deep-under-a-file", "is a file, not a folder"),
    ("--plan-file", "a-folder", "is a folder"),
    ("--program", "under-a-file", "is a file, not a folder"),
    ("--program", "deep-under-a-file", "is a file, not a folder"),
    ("--program", "a-folder", "is a folder"),
    ("--render", "under-a-file", "is a file, not a folder"),
    ("--render", "deep-under-a-file", "is a file, not a folder"),
    ("--render", "a-file", "is a file"),
]


@pytest.mark.parametrize("option, place, words", REFUSED, ids=[f"{o}-{p}" for o, p, _ in REFUSED])
def test_an_output_that_cannot_be_written_is_refused_before_the_search(tmp_path: Path, option: str, place: str,
                                                                       words: str) -> None:
    path = bad_places(tmp_path)[place]
    # mode=exit: had the search run, the checker's sys.exit would be the message instead
    run = misbehaving("exit", option, path)
    assert run.code == 2, run
    assert run.stdout == "", run
    lines = error_lines(run)
    assert words in run.stderr and str(path) in run.stderr and option in run.stderr, run
    assert "sys.exit" not in run.stderr and len(lines) in (1, 3), run  # ours, or argparse's usage error


@pytest.mark.parametrize("option", ["--plan-file", "--program"])
def test_an_output_may_not_overwrite_an_input_file(option: str) -> None:
    run = misbehaving("exit", option, ONE)
    assert_one_error(run, 2, f"{option} {ONE}", "PROBLEM file", "overwritten")
    assert run.stdout == "", run


def test_two_outputs_in_one_place_are_refused(tmp_path: Path) -> None:
    run = misbehaving("exit", "--plan-file", tmp_path / "same", "--program", tmp_path / "same")
    assert_one_error(run, 2, "--plan-file", "--program", str(tmp_path / "same"), "the same place")


@pytest.mark.skipif(not HAS_DEV_FULL, reason="needs /dev/full")
def test_a_robot_program_into_a_device_is_refused_before_the_search() -> None:
    # Written atomically beside the target and renamed into place, a program would replace the
    # device itself (as root): refused, as is any path that is not a regular file.
    run = misbehaving("exit", "--program", "/dev/full")
    assert_one_error(run, 2, "--program /dev/full", "not a regular file")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_missing_folders_of_programs_and_pictures_are_created(tmp_path: Path) -> None:
    program, pictures = tmp_path / "new" / "deep" / "program.txt", tmp_path / "other" / "pictures"
    run = misbehaving("ok", "--program", program, "--render", pictures)
    assert run.code == 0, run
    assert_plan_printed(run, "(go a)")
    assert f"program: {program}" in run.stdout and f"pictures: {pictures}/" in run.stdout, run
    assert program.read_text() == "(go a)\n" and (pictures / "frames.txt").read_text() == "(go a)\n"


@pytest.mark.skipif(not HAS_DEV_FULL, reason="needs /dev/full")
@pytest.mark.parametrize("as_json", [False, True], ids=["text", "json"])
def test_a_plan_file_on_a_full_disk_still_prints_the_plan(as_json: bool) -> None:
    run = misbehaving("ok", "--plan-file", "/dev/full", *(["--json"] if as_json else []))
    assert_one_error(run, 2, "--plan-file /dev/full", "No space left on device", "printed on stdout")
    if as_json:
        report = strict_json(run.stdout)
        assert report["status"] == "solved" and report["plan"] == ["(go a)"]
        assert report["statistics"]["output_errors"] == [error_lines(run)[0].removeprefix("error: ")]
    else:
        assert_plan_printed(run, "(go a)")
        assert "Plan length: 1 step(s)." in run.stdout


@pytest.mark.parametrize("option", ["--program", "--render"])
def test_a_program_or_pictures_on_a_full_disk_still_print_the_plan(tmp_path: Path, option: str) -> None:
    target = tmp_path / ("program.txt" if option == "--program" else "pictures")
    plan_file = tmp_path / "plan.txt"
    run = misbehaving("disk-full", option, target, "--plan-file", plan_file)
    assert_one_error(run, 2, f"{option} {target}", "not written", "No space left on device",
                     "attachment package misbehaving")
    assert_plan_printed(run, "(go a)")
    assert plan_file.read_text().startswith("(go a)\n")  # the other outputs are still written


@pytest.mark.parametrize("mode, words", [("output-raise", "raised RuntimeError: the writer broke"),
                                         ("output-exit", "called sys.exit(0)")])
def test_a_plan_output_hook_that_fails_does_not_lose_the_plan(tmp_path: Path, mode: str, words: str) -> None:
    run = misbehaving(mode, "--program", tmp_path / "program.txt")
    assert_one_error(run, 2, f"--program {tmp_path / 'program.txt'}", "plan-output hook", "misbehaving", words)
    assert_plan_printed(run, "(go a)")


def test_an_empty_plan_is_written_as_an_empty_plan(tmp_path: Path) -> None:
    plan_file, program = tmp_path / "plan.txt", tmp_path / "program.txt"
    run = misbehaving("ok", "--plan-file", plan_file, "--program", program, problem=DONE_ALREADY)
    assert run.code == 0, run
    assert "Plan length: 0 step(s)." in run.stdout, run
    assert plan_file.read_text() == "; cost = 0 (unit cost)\n"
    assert program.read_text() == ""


def test_the_robot_package_refuses_a_program_under_a_regular_file(tmp_path: Path) -> None:
    regular = tmp_path / "regular-file"
    regular.write_text("")
    run = tamp(ROBOT / "domain.pddl", ROBOT / "demo1.pddl", "--program", regular / "plan.py")
    assert_one_error(run, 2, f"--program {regular / 'plan.py'}", "is a file, not a folder")
    assert run.stdout == "" and run.seconds < 10, run


# --- 4. --program and --render need a package that writes them --------------------------------

@pytest.mark.parametrize("option", ["--program", "--render"])
def test_program_and_render_without_a_writer_are_input_errors(tmp_path: Path, option: str) -> None:
    target = tmp_path / "out"
    run = tamp(TRAYS / "domain.pddl", TRAYS / "tight-2.pddl", option, target)
    assert_one_error(run, 2, f"{option} was given", "no attachment package of this domain (trays)",
                     "robot programs" if option == "--program" else "pictures")
    assert run.stdout == "" and not target.exists(), run

    run = tamp(BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", option, target)
    assert_one_error(run, 2, f"{option} was given", "no external predicates", "nothing writes")
    assert run.stdout == "" and not target.exists(), run


# --- 5. attachments cannot end the run ---------------------------------------------------------

SYS_EXIT = [
    ("exit", "condition checker misbehaving.can-go(a) called sys.exit(0)", "(checking (go a), cursor index 0)"),
    ("finish-exit", "finishing the witness of misbehaving.can-go(a) called sys.exit(0)", "(checking (go a)"),
    ("effect-exit", "effect applier misbehaving.is-gone(a) called sys.exit(0)", "(in action (go a))"),
    ("init-exit", "attachment package misbehaving could not build the initial geometric state",
     "initial-state builder called sys.exit(0)"),
]


@pytest.mark.parametrize("mode, who, call", SYS_EXIT, ids=[mode for mode, _, _ in SYS_EXIT])
@pytest.mark.parametrize("backtracking", ["informed", "chronological"])
def test_an_attachment_that_calls_sys_exit_is_an_attachment_failure(mode: str, who: str, call: str,
                                                                    backtracking: str) -> None:
    run = misbehaving(mode, "--backtracking", backtracking)
    message = assert_one_error(run, 2, who, call)
    assert message.startswith("error: ")
    assert run.stdout == "", run


def test_a_state_whose_entities_call_sys_exit_is_an_attachment_failure() -> None:
    run = misbehaving("entities-exit")  # informed backtracking reads entities() to keep the explanation
    assert_one_error(run, 2, "the geometric state's entities() (Quitter) called sys.exit(0)")
    assert run.stdout == "", run


def test_an_attachment_module_that_calls_sys_exit_on_import_is_an_input_error(tmp_path: Path) -> None:
    module = tmp_path / "quits.py"
    module.write_text("import sys\nsys.exit(0)\n")
    run = tamp(DOMAIN, ONE, "--attachments", module)
    assert_one_error(run, 2, "sys.exit(0) was called while parsing and grounding", "must not end the run")
    assert run.stdout == "", run


# --- 6. strict JSON ----------------------------------------------------------------------------

def test_non_finite_witnesses_are_strict_json() -> None:
    run = misbehaving("nan", "--json", "--trace")
    assert run.code == 0, run
    report = strict_json(run.stdout)
    assert report["steps"][0]["witness"] == {"x": "NaN", "path": [1.0, "-Infinity"]}
    run = misbehaving("inf", "--json")
    assert run.code == 0, run
    assert strict_json(run.stdout)["steps"][0]["witness"] == "Infinity"
    run = misbehaving("nan")  # and the text output is unchanged
    assert run.code == 0 and "(go a)" in run.stdout, run


def test_to_jsonable_converts_every_non_finite_float() -> None:
    import numpy

    value = {"a": math.nan, "b": (math.inf, -math.inf, 1.5), 3: numpy.array([numpy.nan, 2.0]),
             "c": numpy.float32("inf"), "d": numpy.int64(7), "e": True, "f": None}
    assert to_jsonable(value) == {"a": "NaN", "b": ["Infinity", "-Infinity", 1.5], "3": ["NaN", 2.0],
                                  "c": "Infinity", "d": 7, "e": True, "f": None}
    assert strict_json(json_text(value)) == to_jsonable(value)


def _exit_state_after(*args: object) -> str:
    """What an exit handler sees at the end of ``tamp solve ARGS`` run as a program: whether
    the collector was frozen (``cli.watchdog.end_process``), and the exit code."""
    code = ("import atexit, gc, sys\n"
            "atexit.register(lambda: print('frozen' if gc.get_freeze_count() else 'collected'))\n"
            f"sys.argv = ['tamp', 'solve', *{[str(arg) for arg in args]!r}]\n"
            "from cli.main import main\n"
            "main()\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    return f"{done.stdout.splitlines()[-1]} {done.returncode}"


def test_a_classical_run_leaves_the_last_garbage_collection_out_and_still_runs_exit_handlers() -> None:
    """Start-up (issue 10): the collector's pass at exit is a noticeable part of a small run;
    a classical run skips it (exit handlers still run, the exit code is kept), a run with
    attachments (code tamp does not own) keeps it, as does a call of ``main`` from Python."""
    assert _exit_state_after(BLOCKS / "domain.pddl", BLOCKS / "p01.pddl", "--quiet") == "frozen 0"
    assert _exit_state_after(DOMAIN, ONE, "--attachments", PACKAGE, "--option", "mode=ok", "--quiet") == "collected 0"
    from cli import watchdog

    assert not watchdog.hard_exit_allowed()  # here, in the test runner: end_process only exits
    frozen = gc.get_freeze_count()
    with pytest.raises(SystemExit) as ended:
        watchdog.end_process(3, collect_garbage=False)
    assert ended.value.code == 3 and gc.get_freeze_count() == frozen
