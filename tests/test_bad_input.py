"""Bad input gives one clear message naming file, line and column, exit code 2, no traceback.

Each case edits a small valid domain or problem (written out below) in one place and runs
``tamp solve`` in a subprocess, as a user would.  The expected position is found by
searching the edited text for the offending word, so a message pointing anywhere else
fails.  ``--debug`` must add the traceback the plain run hides.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from helpers import REPO

DOMAIN = """\
; A workshop: a robot walks between rooms and switches machines off.
(define (domain workshop)
  (:requirements :strips :typing :negative-preconditions)
  (:types room machine)
  (:constants depot - room)
  (:predicates (at ?r - room) (door ?a ?b - room) (in ?m - machine ?r - room)
               (running ?m - machine) (alarm))
  (:action walk
    :parameters (?a ?b - room)
    :precondition (and (at ?a) (door ?a ?b))
    :effect (and (not (at ?a)) (at ?b)))
  (:action switch-off
    :parameters (?m - machine ?r - room)
    :precondition (and (at ?r) (in ?m ?r) (running ?m) (not (alarm)))
    :effect (not (running ?m))))
"""

PROBLEM = """\
(define (problem workshop-1)
  (:domain workshop)
  (:objects hall lab - room  lathe - machine)
  (:init (at depot) (door depot hall) (door hall lab) (in lathe lab) (running lathe))
  (:goal (and (at lab) (not (running lathe)))))
"""


@dataclass
class Case:
    name: str
    file: str  # "domain" or "problem": the file that is edited and must be named
    old: str
    new: str
    fragments: list[str]  # must all appear in the message
    at: str  # the message must point at this text in the edited file (its first occurrence
    # after the text `after`), or at the file's top-level "(define" when "<top>"
    after: str = ""
    extra: list[str] = field(default_factory=list)  # further arguments to tamp solve


CASES = [
    Case("missing ')' in a precondition", "domain",
         "(running ?m) (not (alarm)))\n", "(running ?m) (not (alarm))\n",
         ["missing ')'", "':effect'"], at="(and (at ?r)"),
    Case("two ')' missing at the end", "problem",
         "(not (running lathe)))))\n", "(not (running lathe)))\n",
         ["missing ')'", "never closed"], at="(:goal"),
    Case("stray ')' at the end", "domain",
         "(not (running ?m))))\n", "(not (running ?m)))))\n",
         ["unbalanced ')'"], at=")", after="(not (running ?m))))"),
    Case("stray ')' in the middle", "problem",
         "(:objects hall lab - room  lathe - machine)", "(:objects hall lab - room  lathe - machine))",
         ["text after the end of the top-level block", "the ')' at 3:46", "one too many"], at="(:init"),
    Case("undefined predicate in a precondition", "domain",
         "(running ?m) (not (alarm))", "(working ?m) (not (alarm))",
         ["undefined predicate 'working'", "precondition of action 'switch-off'"], at="working"),
    Case("undefined predicate in an effect", "domain",
         ":effect (not (running ?m))", ":effect (not (stopped ?m))",
         ["undefined predicate 'stopped'", "effect of action 'switch-off'"], at="stopped"),
    Case("undefined predicate in the initial state", "problem",
         "(in lathe lab)", "(inside lathe lab)",
         ["undefined predicate 'inside'", "initial state"], at="inside"),
    Case("undefined predicate in the goal", "problem",
         "(:goal (and (at lab)", "(:goal (and (near lab)",
         ["undefined predicate 'near'", "goal"], at="near"),
    Case("undefined type of a parameter", "domain",
         ":parameters (?m - machine ?r - room)", ":parameters (?m - engine ?r - room)",
         ["undefined type 'engine'"], at="engine"),
    Case("undefined type of an object", "problem",
         "lathe - machine", "lathe - tool",
         ["undefined type 'tool'"], at="tool"),
    Case("undefined type in a predicate declaration", "domain",
         "(running ?m - machine)", "(running ?m - device)",
         ["undefined type 'device'"], at="device"),
    Case("undefined object in the goal", "problem",
         "(:goal (and (at lab)", "(:goal (and (at roof)",
         ["undefined object 'roof'", "goal"], at="roof"),
    Case("undefined object (not a constant) in an action", "domain",
         ":precondition (and (at ?a) (door ?a ?b))", ":precondition (and (at ?a) (door ?a garage))",
         ["undefined object 'garage'", "precondition of action 'walk'"], at="garage"),
    Case("undefined variable in a precondition", "domain",
         "(in ?m ?r) (running ?m)", "(in ?m ?room) (running ?m)",
         ["undefined variable '?room'", "precondition of action 'switch-off'"], at="?room"),
    Case("undefined variable in an effect", "domain",
         ":effect (and (not (at ?a)) (at ?b))", ":effect (and (not (at ?a)) (at ?c))",
         ["undefined variable '?c'", "effect of action 'walk'"], at="?c"),
    Case("wrong arity in a precondition", "domain",
         "(and (at ?a) (door ?a ?b))", "(and (at ?a ?b) (door ?a ?b))",
         ["wrong number of arguments for predicate 'at'", "takes 1, 2 given",
          "precondition of action 'walk'"], at="(at ?a ?b)"),
    Case("wrong arity in the initial state", "problem",
         "(door hall lab)", "(door hall)",
         ["wrong number of arguments for predicate 'door'", "takes 2, 1 given", "initial state"],
         at="(door hall)"),
    Case("wrong arity in the goal", "problem",
         "(not (running lathe))", "(not (running lathe hall))",
         ["wrong number of arguments for predicate 'running'", "goal"], at="(running lathe hall)"),
    Case("durative actions", "domain",
         ":negative-preconditions)", ":negative-preconditions :durative-actions)",
         ["unsupported requirement :durative-actions"], at=":durative-actions"),
    Case("numeric fluents", "domain",
         ":negative-preconditions)", ":negative-preconditions :numeric-fluents)",
         ["unsupported requirement :numeric-fluents"], at=":numeric-fluents"),
    Case("unknown requirement", "domain",
         ":negative-preconditions)", ":negative-preconditions :teleportation)",
         ["unknown requirement :teleportation"], at=":teleportation"),
    Case("domain name mismatch", "problem",
         "(:domain workshop)", "(:domain work-shop)",
         ["'work-shop'", "'workshop'"], at="(:domain"),
    Case("undefined function in an action cost", "domain",
         ":effect (not (running ?m))))", ":effect (and (not (running ?m)) (increase (total-cost) (effort ?m)))))",
         ["undefined function 'effort'"], at="effort"),
    Case("numeric condition", "domain",
         "(and (at ?a) (door ?a ?b))", "(and (at ?a) (door ?a ?b) (> (speed) 2))",
         ["'>' is not supported", "precondition of action 'walk'", "numeric fluents"], at=">"),
    Case("malformed imply, without an item to point at", "domain",
         "(and (at ?a) (door ?a ?b))", "(and (at ?a) (imply (door ?a ?b)))",
         ["'imply' expects exactly two arguments", "action 'walk'"], at="(:action walk"),
    Case("malformed fact in the initial state", "problem",
         "(in lathe lab)", "(in lathe lab) 7",
         ["Invalid fact in the initial state"], at="7"),
    Case("duplicate object", "problem",
         "(:objects hall lab - room", "(:objects hall lab hall - room",
         ["object 'hall' is declared twice", "(first at 3:13)"], at="hall", after="lab "),
]


def _position(text: str, needle: str, after: str = "") -> str:
    """``line:column`` of the first ``needle`` that starts where (the first) ``after`` ends, or later."""
    offset = text.index(needle, text.index(after) + len(after))
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return f"{line}:{column}"


def _solve(*arguments: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cli.main", "solve", *arguments], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


def _write(folder: Path, domain: str = DOMAIN, problem: str = PROBLEM) -> tuple[Path, Path]:
    domain_path, problem_path = folder / "domain.pddl", folder / "problem.pddl"
    domain_path.write_text(domain)
    problem_path.write_text(problem)
    return domain_path, problem_path


def assert_one_clear_message(completed: subprocess.CompletedProcess, prefix: str,
                             fragments: list[str]) -> str:
    assert completed.returncode == 2, completed.stdout + completed.stderr
    assert "Traceback" not in completed.stderr and "Traceback" not in completed.stdout
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1, completed.stderr
    message = lines[0]
    assert message.startswith(f"error: {prefix}"), message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    assert completed.stdout == ""
    return message


def test_the_unedited_files_solve(tmp_path: Path) -> None:
    """Each case below is then a single mistake in otherwise good files."""
    completed = _solve(*map(str, _write(tmp_path)), "--quiet")
    assert completed.returncode == 0, completed.stderr
    assert "(switch-off lathe lab)" in completed.stdout


@pytest.mark.parametrize("case", CASES, ids=[case.name for case in CASES])
def test_bad_input_gives_one_located_message(case: Case, tmp_path: Path) -> None:
    original = DOMAIN if case.file == "domain" else PROBLEM
    assert original.count(case.old) == 1, "the edit must be unambiguous"
    edited = original.replace(case.old, case.new)
    domain_path, problem_path = _write(tmp_path, *((edited, PROBLEM) if case.file == "domain"
                                                  else (DOMAIN, edited)))
    path = domain_path if case.file == "domain" else problem_path
    where = _position(edited, "(define" if case.at == "<top>" else case.at, case.after)
    assert_one_clear_message(_solve(str(domain_path), str(problem_path), *case.extra),
                             f"{path}:{where}: ", case.fragments)


def test_missing_domain_file(tmp_path: Path) -> None:
    _, problem_path = _write(tmp_path)
    missing = tmp_path / "no-such-domain.pddl"
    assert_one_clear_message(_solve(str(missing), str(problem_path)), "cannot read",
                             [str(missing), "No such file"])


def test_missing_problem_file(tmp_path: Path) -> None:
    domain_path, _ = _write(tmp_path)
    missing = tmp_path / "no-such-problem.pddl"
    assert_one_clear_message(_solve(str(domain_path), str(missing)), "cannot read",
                             [str(missing), "No such file"])


def test_problem_file_passed_as_domain(tmp_path: Path) -> None:
    _, problem_path = _write(tmp_path)
    assert_one_clear_message(_solve(str(problem_path), str(problem_path)), f"{problem_path}:1:1: ",
                             ["expected a domain file", "found a problem"])


def test_domain_file_passed_as_problem(tmp_path: Path) -> None:
    domain_path, _ = _write(tmp_path)
    where = _position(DOMAIN, "(define")
    assert_one_clear_message(_solve(str(domain_path), str(domain_path)), f"{domain_path}:{where}: ",
                             ["expected a problem file", "found a domain"])


def test_empty_file(tmp_path: Path) -> None:
    domain_path, problem_path = _write(tmp_path, domain="; nothing but a comment\n")
    assert_one_clear_message(_solve(str(domain_path), str(problem_path)), f"{domain_path}:1:1: ",
                             ["no PDDL block"])


def test_debug_shows_the_traceback(tmp_path: Path) -> None:
    domain_path, problem_path = _write(tmp_path, problem=PROBLEM.replace("(:goal (and (at lab)", "(:goal (and (at roof)"))
    completed = _solve(str(domain_path), str(problem_path), "--debug")
    assert completed.returncode == 2
    assert "Traceback" in completed.stderr
    assert f"error: {problem_path}:5:" in completed.stderr and "undefined object 'roof'" in completed.stderr


# --- read with a warning: faults of published benchmark files that change nothing ---------------

def _warnings(completed: subprocess.CompletedProcess) -> list[str]:
    return [line for line in completed.stderr.splitlines() if line.startswith("warning: ")]


def test_a_file_whose_only_fault_is_the_last_missing_paren_is_read_with_a_warning(tmp_path: Path) -> None:
    problem = PROBLEM.replace("(not (running lathe)))))\n", "(not (running lathe))))\n")
    domain_path, problem_path = _write(tmp_path, problem=problem)
    for extra in ((), ("--json",)):
        completed = _solve(str(domain_path), str(problem_path), "--quiet", *extra)
        assert completed.returncode == 0, completed.stderr
        assert "switch-off lathe lab" in completed.stdout
        assert _warnings(completed) == [f"warning: {problem_path}:1:1: the top-level block opened here is not closed "
                                        f"at the end of the file (a ')' is missing); read as if it were"]


def test_an_initial_atom_over_an_undefined_object_is_dropped_with_a_warning(tmp_path: Path) -> None:
    domain_path, problem_path = _write(tmp_path, problem=PROBLEM.replace("(in lathe lab) (running lathe))",
                                                                         "(in lathe lab) (running lathe) (door lab attic))"))
    completed = _solve(str(domain_path), str(problem_path), "--quiet")
    assert completed.returncode == 0, completed.stderr
    assert "switch-off lathe lab" in completed.stdout
    [warning] = _warnings(completed)
    assert warning.startswith(f"warning: {problem_path}") and "(door lab attic)" in warning
    assert "undefined object 'attic'" in warning and "ignored" in warning
