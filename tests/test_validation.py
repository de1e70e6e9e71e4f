"""Plan validation through real unified-planning, and the PDDL cleanup it depends on."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import helpers
from helpers import EXAMPLES, benchmark_param, example
from tamp.pddl_cleanup import up_readable_text
from tamp.planner import solve
from tamp.sexpr import parse_file, parse_text
from tamp.validation import Verdict, validate_plan

FAST_PROBLEMS_PER_SLOW_DOMAIN = 2  # UP needs seconds per visitall problem

# Every feature the validator must follow: typing, negative preconditions, equality,
# disjunction, existential and universal preconditions, conditional effects, action costs
# from the initial state.
FEATURES_DOMAIN = """
(define (domain features)
  (:requirements :typing :negative-preconditions :equality :disjunctive-preconditions
                 :existential-preconditions :universal-preconditions :conditional-effects :action-costs)
  (:types room item)
  (:predicates (at ?r - room) (connected ?a ?b - room) (locked ?r - room) (lit ?r - room)
               (has ?i - item) (in ?i - item ?r - room) (key ?i - item) (done))
  (:functions (total-cost) - number (distance ?a ?b - room) - number)
  (:action move
    :parameters (?from ?to - room)
    :precondition (and (at ?from) (not (= ?from ?to)) (not (locked ?to))
                       (or (connected ?from ?to) (connected ?to ?from)))
    :effect (and (not (at ?from)) (at ?to) (increase (total-cost) (distance ?from ?to))))
  (:action switch
    :parameters (?r - room)
    :precondition (at ?r)
    :effect (and (when (lit ?r) (not (lit ?r))) (when (not (lit ?r)) (lit ?r)) (increase (total-cost) 1)))
  (:action unlock
    :parameters (?r - room)
    :precondition (and (locked ?r) (exists (?k - item) (and (key ?k) (has ?k))))
    :effect (and (not (locked ?r)) (increase (total-cost) 1)))
  (:action pick
    :parameters (?i - item ?r - room)
    :precondition (and (at ?r) (in ?i ?r) (lit ?r))
    :effect (and (has ?i) (not (in ?i ?r)) (increase (total-cost) 1)))
  (:action finish
    :parameters ()
    :precondition (forall (?i - item) (has ?i))
    :effect (and (done) (increase (total-cost) 1))))
"""

FEATURES_PROBLEM = """
(define (problem fetch-the-gem)
  (:domain features)
  (:objects a b c - room k g - item)
  (:init (at a) (lit a) (connected a b) (connected b c) (locked c) (key k) (in k b) (in g c)
         (= (distance a b) 2) (= (distance b a) 2) (= (distance b c) 3) (= (distance c b) 3)
         (= (distance a c) 9) (= (distance c a) 9)
         (= (distance a a) 0) (= (distance b b) 0) (= (distance c c) 0)
         (= (total-cost) 0))
  (:goal (done))
  (:metric minimize (total-cost)))
"""

FEATURES_PLAN = [("move", "a", "b"), ("switch", "b"), ("pick", "k", "b"), ("unlock", "c"),
                 ("move", "b", "c"), ("switch", "c"), ("pick", "g", "c"), ("finish",)]


def benchmark_cases() -> list:
    """Every problem of the shipped examples, and of the IPC benchmark set when it is given
    (``--benchmarks DIR`` / ``TAMP_BENCHMARKS``; without it one skipped case says so)."""
    cases = []
    sets = [(EXAMPLES, [], "examples/")]
    if helpers.benchmarks_given():
        sets.append((helpers.BENCHMARKS, [pytest.mark.benchmarks], ""))
    else:
        cases.append(pytest.param(helpers.BENCHMARKS / "domain.pddl", helpers.BENCHMARKS / "problem.pddl",
                                  marks=pytest.mark.benchmarks, id="ipc-benchmarks"))
    for folder, marks, prefix in sets:
        for domain in sorted(path for path in folder.iterdir() if (path / "domain.pddl").is_file()):
            problems = sorted(path for path in domain.glob("*.pddl") if path.name != "domain.pddl")
            for number, problem in enumerate(problems):
                slow = domain.name.startswith("visitall") and number >= FAST_PROBLEMS_PER_SLOW_DOMAIN
                cases.append(pytest.param(domain / "domain.pddl", problem,
                                          marks=marks + ([pytest.mark.slow] if slow else []),
                                          id=f"{prefix}{domain.name}/{problem.stem}"))
    return cases


@pytest.fixture
def features(tmp_path: Path) -> tuple[Path, Path]:
    domain = tmp_path / "domain.pddl"
    problem = tmp_path / "problem.pddl"
    domain.write_text(FEATURES_DOMAIN)
    problem.write_text(FEATURES_PROBLEM)
    return domain, problem


# --- tamp.pddl_cleanup ------------------------------------------------------------------

@pytest.mark.parametrize("domain, problem", benchmark_cases())
def test_up_reads_every_cleaned_benchmark(domain: Path, problem: Path) -> None:
    from unified_planning.io import PDDLReader

    task = PDDLReader().parse_problem_string(up_readable_text(parse_file(domain)),
                                             up_readable_text(parse_file(problem)))
    assert task.actions and task.goals


def test_repeated_predicate_parameters_are_renamed() -> None:
    block = parse_text("(define (domain d) (:predicates (in ?obj ?obj) (at ?x ?x ?x2 - place)))", "d.pddl")
    text = up_readable_text(block)
    assert "(in ?obj ?obj2)" in text
    assert "(at ?x ?x3 ?x2 - place)" in text


def test_glued_variables_are_separated() -> None:
    block = parse_text("(define (domain d) (:predicates (aircraft?a) (at?a?b)))", "d.pddl")
    text = up_readable_text(block)
    assert "(aircraft ?a)" in text and "(at ?a ?b)" in text


def test_modules_section_is_dropped_and_the_rest_kept() -> None:
    block = parse_text("(define (domain d) (:requirements :strips) (:modules (reachable ?a) my.module)"
                       " (:predicates (p)) (:action a :parameters () :precondition (p) :effect (not (p))))",
                       "d.pddl")
    text = up_readable_text(block)
    assert ":modules" not in text and "my.module" not in text
    assert "(:predicates (p))" in text and ":action a" in text


def test_up_reads_a_domain_with_modules() -> None:
    from unified_planning.io import PDDLReader

    domain = parse_text("(define (domain d) (:requirements :strips) (:modules (free ?x) robot.geometry)"
                        " (:predicates (p ?x)) (:action a :parameters (?x) :precondition (p ?x)"
                        " :effect (not (p ?x))))", "d.pddl")
    problem = parse_text("(define (problem q) (:domain d) (:objects o) (:init (p o)) (:goal (not (p o))))",
                         "q.pddl")
    task = PDDLReader().parse_problem_string(up_readable_text(domain), up_readable_text(problem))
    assert [action.name for action in task.actions] == ["a"]


# --- tamp.validation --------------------------------------------------------------------

@pytest.mark.parametrize("domain, problem", [
    pytest.param(*example("delivery", "p02"), id="examples/delivery/p02"),
    benchmark_param("logistics00", "probLOGISTICS-4-0"),  # declares (in ?obj ?obj): see pddl_cleanup
])
def test_our_plan_for_a_transport_task_is_valid(domain: Path, problem: Path) -> None:
    result = solve(domain, problem)
    assert result.status == "solved"
    verdict = validate_plan(domain, problem, result.plan)
    assert verdict == Verdict(True, verdict.reason, float(len(result.plan)))


@pytest.mark.parametrize("domain, problem", [
    pytest.param(*example("blocks", "p01"), id="examples/blocks/p01"),
    benchmark_param("blocks", "probBLOCKS-4-0"),
])
def test_broken_plans_are_rejected_with_a_reason(domain: Path, problem: Path) -> None:
    plan = solve(domain, problem).plan
    assert validate_plan(domain, problem, plan).valid

    removed = validate_plan(domain, problem, plan[:2] + plan[3:])
    assert not removed.valid and "not satisfied" in removed.reason

    swapped = validate_plan(domain, problem, [plan[1], plan[0], *plan[2:]])
    assert not swapped.valid and "1-th action" in swapped.reason

    unfinished = validate_plan(domain, problem, plan[:-1])
    assert not unfinished.valid and "Goals" in unfinished.reason


def test_every_feature_is_followed(features: tuple[Path, Path]) -> None:
    domain, problem = features
    verdict = validate_plan(domain, problem, FEATURES_PLAN)
    assert verdict.valid, verdict.reason
    assert verdict.cost == 11.0  # 2 + 1 + 1 + 1 + 3 + 1 + 1 + 1, with distances from :init


@pytest.mark.parametrize("plan, expected", [
    (FEATURES_PLAN[:3] + FEATURES_PLAN[4:], "(not locked(c))"),     # move into the locked room
    ([FEATURES_PLAN[0], FEATURES_PLAN[2]], "lit(b)"),                # pick in the dark
    (FEATURES_PLAN[:2] + [("switch", "b")] + FEATURES_PLAN[2:], "lit(b)"),  # conditional effect
    ([("move", "a", "a")], "Invalid Action"),                        # equality
    (FEATURES_PLAN[:-1], "Goals"),
    ([("fly", "a")], "no action named 'fly'"),
    ([("move", "a")], "takes 2 argument(s)"),
    ([("move", "a", "zz")], "no object named 'zz'"),
    ([("move", "a", "k")], "Incompatible parameter type"),
])
def test_broken_feature_plans_are_rejected(features: tuple[Path, Path], plan: list, expected: str) -> None:
    verdict = validate_plan(*features, plan)
    assert not verdict.valid
    assert expected in verdict.reason


def test_upper_case_plans_are_accepted(features: tuple[Path, Path]) -> None:
    shouting = [tuple(word.upper() for word in step) for step in FEATURES_PLAN]
    assert validate_plan(*features, shouting).valid


def test_a_type_and_a_predicate_may_share_a_name(tmp_path: Path) -> None:
    from unified_planning.shortcuts import get_environment

    domain = tmp_path / "domain.pddl"
    problem = tmp_path / "problem.pddl"
    domain.write_text("(define (domain shared) (:requirements :typing) (:types truck place)"
                      " (:predicates (truck ?t - truck) (at ?t - truck ?p - place))"
                      " (:action drive :parameters (?t - truck ?a ?b - place)"
                      " :precondition (and (truck ?t) (at ?t ?a)) :effect (and (not (at ?t ?a)) (at ?t ?b))))")
    problem.write_text("(define (problem p) (:domain shared) (:objects t - truck a b - place)"
                       " (:init (truck t) (at t a)) (:goal (at t b)))")
    assert validate_plan(domain, problem, [("drive", "t", "a", "b")]).valid
    assert get_environment().error_used_name  # the global flag is restored after reading


@pytest.mark.parametrize("domain, problem", [
    pytest.param(*example("gripper", "p01"), id="examples/gripper/p01"),
    benchmark_param("gripper", "prob01"),
])
def test_tamp_solve_validate_reports_the_verdict(domain: Path, problem: Path) -> None:
    run = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(domain), str(problem),
                          "--validate", "--quiet"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "Plan valid (unified-planning): yes" in run.stdout


def test_costs_left_undefined_for_unused_actions(tmp_path: Path) -> None:
    """IPC cost domains define costs only where roads exist; UP declines such tasks unless told."""
    domain = tmp_path / "domain.pddl"
    problem = tmp_path / "problem.pddl"
    domain.write_text("(define (domain toll) (:requirements :typing :action-costs) (:types town)"
                      " (:predicates (at ?t - town) (road ?a ?b - town))"
                      " (:functions (total-cost) - number (toll ?a ?b - town) - number)"
                      " (:action drive :parameters (?a ?b - town) :precondition (and (at ?a) (road ?a ?b))"
                      " :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (toll ?a ?b)))))")
    problem.write_text("(define (problem trip) (:domain toll) (:objects x y z w - town)"
                       " (:init (at x) (road x y) (road y z) (road z w) (= (toll x y) 2) (= (toll y z) 5)"
                       " (= (total-cost) 0)) (:goal (at z)) (:metric minimize (total-cost)))")
    verdict = validate_plan(domain, problem, [("drive", "x", "y"), ("drive", "y", "z")])
    assert verdict.valid and verdict.cost == 7.0
    undefined = validate_plan(domain, problem, [("drive", "x", "y"), ("drive", "y", "z"), ("drive", "z", "w")])
    assert not undefined.valid and "toll(z, w)" in undefined.reason


TRAYS = Path(__file__).resolve().parents[1] / "pddl" / "trays"


def test_attachment_plans_validate_with_external_atoms_left_to_the_attachments() -> None:
    """A trays plan is valid symbolically; a step that repeats a placement is not."""
    domain, problem = TRAYS / "domain.pddl", TRAYS / "tight-3.pddl"
    result = solve(domain, problem)
    assert result.status == "solved"
    verdict = validate_plan(domain, problem, result.plan)
    assert verdict.valid, verdict.reason
    broken = validate_plan(domain, problem, result.plan[:1] + result.plan[:1] + result.plan[1:])
    assert not broken.valid


def test_a_task_unified_planning_cannot_read_is_reported_unchecked_not_invalid() -> None:
    """`either` parameters load here but not in unified-planning: the plan is not called invalid."""
    typing = Path(__file__).resolve().parents[1] / "pddl" / "classical" / "typing"
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(typing / "domain.pddl"),
                           str(typing / "p01.pddl"), "--validate", "-q"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Plan not validated: unified-planning cannot read the task" in done.stdout
