"""Each supported PDDL requirement is parsed, grounded and solved with a valid plan.

The small domains live in ``pddl/classical/<feature>/``.  Every problem is built so that
mishandling its feature changes the answer: the comment at the top of each problem file
says what the optimum is and what it would become if the feature were ignored or
misread.  So each problem is checked three ways: the default configuration finds a plan
that our task and unified-planning both accept at the cost we report; A* with the
admissible heuristics (blind, hmax) finds the optimum written below; and that optimum is confirmed by a search over
unified-planning's own simulator (which shares nothing with our parser or grounder).
Randomly generated ADL tasks are checked the same way, against that simulator.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import (CLASSICAL, benchmark, assert_valid, feature_files, replay_on_task,
                     up_optimal_cost, up_verdict, without_either)
from tamp.loading import load
from tamp.planner import solve
from tamp.task import Task

# (feature folder, problem, optimal cost) -- derived by hand, see each problem's comment.
OPTIMA: list[tuple[str, str, int]] = [
    ("typing", "p01", 4),
    ("typing", "p02", 5),
    ("typing", "p03", 5),
    ("negative-preconditions", "p01", 3),
    ("negative-preconditions", "p02", 2),
    ("equality", "p01", 2),
    ("equality", "p02", 2),
    ("disjunction", "p01", 3),
    ("disjunction", "p02", 2),
    ("disjunction", "p03", 2),
    ("existential", "p01", 2),
    ("existential", "p02", 2),
    ("universal", "p01", 3),
    ("universal", "p02", 3),
    ("universal", "p03", 5),
    ("universal", "p04", 0),
    ("conditional-effects", "p01", 2),
    ("conditional-effects", "p02", 3),
    ("universal-effects", "p01", 4),
    ("universal-effects", "p02", 3),
    ("action-costs", "p01", 9),
    ("action-costs", "p02", 10),
    ("road-costs", "p01", 9),
    ("road-costs", "p02", 4),
    ("imply", "p01", 2),
    ("imply", "p02", 1),
    ("imply", "p03", 2),
    ("quirks", "p01", 2),
]

# unified-planning 1.3's reader rejects `either`; these are validated on an either-free copy.
NEEDS_EITHER_FREE_COPY = {"typing"}

CASES = [pytest.param(feature, problem, optimum, id=f"{feature}/{problem}")
         for feature, problem, optimum in OPTIMA]


def _files(feature: str, problem: str) -> tuple[Path, Path]:
    return CLASSICAL / feature / "domain.pddl", CLASSICAL / feature / f"{problem}.pddl"


def _validate(feature: str, domain: Path, problem: Path, task: Task, result, tmp_path: Path) -> None:
    if feature in NEEDS_EITHER_FREE_COPY:
        assert replay_on_task(task, result.plan) == result.cost
        verdict = up_verdict(without_either(domain, tmp_path), without_either(problem, tmp_path, domain),
                             result.plan)
        assert verdict.valid, verdict.reason
        assert verdict.cost == result.cost
    else:
        assert_valid(domain, problem, task, result.plan, result.cost)


def test_every_feature_folder_is_covered() -> None:
    """A new folder in pddl/classical must get its optima here (or be a grounding/search fixture)."""
    fixtures = {"unsolvable", "no-ops"}
    folders = {path.name for path in CLASSICAL.iterdir() if (path / "domain.pddl").exists()}
    covered = {feature for feature, _, _ in OPTIMA}
    assert folders - fixtures == covered
    for feature in covered:
        _, problems = feature_files(feature)
        assert {p.stem for p in problems} == {problem for f, problem, _ in OPTIMA if f == feature}


@pytest.mark.parametrize("feature, problem, optimum", CASES)
def test_default_configuration_finds_a_valid_plan(feature: str, problem: str, optimum: int,
                                                  tmp_path: Path) -> None:
    domain_path, problem_path = _files(feature, problem)
    result = solve(domain_path, problem_path)
    assert result.status == "solved"
    assert result.cost is not None and result.cost >= optimum
    assert result.statistics["plan_length"] == len(result.plan)
    task = load(domain_path, problem_path).task
    _validate(feature, domain_path, problem_path, task, result, tmp_path)


@pytest.mark.parametrize("heuristic", ["blind", "hmax"])
@pytest.mark.parametrize("feature, problem, optimum", CASES)
def test_astar_finds_the_optimum(feature: str, problem: str, optimum: int, heuristic: str,
                                 tmp_path: Path) -> None:
    domain_path, problem_path = _files(feature, problem)
    result = solve(domain_path, problem_path, search="astar", heuristic=heuristic)
    assert result.status == "solved"
    assert result.cost == optimum
    task = load(domain_path, problem_path).task
    _validate(feature, domain_path, problem_path, task, result, tmp_path)


@pytest.mark.parametrize("feature, problem, optimum",
                         [case for case in CASES if case.values[0] not in NEEDS_EITHER_FREE_COPY])
def test_optimum_agrees_with_unified_planning(feature: str, problem: str, optimum: int) -> None:
    """The hand-derived optimum is what unified-planning's simulator finds too."""
    assert up_optimal_cost(*_files(feature, problem)) == optimum


# --- typing ---------------------------------------------------------------------------------

def _argument_types(domain: str, problem: str) -> dict[str, set[str]]:
    """Object -> its type and all supertypes, read by Fast Downward's parser."""
    from fast_downward.translate import instantiate
    from tamp import parsing
    from tamp.loading import read_files

    fd_task = parsing.parse_task(*read_files(domain, problem))
    by_type = instantiate.get_objects_by_type(fd_task.objects, fd_task.types)
    types: dict[str, set[str]] = {}
    for kind, names in by_type.items():
        for name in names:
            types.setdefault(name, set()).add(kind)
    return types


@pytest.mark.parametrize("problem", ["p01", "p02", "p03"])
def test_ground_operators_respect_either_and_the_hierarchy(problem: str) -> None:
    """The checks unified-planning cannot make here: which objects each parameter admits."""
    domain_path, problem_path = _files("typing", problem)
    task = load(domain_path, problem_path).task
    types = _argument_types(domain_path, problem_path)
    expected = {"drive": ("vehicle", "place", "place"), "load-crate": ("crate", "truck", "place"),
                "unload": ("cargo", "vehicle", "place")}
    seen_schemas = set()
    for operator in task.operators:
        seen_schemas.add(operator.schema)
        if operator.schema == "load-light":
            assert types[operator.args[0]] & {"parcel", "letter"}, operator.name
            assert "crate" not in types[operator.args[0]], operator.name
            assert "vehicle" in types[operator.args[1]], operator.name
        else:
            for argument, kind in zip(operator.args, expected[operator.schema], strict=True):
                assert kind in types[argument], operator.name
    # Trucks and bikes both drive: the hierarchy reaches two levels below `object`.
    drivers = {op.args[0] for op in task.operators if op.schema == "drive"}
    assert drivers == {"van1", "bike1"}
    assert "hub" in {op.args[1] for op in task.operators if op.schema == "drive"}  # a domain constant


def test_either_parameter_grounds_both_alternatives() -> None:
    domain_path, problem_path = _files("typing", "p02")
    task = load(domain_path, problem_path).task
    loaded = {op.args[0] for op in task.operators if op.schema == "load-light"}
    assert loaded == {"note1", "pack1"}  # a letter and a parcel


def test_unified_planning_rejects_either() -> None:
    """Why the typing plans are validated on an either-free copy (see NEEDS_EITHER_FREE_COPY)."""
    domain_path, problem_path = _files("typing", "p01")
    verdict = up_verdict(domain_path, problem_path, [("drive", "van1", "hub", "market")])
    assert not verdict.valid and "cannot read" in verdict.reason


# --- conditional effects: read in the state before the action --------------------------------

def _fact(task: Task, name: str) -> int:
    return 1 << task.facts.index(name)


def test_toggle_reads_its_conditions_in_the_old_state() -> None:
    task = load(*_files("conditional-effects", "p01")).task
    toggle = next(op for op in task.operators if op.name == "(toggle l1 den)")
    on = _fact(task, "(on l1)")
    assert task.init & on
    off_state = toggle.apply(task.init)
    assert not off_state & on
    assert toggle.apply(off_state) & on


def test_conditional_move_only_when_holding() -> None:
    task = load(*_files("conditional-effects", "p02")).task
    walk = next(op for op in task.operators if op.name == "(walk den study)")
    cat_in_study = _fact(task, "(cat-at study)")
    assert not walk.apply(task.init) & cat_in_study
    grab = next(op for op in task.operators if op.name == "(grab den)")
    assert walk.apply(grab.apply(task.init)) & cat_in_study


# --- action costs ---------------------------------------------------------------------------

def test_constant_action_costs_are_read() -> None:
    task = load(*_files("action-costs", "p01")).task
    costs = {op.schema: op.cost for op in task.operators}
    assert costs == {"fly": 10, "take-train": 3, "get-pass": 0}
    assert task.has_action_costs


def test_costs_from_the_initial_state_are_read() -> None:
    task = load(*_files("road-costs", "p01")).task
    costs = {op.name: op.cost for op in task.operators}
    assert costs["(drive s g)"] == 12 and costs["(drive s x)"] == 4 and costs["(drive y g)"] == 2
    assert costs["(honk s)"] == 1


def test_cheapest_plan_is_not_the_shortest() -> None:
    result = solve(*_files("action-costs", "p01"), search="astar", heuristic="hmax")
    assert result.cost == 9 and len(result.plan) == 4
    assert ("fly", "a", "d") not in result.plan


def test_unit_cost_task_reports_plan_length_as_cost() -> None:
    """Without a metric every step costs 1, and the compiled goal step costs nothing."""
    result = solve(*_files("disjunction", "p03"), search="astar", heuristic="blind")
    assert result.cost == len(result.plan) == 2
    assert not load(*_files("disjunction", "p03")).task.has_action_costs


# --- real IPC quirks ------------------------------------------------------------------------

def test_glued_variables_and_repeated_parameter_names_load() -> None:
    """``(aircraft?a)`` and ``(docked ?x ?x)`` in our own quirks domain."""
    task = load(*_files("quirks", "p01")).task
    # (aircraft?a) was read as (aircraft ?a): only the aircraft taxis and docks.
    assert {op.args[0] for op in task.operators} == {"jet"}
    assert {op.name for op in task.operators} >= {"(taxi jet apron gate)", "(dock jet gate)"}
    assert "(docked jet gate)" in task.facts


@pytest.mark.parametrize("problem", ["probLOGISTICS-4-0", "probLOGISTICS-5-1"])
def test_logistics00_with_a_repeated_predicate_parameter_solves(problem: str) -> None:
    """logistics00 declares ``(in ?obj ?obj)``; it must load, and its plans must validate."""
    domain_path, problem_path = benchmark("logistics00", problem)
    result = solve(domain_path, problem_path)
    assert result.status == "solved"
    assert_valid(domain_path, problem_path, load(domain_path, problem_path).task, result.plan, result.cost)


# --- random ADL tasks: our answer and unified-planning's agree --------------------------------

RANDOM_OBJECTS = {"t1": ["a", "b"], "t2": ["c", "d"]}
RANDOM_PREDICATES = {"p": ["t1"], "q": ["t1", "t2"], "r": ["t2"], "s": []}


def _random_atom(rng, variables: dict[str, list[str]], constants: bool = True) -> str:
    name = rng.choice(list(RANDOM_PREDICATES))
    arguments = []
    for kind in RANDOM_PREDICATES[name]:
        pool = list(variables.get(kind, []))
        if constants or not pool:
            pool += RANDOM_OBJECTS[kind]
        arguments.append(rng.choice(pool))
    return "(" + " ".join([name, *arguments]) + ")"


def _random_condition(rng, variables: dict[str, list[str]], depth: int) -> str:
    """Literals, and/or/imply/not, forall/exists and (in)equalities, nested up to ``depth``."""
    roll = rng.random()
    if depth <= 0 or roll < 0.35:
        atom = _random_atom(rng, variables)
        return atom if rng.random() < 0.7 else f"(not {atom})"
    if roll < 0.5:
        return f"(and {_random_condition(rng, variables, depth - 1)} {_random_condition(rng, variables, depth - 1)})"
    if roll < 0.62:
        return f"(or {_random_condition(rng, variables, depth - 1)} {_random_condition(rng, variables, depth - 1)})"
    if roll < 0.7:
        return f"(imply {_random_condition(rng, variables, depth - 1)} {_random_condition(rng, variables, depth - 1)})"
    if roll < 0.85:
        kind, variable = rng.choice(list(RANDOM_OBJECTS)), f"?v{depth}{rng.randint(0, 9)}"
        inner = {**variables, kind: variables.get(kind, []) + [variable]}
        quantifier = rng.choice(["forall", "exists"])
        return f"({quantifier} ({variable} - {kind}) {_random_condition(rng, inner, depth - 1)})"
    if roll < 0.93:
        kind = rng.choice(list(RANDOM_OBJECTS))
        pool = variables.get(kind, []) + RANDOM_OBJECTS[kind]
        equality = f"(= {rng.choice(pool)} {rng.choice(pool)})"
        return equality if rng.random() < 0.5 else f"(not {equality})"
    return f"(not {_random_condition(rng, variables, depth - 1)})"


def _random_effect(rng, variables: dict[str, list[str]]) -> str:
    parts = []
    for _ in range(rng.randint(1, 3)):
        roll = rng.random()
        atom = _random_atom(rng, variables)
        literal = atom if rng.random() < 0.6 else f"(not {atom})"
        if roll < 0.6:
            parts.append(literal)
        elif roll < 0.8:
            parts.append(f"(when {_random_condition(rng, variables, 1)} {literal})")
        else:
            kind, variable = rng.choice(list(RANDOM_OBJECTS)), f"?w{rng.randint(0, 9)}"
            inner = {**variables, kind: variables.get(kind, []) + [variable]}
            atom = _random_atom(rng, inner, constants=False)
            literal = atom if rng.random() < 0.6 else f"(not {atom})"
            parts.append(f"(forall ({variable} - {kind}) (when {_random_condition(rng, inner, 1)} {literal}))")
    return "(and " + " ".join(parts) + ")"


def random_task(seed: int) -> tuple[str, str]:
    """A small random ADL domain and problem (text), the same for the same seed."""
    import random

    rng = random.Random(seed)
    actions = []
    for number in range(rng.randint(3, 6)):
        parameters, variables = [], {}
        for position in range(rng.randint(0, 2)):
            kind = rng.choice(list(RANDOM_OBJECTS))
            parameters.append(f"?x{position} - {kind}")
            variables.setdefault(kind, []).append(f"?x{position}")
        actions.append(f"  (:action act{number} :parameters ({' '.join(parameters)})\n"
                       f"    :precondition {_random_condition(rng, variables, rng.randint(0, 2))}\n"
                       f"    :effect {_random_effect(rng, variables)})")
    predicates = " ".join("(" + " ".join([name, *(f"?a{i} - {kind}" for i, kind in enumerate(kinds))]) + ")"
                          for name, kinds in RANDOM_PREDICATES.items())
    domain = ("(define (domain random-adl)\n  (:requirements :adl)\n  (:types t1 t2)\n"
              "  (:constants a b - t1 c d - t2)\n"
              f"  (:predicates {predicates})\n" + "\n".join(actions) + ")\n")
    facts = sorted({_random_atom(rng, {}) for _ in range(rng.randint(0, 4))})
    goals = " ".join(_random_condition(rng, {}, rng.randint(0, 1)) for _ in range(rng.randint(2, 3)))
    problem = (f"(define (problem random-adl-{seed})\n  (:domain random-adl)\n"
               f"  (:init {' '.join(facts)})\n  (:goal (and {goals})))\n")
    return domain, problem


def _check_random_task(seed: int, folder: Path) -> None:
    domain_text, problem_text = random_task(seed)
    domain_path, problem_path = folder / "domain.pddl", folder / "problem.pddl"
    domain_path.write_text(domain_text)
    problem_path.write_text(problem_text)
    optimum = up_optimal_cost(domain_path, problem_path)
    optimal = solve(domain_path, problem_path, search="astar", heuristic="blind")
    assert optimal.cost == optimum, (optimal.status, domain_text, problem_text)
    greedy = solve(domain_path, problem_path)
    assert (greedy.status == "solved") == (optimum is not None)
    task = load(domain_path, problem_path).task
    for result in (optimal, greedy):
        if result.status == "solved":
            assert_valid(domain_path, problem_path, task, result.plan, result.cost)


# Most random tasks are unsolvable or solved at once; these seeds (of the first 1040) give
# tasks whose optimum takes 2 or 3 steps.  1 and 12 are solved by the empty plan, 0 and 2
# are unsolvable.  The slow test runs all 1040.
MULTI_STEP_SEEDS = [76, 87, 130, 161, 169, 222, 254, 263, 320, 321, 338, 381, 426, 427, 442, 460,
                    506, 578, 611, 615, 637, 652, 672, 675, 687, 713, 753, 758, 761, 762, 805, 821,
                    934, 937, 976, 1018, 1023, 1034]


@pytest.mark.parametrize("seed", MULTI_STEP_SEEDS + [1, 12, 0, 2])
def test_random_adl_task_agrees_with_unified_planning(seed: int, tmp_path: Path) -> None:
    """Quantifiers, disjunction, imply, equality, conditional and forall effects, mixed at random:
    the optimum matches unified-planning's simulator and every plan validates."""
    _check_random_task(seed, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1040))
def test_many_random_adl_tasks_agree_with_unified_planning(seed: int, tmp_path: Path) -> None:
    _check_random_task(seed, tmp_path)
