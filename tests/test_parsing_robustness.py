"""Hostile and huge input: one clear message (exit 2) or a prompt stop at the time limit, never a crash.

By class, each through ``tamp solve`` in a fresh process as a user would run it: nesting
far deeper than any real task, paths that are no regular file, encodings other than
UTF-8, control characters in names, PDDL features we do not plan with, names declared
twice.  Then the costs of size: a 200 000-fact ``:init`` and a four-parameter action over
30 objects must load lean and stop at the time limit.  Last, random edits of valid files
must only ever give input errors.
"""

from __future__ import annotations

import contextlib
import io
import os
import random
import re
import sys
import time
import tracemalloc
from pathlib import Path

import pytest

from helpers import REPO
from test_bad_input import DOMAIN, PROBLEM, Case, _position, _solve, _write, assert_one_clear_message

sys.path.insert(0, str(REPO / "scripts"))
import make_large_problem  # noqa: E402

from tamp.loading import load  # noqa: E402
from tamp.search.base import Deadline, SearchTimeout  # noqa: E402
from tamp.sexpr import MAX_NESTING, InputError, parse_file  # noqa: E402

GOAL = "(:goal (and (at lab) (not (running lathe)))))"
GUARD = "(not (alarm))"


def _first_too_deep(text: str) -> str:
    """``line:column`` of the first '(' that opens a block deeper than ``MAX_NESTING``."""
    depth = 0
    for offset, char in enumerate(text):
        depth += (char == "(") - (char == ")")
        if depth > MAX_NESTING:
            line = text.count("\n", 0, offset) + 1
            return f"{line}:{offset - (text.rfind(chr(10), 0, offset) + 1) + 1}"
    raise AssertionError("not too deep")


# --- 1. nesting ---------------------------------------------------------------------------------

DEEP = 100_000


@pytest.mark.parametrize("where, edit", [
    ("problem", lambda d, p: (d, p.replace(GOAL, "(:goal " + "(and " * DEEP + "(at lab)" + ")" * DEEP + "))"))),
    ("domain", lambda d, p: (d.replace(GUARD, "(not " * DEEP + "(alarm)" + ")" * DEEP), p)),
    ("problem", lambda d, p: (d, p.replace(GOAL, GOAL[:-1] + "(" * DEEP + ")" * DEEP + ")"))),
], ids=["goal of nested and", "precondition of nested not", "bare parentheses"])
def test_nesting_deeper_than_the_limit_is_one_located_message(where: str, edit, tmp_path: Path) -> None:
    domain, problem = edit(DOMAIN, PROBLEM)
    paths = _write(tmp_path, domain, problem)
    path, text = (paths[0], domain) if where == "domain" else (paths[1], problem)
    assert_one_clear_message(_solve(*map(str, paths)), f"{path}:{_first_too_deep(text)}: ",
                             [f"nested more than {MAX_NESTING} deep"])


@pytest.mark.parametrize("edit, status", [
    (lambda d, p, n: (d, p.replace(GOAL, "(:goal " + "(and " * n + "(at lab)" + ")" * n + "))")), 0),
    # an odd number of nots is one not: the guard still reads "no alarm"
    (lambda d, p, n: (d.replace(GUARD, "(not " * (n | 1) + "(alarm)" + ")" * (n | 1)), p), 0),
    (lambda d, p, n: (d.replace(":negative-preconditions", ":adl").replace(
        GUARD, "(or (alarm) " * n + GUARD + ")" * n), p), 0),
    (lambda d, p, n: (d.replace(":negative-preconditions", ":adl").replace(
        ":effect (not (running ?m))", ":effect " + "(and " * n + "(not (running ?m))" + ")" * n), p), 0),
], ids=["and", "not", "or", "and in an effect"])
def test_nesting_just_inside_the_limit_is_planned(edit, status: int, tmp_path: Path) -> None:
    """Every pass after reading (ours and the translator's) copes with MAX_NESTING levels."""
    depth = MAX_NESTING - 10
    completed = _solve(*map(str, _write(tmp_path, *edit(DOMAIN, PROBLEM, depth))), "--quiet")
    assert completed.returncode == status, completed.stderr
    assert "Traceback" not in completed.stderr


# --- 2. paths that are no regular file ----------------------------------------------------------

def test_a_device_is_refused_without_reading_it(tmp_path: Path) -> None:
    domain, _ = _write(tmp_path)
    assert_one_clear_message(_solve(str(domain), "/dev/zero"), "cannot read /dev/zero",
                             ["character device", "not a PDDL file"])


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path: Path) -> None:
    domain, _ = _write(tmp_path)
    fifo = tmp_path / "problem.pddl.fifo"
    os.mkfifo(fifo)
    assert_one_clear_message(_solve(str(domain), str(fifo)), f"cannot read {fifo}", ["named pipe (FIFO)"])


def test_a_directory_is_refused(tmp_path: Path) -> None:
    domain, _ = _write(tmp_path)
    completed = _solve(str(domain), str(tmp_path))  # the command line's own check
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert str(tmp_path) in completed.stderr and "directory" in completed.stderr
    with pytest.raises(InputError, match="it is a directory, not a PDDL file"):
        load(domain, tmp_path)  # and the loader's, for callers other than the command line


# --- 3. encodings -------------------------------------------------------------------------------

def test_a_utf8_byte_order_mark_is_skipped(tmp_path: Path) -> None:
    domain, problem = _write(tmp_path)
    domain.write_bytes(b"\xef\xbb\xbf" + DOMAIN.encode())
    completed = _solve(str(domain), str(problem), "--quiet")
    assert completed.returncode == 0, completed.stderr


@pytest.mark.parametrize("encoding, fragment", [
    ("utf-16", "file is UTF-16 encoded; PDDL files must be UTF-8"),  # with a byte-order mark
    ("utf-16-be", "file is UTF-16 encoded (no byte-order mark); PDDL files must be UTF-8"),
    ("utf-16-le", "file is UTF-16 encoded (no byte-order mark); PDDL files must be UTF-8"),
    ("utf-32", "file is UTF-32 encoded; PDDL files must be UTF-8"),
])
def test_utf16_is_named(encoding: str, fragment: str, tmp_path: Path) -> None:
    domain, problem = _write(tmp_path)
    problem.write_bytes(PROBLEM.encode(encoding))
    assert_one_clear_message(_solve(str(domain), str(problem)), f"{problem}: {fragment}", [])


def test_invalid_utf8_names_its_first_byte(tmp_path: Path) -> None:
    domain, problem = _write(tmp_path)
    data = PROBLEM.replace("lathe - machine", "lat\xe9 - machine").encode("latin-1")
    problem.write_bytes(data)
    offset = data.index(b"\xe9")
    where = _position(PROBLEM, "lathe - machine")
    line, column = where.split(":")
    assert_one_clear_message(_solve(str(domain), str(problem)), f"{problem}:{line}:{int(column) + 3}: ",
                             [f"invalid UTF-8 at byte {offset} (0xe9)"])


# --- 4. control characters in names -------------------------------------------------------------

@pytest.mark.parametrize("old, new, fragment", [
    ("(in lathe lab)", "(in la\0the lab)", "control character U+0000 (NUL) in 'la\\x00the'"),
    ("(in ?m ?r) (running ?m)", "(in ?m ?r) (runn\x1bing ?m)", "control character U+001B (ESC)"),
    ("(door hall lab)", "(door hall l\u00e4b)", "non-ASCII character '\u00e4' (U+00E4)"),
    ("(door hall lab)", "(door hall\u00a0lab)", "non-ASCII character '\\xa0' (U+00A0)"),
], ids=["NUL", "ESC", "umlaut", "no-break space"])
def test_a_character_that_cannot_be_in_a_name_is_located(old: str, new: str, fragment: str,
                                                         tmp_path: Path) -> None:
    in_domain = old in DOMAIN
    text = (DOMAIN if in_domain else PROBLEM).replace(old, new)
    paths = _write(tmp_path, *((text, PROBLEM) if in_domain else (DOMAIN, text)))
    bad = next(offset for offset, char in enumerate(new) if ord(char) < 32 or ord(char) > 126)
    start = text.index(new)
    column = start + bad - (text.rfind("\n", 0, start) + 1) + 1
    line = text.count("\n", 0, start) + 1
    assert_one_clear_message(_solve(*map(str, paths)), f"{paths[0 if in_domain else 1]}:{line}:{column}: ",
                             [fragment])


# --- 5 and 6. features we do not plan with; names declared twice --------------------------------

ACTION = "  (:action walk"
CASES = [
    Case("preferences as a requirement", "domain", ":negative-preconditions)",
         ":negative-preconditions :preferences)", ["unsupported requirement :preferences"], at=":preferences"),
    Case("a preference in the goal", "problem", "(:goal (and (at lab)", "(:goal (and (preference p1 (at lab))",
         ["preferences (preference ...) are not supported"], at="(preference"),
    Case("a preference in a precondition", "domain", "(and (at ?a) (door ?a ?b))",
         "(and (at ?a) (preference p (door ?a ?b)))", ["preferences (preference ...) are not supported"],
         at="(preference"),
    Case("constraints in the problem", "problem", "(not (running lathe)))))",
         "(not (running lathe))))\n  (:constraints (always (at lab))))",
         ["trajectory constraints (:constraints) are not supported"], at="(:constraints"),
    Case("constraints in the domain", "domain", ACTION, "  (:constraints (always (alarm)))\n" + ACTION,
         ["trajectory constraints (:constraints) are not supported"], at="(:constraints"),
    Case("constraints as a requirement", "domain", ":negative-preconditions)",
         ":negative-preconditions :constraints)", ["unsupported requirement :constraints"], at=":constraints"),
    Case("a durative action without its requirement", "domain", ACTION,
         "  (:durative-action fly :parameters (?a - room) :duration (= ?duration 1)\n"
         "    :condition (at start (at ?a)) :effect (at end (alarm)))\n" + ACTION,
         ["durative actions are not supported (:durative-action 'fly')"], at="(:durative-action"),
    Case("a durative action with its requirement", "domain", ":negative-preconditions)\n",
         ":negative-preconditions :durative-actions)\n  (:durative-action fly :parameters (?a - room))\n",
         ["unsupported requirement :durative-actions"], at=":durative-actions"),
    Case("derived predicates", "domain", ACTION, "  (:derived (alarm) (at depot))\n" + ACTION,
         ["derived predicates (:derived) are not supported"], at="(:derived"),
    Case("a timed initial literal", "problem", "(in lathe lab)", "(in lathe lab) (at 10 (running lathe))",
         ["timed initial literals (at 10 ...) are not supported"], at="(at 10"),
    Case("a numeric effect", "domain", ":effect (and (not (at ?a)) (at ?b))",
         ":effect (and (not (at ?a)) (at ?b) (decrease (fuel ?a) 1))",
         ["'decrease' is not supported", "numeric fluents"], at="decrease"),
    Case("a numeric precondition", "domain", "(and (at ?a) (door ?a ?b))",
         "(and (at ?a) (door ?a ?b) (>= (fuel ?a) 1))", ["'>=' is not supported", "numeric fluents"], at=">="),
    Case("a formula that starts with a block", "domain", "(running ?m) (not (alarm))",
         "(running ?m) ((alarm))", ["expected a logical operator or predicate name, found a block"],
         at="(alarm))", after="(running ?m) ("),
    Case("two actions of one name", "domain", "  (:action switch-off",
         "  (:action walk :parameters (?a - room) :precondition (at ?a) :effect (alarm))\n  (:action switch-off",
         ["action 'walk' is defined twice (first at 8:12)"], at="walk", after="(at ?b)))\n  (:action "),
    Case("a type with two parents", "domain", "(:types room machine)",
         "(:types room machine - object room - machine)",
         ["type 'room' is declared twice, with parent 'object' (first at 4:11) and with parent 'machine'"],
         at="room", after="- object "),
    Case("a type that is its own ancestor", "domain", "(:types room machine)",
         "(:types room - machine machine - room)", ["type 'room' is its own ancestor (room - machine - room)"],
         at="room", after="(:types "),
    Case("a predicate declared twice", "domain", "(running ?m - machine) (alarm))",
         "(running ?m - machine) (alarm) (at ?m - machine ?r - room))",
         ["predicate 'at' is declared twice, with different parameters: (at ?r - room) (first at 6:16) and "
          "(at ?m - machine ?r - room)"], at="(at ?m - machine"),
    Case("an object declared with two types", "problem", "lathe - machine", "lathe hall - machine",
         ["object 'hall' is declared twice, as room (first at 3:13) and as machine"], at="hall", after="lathe "),
    Case("an object that is also a constant", "problem", "(:objects hall lab - room", "(:objects hall lab depot - room",
         ["object 'depot' is declared twice (first at ", "domain.pddl:5:15)"], at="depot"),
    Case("a constant declared twice", "domain", "(:constants depot - room)", "(:constants depot - room depot - machine)",
         ["object 'depot' is declared twice, as room (first at 5:15) and as machine"], at="depot",
         after="depot - room "),
    Case("a parameter listed twice", "domain", ":parameters (?m - machine ?r - room)",
         ":parameters (?m - machine ?m - room)",
         ["variable '?m' is listed twice in the parameters of action 'switch-off'"], at="?m",
         after=":parameters (?m - machine "),
    Case("a quantified variable listed twice", "domain", "(and (at ?a) (door ?a ?b))",
         "(and (at ?a) (door ?a ?b) (forall (?x ?x - room) (not (door ?x ?x))))",
         ["variable '?x' is listed twice in a forall in action 'walk'"], at="?x", after="(forall (?x "),
]


@pytest.mark.parametrize("case", CASES, ids=[case.name for case in CASES])
def test_unsupported_or_twice_declared_gives_one_located_message(case: Case, tmp_path: Path) -> None:
    original = DOMAIN if case.file == "domain" else PROBLEM
    assert original.count(case.old) == 1, "the edit must be unambiguous"
    edited = original.replace(case.old, case.new)
    paths = _write(tmp_path, *((edited, PROBLEM) if case.file == "domain" else (DOMAIN, edited)))
    path = paths[0] if case.file == "domain" else paths[1]
    assert_one_clear_message(_solve(*map(str, paths)), f"{path}:{_position(edited, case.at, case.after)}: ",
                             case.fragments)


@pytest.mark.parametrize("old, new", [
    ("(:types room machine)", "(:types room machine room - object)"),
    ("(running ?m - machine) (alarm))", "(running ?m - machine) (alarm) (at ?r - room))"),
], ids=["type", "predicate"])
def test_an_exact_repetition_of_a_declaration_is_accepted(old: str, new: str, tmp_path: Path) -> None:
    completed = _solve(*map(str, _write(tmp_path, DOMAIN.replace(old, new))), "--quiet")
    assert completed.returncode == 0, completed.stderr


def test_translator_warnings_do_not_join_the_message(tmp_path: Path) -> None:
    """The translator warns about ``(- room)`` before the real mistake; only the mistake is shown."""
    domain = DOMAIN.replace("(:constants depot - room)", "(:constants depot - room - room)")
    problem = PROBLEM.replace("(:goal (and (at lab)", "(:goal (and (at roof)")
    paths = _write(tmp_path, domain, problem)
    assert_one_clear_message(_solve(*map(str, paths)), f"{paths[1]}:", ["undefined object 'roof'"])


# --- 7. size: reading and loading are lean ------------------------------------------------------

@pytest.fixture(scope="module")
def large_init(tmp_path_factory) -> tuple[Path, Path]:
    """200 000 door facts, 4 MB."""
    return make_large_problem.write(tmp_path_factory.mktemp("large"), "init", facts=200_000)


def test_the_lean_reading_gives_the_same_lists(large_init: tuple[Path, Path]) -> None:
    _, problem = large_init
    lean = parse_file(problem, located=False)
    assert lean == parse_file(problem)
    assert lean.where is not None and str(lean.where).endswith(":1:1")


def test_reading_a_large_init_is_lean(large_init: tuple[Path, Path]) -> None:
    """The words of the lean reading are shared strings: memory is a small multiple of the file."""
    _, problem = large_init
    size = problem.stat().st_size
    tracemalloc.start()
    try:
        block = parse_file(problem, located=False)
        kept, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(block[4]) == 200_002  # :init, (at r0) and the doors
    assert kept < 6 * size and peak < 10 * size, (kept / size, peak / size)


def test_a_large_init_is_parsed_in_seconds(large_init: tuple[Path, Path]) -> None:
    from tamp import parsing
    from tamp.loading import read_files

    start = time.perf_counter()
    task = parsing.parse_task(*read_files(*large_init, located=False))
    elapsed = time.perf_counter() - start
    assert len(task.init) == 200_001 + len(task.objects)  # with the '=' facts
    assert elapsed < 15, elapsed  # 1.5 s when measured; the bound leaves room for a busy machine


# --- 8. the time limit holds in reading, parsing and grounding ----------------------------------

@pytest.fixture(scope="module")
def wide(tmp_path_factory) -> tuple[Path, Path]:
    """A four-parameter action over 30 objects: 810 000 ground actions, 40 s to ground."""
    return make_large_problem.write(tmp_path_factory.mktemp("wide"), "wide", objects=30)


@pytest.mark.parametrize("fixture", ["wide", "large_init"])
def test_loading_stops_at_its_deadline(fixture: str, request) -> None:
    files = request.getfixturevalue(fixture)
    start = time.perf_counter()
    with pytest.raises(SearchTimeout):
        load(*files, deadline=start + 1.0)
    assert time.perf_counter() - start < 1.0 + 1.0


def test_a_search_deadline_object_is_accepted(wide: tuple[Path, Path]) -> None:
    start = time.perf_counter()
    with pytest.raises(SearchTimeout):
        load(*wide, (), Deadline(1.0))
    assert time.perf_counter() - start < 2.0


def test_grounding_too_long_ends_with_the_time_limit_exit_code(wide: tuple[Path, Path]) -> None:
    start = time.perf_counter()
    completed = _solve(*map(str, wide), "--time-limit", "2")
    elapsed = time.perf_counter() - start
    assert completed.returncode == 4, completed.stdout + completed.stderr
    assert "Traceback" not in completed.stderr
    assert elapsed < 2 + 1.5, elapsed


# --- all classes at once: random edits of valid files -------------------------------------------

EDIT_WORDS = ["(", ")", "-", "?x", "and", "or", "not", "forall", "exists", "when", "imply", "=", ":parameters",
              ":precondition", ":effect", ":action", "either", "object", "(either)", "()", "(and)", "(not)", "1",
              ":types", ":objects", ":init", ":goal", "(increase (total-cost) 1)", ":metric", "minimize",
              "(total-cost)", "?", ":requirements", ":strips", "(forall ())", "(exists (?y))", "preference",
              ":constants", ":predicates", ":functions", "number", "\0", "((", "))"]


def test_random_edits_give_only_located_input_errors(tmp_path: Path) -> None:
    """Every failure is an ``InputError`` with a position (or naming the file), and nothing else is printed."""
    rng = random.Random(20261216)
    sources = [(DOMAIN, PROBLEM)] + [
        ((folder / "domain.pddl").read_text(), sorted(folder.glob("p*.pddl"))[0].read_text())
        for folder in sorted((REPO / "pddl" / "classical").iterdir())
        if (folder / "domain.pddl").exists() and list(folder.glob("p*.pddl"))]
    domain_path, problem_path = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    outcomes: dict[str, int] = {}
    for trial in range(300):
        domain, problem = rng.choice(sources)
        edit_domain = rng.random() < 0.6
        tokens = re.findall(r"\(|\)|[^\s()]+", domain if edit_domain else problem)
        for _ in range(rng.randint(1, 3)):
            position = rng.randrange(len(tokens))
            choice = rng.random()
            if choice < 0.3:
                del tokens[position]
            elif choice < 0.8:
                tokens[position:position + (choice >= 0.55)] = [rng.choice(EDIT_WORDS)]
            else:
                tokens.insert(position, rng.choice(tokens))
        text = " ".join(tokens)
        domain_path.write_text(text if edit_domain else domain)
        problem_path.write_text(problem if edit_domain else text)
        printed = io.StringIO()
        try:
            with contextlib.redirect_stderr(printed):
                load(domain_path, problem_path, deadline=time.perf_counter() + 10)
            outcomes["loaded"] = outcomes.get("loaded", 0) + 1
        except InputError as error:
            assert error.where is not None, (trial, str(error), text)
            assert error.where.file in (str(domain_path), str(problem_path))
            assert printed.getvalue() == "", (trial, printed.getvalue())
            outcomes["input error"] = outcomes.get("input error", 0) + 1
    assert outcomes.get("input error", 0) > 150, outcomes
