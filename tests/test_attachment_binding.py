"""Every way of binding attachments wrongly gives one clear message, exit code 2 and no traceback.

The bad domains live in tests/data/attachments/bad/ (each says in its first line what is wrong
with it).  Where the mistake has a place in a file, the message starts with ``file:line:col``;
the expected place is looked up in the file's text here, not copied from the planner.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import helpers

from tamp.hybrid import AttachmentFailure
from tamp.planner import solve
from tamp.sexpr import InputError

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "attachments"
BAD = DATA / "bad"
PROBLEM = BAD / "problem.pddl"
TRAYS_DOMAIN = ROOT / "pddl" / "trays" / "domain.pddl"
TIGHT_2 = ROOT / "pddl" / "trays" / "tight-2.pddl"


def place(path: Path, word: str, line_with: str, before: str = "", occurrence: int = 1) -> str:
    """``path:line:col`` of ``word`` (followed by ``before``) on the line containing ``line_with``
    (its ``occurrence``-th such line).  Comments are skipped; columns count from 1.
    """
    seen = 0
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        code = line.split(";", 1)[0]
        if line_with in code:
            seen += 1
            if seen == occurrence:
                return f"{path}:{number}:{code.index(word + before) + 1}"
    raise AssertionError(f"{line_with!r} is not in {path} {occurrence} time(s)")


def tamp(*args: str | Path) -> tuple[int, str]:
    return helpers.run_tamp_in_process(*args)


def assert_clear_error(code: int, output: str, keywords: list[str], where: str | None = None) -> str:
    assert code == 2, output
    assert "Traceback" not in output
    lines = [line for line in output.splitlines() if line.strip()]
    assert len(lines) == 1, output  # one message
    message = lines[0]
    assert message.startswith("error: "), message
    for keyword in keywords:
        assert keyword in message, (keyword, message)
    if where is not None:
        assert message.startswith(f"error: {where}: "), (where, message)
    return message


@dataclass(frozen=True)
class Case:
    domain: str
    keywords: list[str]
    word: str  # the word the location must point at ...
    line_with: str  # ... on the first line containing this
    before: str = ""
    occurrence: int = 1  # or on the n-th line containing it


CASES = {
    "unknown attachment name": Case(
        "unknown-name", ["unknown attachment 'trays.can-plaec'", "for 'can-place'",
                         "registered: ", "trays.can-place, trays.is-placed", "module:callable", "--attachments"],
        "can-place", "trays.can-plaec"),
    "module entry arity vs predicate": Case(
        "arity-entry", ["module entry for 'can-place' has 1 parameters", "the predicate has 2"],
        "can-place", "conditionchecker"),
    "attachment arity vs predicate": Case(
        "arity-attachment", ["trays.can-place takes 2 arguments", "'can-place' has 3"],
        "can-place", "conditionchecker"),
    "type mismatch": Case(
        "type-mismatch", ["module entry for 'is-placed'", "parameter types tray tray",
                          ":predicates declares disc tray"],
        "is-placed", "effect trays.is-placed"),
    "not in :predicates": Case(
        "undeclared", ["external predicate 'can-place' is not declared in :predicates"],
        "can-place", "conditionchecker"),
    "checker in an effect": Case(
        "checker-in-effect", ["'can-place' is bound to a condition checker (trays.can-place)",
                              "appears in the effect of action 'place'", "only effect appliers"],
        "can-place", ":effect"),
    "checker in an effect and (rightly) in the precondition": Case(
        "checker-in-effect-too", ["'can-place' is bound to a condition checker", "effect of action 'place'"],
        "can-place", ":effect"),
    "effect applier in a precondition": Case(
        "effect-in-precondition", ["'is-placed' is bound to an effect applier (trays.is-placed)",
                                   "appears in the precondition of action 'place'", "only condition checkers"],
        "is-placed", ":precondition"),
    "negated external precondition": Case(
        "negated", ["external predicate 'can-place' is negated", "precondition of action 'place'",
                    "positive atoms only"],
        "can-place", ":precondition"),
    "external precondition inside or": Case(
        "nested", ["'can-place' must be a top-level conjunct", "precondition of action 'place'"],
        "can-place", ":precondition"),
    "declared kind vs attachment kind": Case(
        "kind-mismatch", ["'can-place' is declared as a condition checker", "trays.is-placed is an effect applier"],
        "can-place", "conditionchecker"),
    "two entries for one predicate": Case(
        "duplicate", ["predicate 'can-place' is declared twice in (:modules ...)"],
        "can-place", "conditionchecker trays.can-place)", occurrence=2),  # the second entry
    "malformed entry: no kind": Case(
        "malformed-kind", ["expected 'conditionchecker', 'effect' or 'observer'", "module entry for 'can-place'", "found 'tray'"],
        "tray", "trays.can-place)", " trays.can-place"),
    "malformed entry: no implementation": Case(
        "missing-implementation", ["module entry for 'can-place' ends with 'conditionchecker'",
                                   "implementation", "missing"],
        "conditionchecker", "tray conditionchecker)"),
    "malformed entry: a bare word": Case(
        "malformed-word", ["a (:modules ...) entry must look like",
                           "(PREDICATE ?x - type ... conditionchecker|effect|observer IMPLEMENTATION)"],
        "can-place", "    can-place"),
    "malformed entry: a nested list": Case(
        "nested-list", ["a (:modules ...) entry must look like"], "(can-place", "(?t)"),
    "malformed entry: not a parameter": Case(
        "malformed-parameter", ["expected a parameter like ?x", "module entry for 'can-place'", "found 't'"],
        "t", "disc t tray", " tray"),
    "python path: no such module": Case(
        "path-no-module", ["attachment no_such_module_for_tamp:can_place",
                           "cannot import module 'no_such_module_for_tamp'"],
        "can-place", "conditionchecker"),
    "python path: no such callable": Case(
        "path-no-attribute", ["attachment attachments.trays:no_such_checker",
                              "module 'attachments.trays' has no 'no_such_checker'"],
        "can-place", "conditionchecker"),
}


@pytest.mark.parametrize("case", list(CASES.values()), ids=list(CASES))
def test_bad_domain_gives_a_located_message(case: Case) -> None:
    domain = BAD / f"{case.domain}.pddl"
    code, output = tamp("solve", domain, PROBLEM)
    assert_clear_error(code, output, case.keywords, place(domain, case.word, case.line_with, case.before,
                                                          case.occurrence))


@pytest.mark.parametrize("case", [CASES["unknown attachment name"], CASES["negated external precondition"]],
                         ids=["unknown", "negated"])
def test_solve_raises_the_same_located_input_error(case: Case) -> None:
    domain = BAD / f"{case.domain}.pddl"
    with pytest.raises(InputError) as caught:
        solve(domain, PROBLEM)
    assert str(caught.value.where) == place(domain, case.word, case.line_with, case.before, case.occurrence)
    assert case.keywords[0] in caught.value.message


def test_a_checker_in_both_parts_is_located_in_the_effect() -> None:
    # The precondition use on the line before is fine; the message must not point there.
    domain = BAD / "checker-in-effect-too.pddl"
    code, output = tamp("solve", domain, PROBLEM)
    assert place(domain, "can-place", ":precondition") not in output
    assert place(domain, "can-place", ":effect") in output


def test_external_predicate_in_init() -> None:
    problem = BAD / "in-init.pddl"
    code, output = tamp("solve", TRAYS_DOMAIN, problem)
    assert_clear_error(code, output, ["external predicate 'can-place' appears in :init", "attachment"],
                       place(problem, "can-place", "(can-place d1 t1)"))


def test_python_path_whose_module_raises_on_import() -> None:
    # Needs the module importable, so it runs in a child process with PYTHONPATH set.
    domain = BAD / "path-import-raises.pddl"
    env = {**os.environ, "PYTHONPATH": str(DATA)}
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(domain), str(PROBLEM)],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=60)
    assert_clear_error(done.returncode, done.stdout + done.stderr,
                       ["attachment broken_import:can_place", "importing module 'broken_import' raised RuntimeError",
                        "its configuration is missing"], place(domain, "can-place", "conditionchecker"))


def test_attachments_module_that_raises_on_import() -> None:
    env = {**os.environ, "PYTHONPATH": str(DATA)}
    done = subprocess.run([sys.executable, "-m", "cli.main", "attachments", "--attachments", "broken_import"],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=60)
    assert_clear_error(done.returncode, done.stdout + done.stderr,
                       ["--attachments broken_import", "importing it raised RuntimeError", "its configuration is missing"])


# --- attachments that raise: reported, never read as "false" ------------------------------------
FLAKY = DATA / "flaky"
FLAKY_PKG = DATA / "flaky_pkg.py"


def test_a_raising_checker_stops_the_run_and_names_the_call() -> None:
    # flaky.can-fit says no at index 0 and raises at index 1; index 2 would say yes.  Read as
    # "false", the exception would lead to a plan (exit 0) -- it must be an error instead.
    code, output = tamp("solve", FLAKY / "domain.pddl", FLAKY / "checker-raises.pddl", "--attachments", FLAKY_PKG)
    message = assert_clear_error(code, output, [
        "condition checker flaky.can-fit(d1, t1)", "raised ZeroDivisionError: the fit test divided by zero",
        "(fit d1 t1)", "cursor index 1"])
    assert "Solution" not in message


def test_a_raising_checker_through_solve() -> None:
    with pytest.raises(AttachmentFailure) as caught:
        solve(FLAKY / "domain.pddl", FLAKY / "checker-raises.pddl", attachments=(str(FLAKY_PKG),), trace=True)
    assert "flaky.can-fit(d1, t1)" in str(caught.value) and "(fit d1 t1)" in str(caught.value)
    assert isinstance(caught.value.__cause__, ZeroDivisionError)


def test_a_raising_effect_applier_names_the_call() -> None:
    code, output = tamp("solve", FLAKY / "domain.pddl", FLAKY / "effect-raises.pddl", "--attachments", FLAKY_PKG)
    assert_clear_error(code, output, ["effect applier flaky.is-fit(boom, t1)", "raised KeyError",
                                      "no slot recorded for boom", "(fit boom t1)"])


def test_a_raising_attachment_in_a_real_process_prints_no_traceback() -> None:
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(FLAKY / "domain.pddl"),
                           str(FLAKY / "checker-raises.pddl"), "--attachments", str(FLAKY_PKG)],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr + done.stdout
    assert "flaky.can-fit(d1, t1) raised ZeroDivisionError" in done.stderr


# --- command-line options -------------------------------------------------------------------------
def test_resolution_naming_an_unknown_predicate() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--resolution", "can-plaec=4")
    assert_clear_error(code, output, ["--resolution names can-plaec", "not a condition checker",
                                      "checkers: can-place"])


def test_resolution_naming_an_effect_predicate() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--resolution", "is-placed=4")
    assert_clear_error(code, output, ["--resolution names is-placed", "not a condition checker"])


def test_resolution_must_be_positive() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--resolution", "can-place=0")
    assert_clear_error(code, output, ["--resolution", "PREDICATE=N with N >= 1", "can-place=0"])


def test_resolution_of_a_known_checker_is_accepted() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--resolution", "CAN-PLACE=16", "-q")
    assert code == 0, output


def test_solve_rejects_an_unknown_resolution_predicate() -> None:
    with pytest.raises(InputError, match="--resolution names nothing-here"):
        solve(TRAYS_DOMAIN, TIGHT_2, resolutions={"nothing-here": 3})


def test_resolution_on_a_classical_domain_is_rejected(tmp_path: Path) -> None:
    domain = tmp_path / "domain.pddl"
    problem = tmp_path / "problem.pddl"
    domain.write_text("(define (domain tiny) (:predicates (p)) (:action a :parameters () "
                      ":precondition () :effect (p)))")
    problem.write_text("(define (problem tiny-1) (:domain tiny) (:init) (:goal (p)))")
    code, output = tamp("solve", domain, problem, "--resolution", "can-place=3")
    assert code == 2, output


def test_attachments_with_a_missing_file() -> None:
    missing = DATA / "no-such-package.py"
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--attachments", missing)
    assert_clear_error(code, output, [f"--attachments {missing}", "no such file"])


def test_attachments_listing_with_a_missing_file() -> None:
    code, output = tamp("attachments", "--attachments", "nowhere/at/all.py")
    assert_clear_error(code, output, ["--attachments nowhere/at/all.py", "no such file"])


def test_attachments_with_an_unimportable_module() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--attachments", "no_such_module_for_tamp")
    assert_clear_error(code, output, ["--attachments no_such_module_for_tamp", "not a file and not an importable module"])


def test_attachments_file_that_raises_while_loading() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--attachments", DATA / "broken_import.py")
    assert_clear_error(code, output, ["loading it raised RuntimeError", "its configuration is missing"])


def test_attachments_file_without_a_package() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--attachments", ROOT / "tamp" / "sampling.py")
    assert_clear_error(code, output, ["no AttachmentPackage found"])


def test_missing_scene_file() -> None:
    code, output = tamp("solve", TRAYS_DOMAIN, TIGHT_2, "--scene", BAD / "no-such-scene.toml")
    assert_clear_error(code, output, ["trays: scene file", "no-such-scene.toml not found", "--scene"])
