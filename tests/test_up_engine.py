"""The "tamp" unified-planning engine, through real unified-planning."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import tamp  # noqa: F401 - registers the engine
from helpers import benchmark_param, example
from tamp.pddl_cleanup import up_readable_text
from tamp.sexpr import parse_file

# Builds a small problem with UP's Python API, solves it with the engine and validates
# the plan with UP's validator; {imports} decides the order in which tamp and UP load.
ROUND_TRIP = """
import sys
{imports}
from unified_planning.shortcuts import (BoolType, Fluent, InstantaneousAction, Object, OneshotPlanner,
                                        PlanValidator, Problem, UserType, get_environment)
from unified_planning.engines import PlanGenerationResultStatus, ValidationResultStatus

get_environment().credits_stream = None
place = UserType("Place")
at = Fluent("at", BoolType(), p=place)
road = Fluent("road", BoolType(), a=place, b=place)
drive = InstantaneousAction("drive", a=place, b=place)
a, b = drive.parameters
drive.add_precondition(at(a))
drive.add_precondition(road(a, b))
drive.add_effect(at(a), False)
drive.add_effect(at(b), True)
problem = Problem("roads")
problem.add_fluent(at, default_initial_value=False)
problem.add_fluent(road, default_initial_value=False)
problem.add_action(drive)
places = [Object(f"Town {{i}}", place) for i in range(4)]  # spaces: the writer must rename
problem.add_objects(places)
problem.set_initial_value(at(places[0]), True)
for here, there in zip(places, places[1:]):
    problem.set_initial_value(road(here, there), True)
problem.add_goal(at(places[-1]))
with OneshotPlanner(name="tamp") as planner:
    result = planner.solve(problem, timeout=30)
assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING, result
assert [str(step) for step in result.plan.actions] == [
    "drive(Town 0, Town 1)", "drive(Town 1, Town 2)", "drive(Town 2, Town 3)"], result.plan
with PlanValidator(problem_kind=problem.kind, plan_kind=result.plan.kind) as validator:
    assert validator.validate(problem, result.plan).status == ValidationResultStatus.VALID
print("ok")
"""

IMPORT_ORDERS = {
    "tamp first": "import tamp\nassert 'unified_planning' not in sys.modules",
    "environment first": "from unified_planning.shortcuts import get_environment\nget_environment()\nimport tamp",
    "up package first": "import unified_planning\nimport tamp",
    "factory module first": "import unified_planning.engines\nimport tamp",
}


@pytest.mark.parametrize("order", list(IMPORT_ORDERS))
def test_engine_solves_a_python_built_problem_in_any_import_order(order: str) -> None:
    script = ROUND_TRIP.format(imports=IMPORT_ORDERS[order])
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().endswith("ok")


def test_import_tamp_does_not_import_unified_planning() -> None:
    script = textwrap.dedent("""
        import sys, time
        start = time.perf_counter()
        import tamp
        elapsed = time.perf_counter() - start
        assert not any(name.split('.')[0] == 'unified_planning' for name in sys.modules)
        print(elapsed)
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert float(run.stdout) < 0.1  # a few ms normally; generous for a busy machine


def read_task(domain: Path, problem: Path):
    """A PDDL task read by unified-planning (after tamp's cleanup of IPC quirks)."""
    from unified_planning.io import PDDLReader

    return PDDLReader().parse_problem_string(up_readable_text(parse_file(domain)),
                                             up_readable_text(parse_file(problem)))


def read_example(domain: str, problem: str):
    return read_task(*example(domain, problem))


def gripper_task(balls: int):
    """Gripper with many balls, built in unified-planning: blind A* cannot finish it in a second."""
    from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Object, Problem, UserType

    room, ball, hand = UserType("room"), UserType("ball"), UserType("hand")
    robby, at, free, carry = (Fluent("robby", BoolType(), r=room), Fluent("at", BoolType(), b=ball, r=room),
                              Fluent("free", BoolType(), h=hand), Fluent("carry", BoolType(), b=ball, h=hand))
    move = InstantaneousAction("move", a=room, b=room)
    move.add_precondition(robby(move.parameter("a")))
    move.add_effect(robby(move.parameter("a")), False)
    move.add_effect(robby(move.parameter("b")), True)
    pick = InstantaneousAction("pick", b=ball, r=room, h=hand)
    b, r, h = pick.parameters
    pick.add_precondition(at(b, r))
    pick.add_precondition(robby(r))
    pick.add_precondition(free(h))
    pick.add_effect(carry(b, h), True)
    pick.add_effect(at(b, r), False)
    pick.add_effect(free(h), False)
    drop = InstantaneousAction("drop", b=ball, r=room, h=hand)
    b, r, h = drop.parameters
    drop.add_precondition(carry(b, h))
    drop.add_precondition(robby(r))
    drop.add_effect(at(b, r), True)
    drop.add_effect(free(h), True)
    drop.add_effect(carry(b, h), False)
    problem = Problem(f"gripper-{balls}")
    for fluent in (robby, at, free, carry):
        problem.add_fluent(fluent, default_initial_value=False)
    for action in (move, pick, drop):
        problem.add_action(action)
    rooms = [Object("a", room), Object("b", room)]
    hands = [Object("left", hand), Object("right", hand)]
    balls_ = [Object(f"ball{i}", ball) for i in range(balls)]
    problem.add_objects(rooms + hands + balls_)
    problem.set_initial_value(robby(rooms[0]), True)
    for gripper in hands:
        problem.set_initial_value(free(gripper), True)
    for item in balls_:
        problem.set_initial_value(at(item, rooms[0]), True)
        problem.add_goal(at(item, rooms[1]))
    return problem


def solve_with(problem, params: dict | None = None, timeout: float | None = 60):
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    get_environment().credits_stream = None
    with OneshotPlanner(name="tamp", params=params or {}) as planner:
        return planner.solve(problem, timeout=timeout)


def assert_valid(problem, plan, undefined_costs: bool = False) -> None:
    """UP's own validator; it declines tasks with undefined cost values unless its checks are off."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.shortcuts import PlanValidator

    with PlanValidator(name="sequential_plan_validator") as validator:
        validator.skip_checks = undefined_costs
        result = validator.validate(problem, plan)
    assert result.status == ValidationResultStatus.VALID, result


@pytest.mark.parametrize("domain, problem", [
    pytest.param(*example("gripper", "p02"), id="examples/gripper/p02"),
    pytest.param(*example("delivery", "p02"), id="examples/delivery/p02"),
    pytest.param(*example("blocks", "p03"), id="examples/blocks/p03"),
    benchmark_param("gripper", "prob01"), benchmark_param("logistics00", "probLOGISTICS-4-0"),
    benchmark_param("depot", "p01"),
])
def test_engine_solves_a_pddl_task_read_by_up(domain: Path, problem: Path) -> None:
    from unified_planning.engines import PlanGenerationResultStatus

    task = read_task(domain, problem)
    result = solve_with(task)
    assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING
    assert result.engine_name == "tamp"
    assert int(result.metrics["plan_length"]) == len(result.plan.actions)
    assert_valid(task, result.plan)


def test_search_and_heuristic_come_from_params() -> None:
    from unified_planning.engines import PlanGenerationResultStatus

    task = read_example("blocks", "p02")
    result = solve_with(task, {"search": "astar", "heuristic": "hmax"})
    assert result.status == PlanGenerationResultStatus.SOLVED_OPTIMALLY
    assert (result.metrics["search"], result.metrics["heuristic"]) == ("astar", "hmax")
    assert len(result.plan.actions) == 10  # the optimal length of this instance (see its first line)
    greedy = solve_with(task, {"search": "gbfs", "heuristic": "goalcount"})
    assert (greedy.metrics["search"], greedy.metrics["heuristic"]) == ("gbfs", "goalcount")
    assert_valid(task, result.plan)


def test_unknown_params_are_refused() -> None:
    from unified_planning.exceptions import UPUsageError

    with pytest.raises(UPUsageError, match="unknown search"):
        solve_with(read_example("blocks", "p01"), {"search": "bogus"})
    with pytest.raises(UPUsageError, match="unknown option"):
        solve_with(read_example("blocks", "p01"), {"colour": "red"})


def test_unsolvable_problem_is_proven_unsolvable() -> None:
    from unified_planning.engines import PlanGenerationResultStatus
    from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Not, Problem

    light = Fluent("light", BoolType())
    broken = Fluent("broken", BoolType())
    switch_on = InstantaneousAction("switch_on")
    switch_on.add_precondition(Not(broken()))
    switch_on.add_effect(light(), True)
    problem = Problem("dark")
    problem.add_fluent(light, default_initial_value=False)
    problem.add_fluent(broken, default_initial_value=True)
    problem.add_action(switch_on)
    problem.add_goal(light())
    result = solve_with(problem)
    assert result.status == PlanGenerationResultStatus.UNSOLVABLE_PROVEN
    assert result.plan is None


def test_timeout_is_honoured() -> None:
    import time

    from unified_planning.engines import PlanGenerationResultStatus

    task = gripper_task(balls=14)
    start = time.perf_counter()
    result = solve_with(task, {"search": "astar", "heuristic": "blind"}, timeout=0.3)
    elapsed = time.perf_counter() - start
    assert result.status == PlanGenerationResultStatus.TIMEOUT
    assert elapsed < 5


def fetch_problem(universal_goal_check: bool):
    """Negative, disjunctive, equality, existential (and universal) conditions, conditional effects, costs."""
    from unified_planning.shortcuts import (And, BoolType, Equals, Exists, Fluent, Forall, InstantaneousAction,
                                            IntType, MinimizeActionCosts, Not, Object, Or, Problem, UserType,
                                            Variable)

    room, item = UserType("room"), UserType("item")
    at, lit, locked = Fluent("at", BoolType(), r=room), Fluent("lit", BoolType(), r=room), \
        Fluent("locked", BoolType(), r=room)
    door = Fluent("door", BoolType(), a=room, b=room)
    has, key = Fluent("has", BoolType(), i=item), Fluent("key", BoolType(), i=item)
    inside = Fluent("inside", BoolType(), i=item, r=room)
    distance = Fluent("distance", IntType(), a=room, b=room)
    done = Fluent("done", BoolType())

    move = InstantaneousAction("move", a=room, b=room)
    a, b = move.parameters
    move.add_precondition(And(at(a), Not(Equals(a, b)), Not(locked(b)), Or(door(a, b), door(b, a))))
    move.add_effect(at(a), False)
    move.add_effect(at(b), True)
    switch = InstantaneousAction("switch", r=room)
    switch.add_precondition(at(switch.parameter("r")))
    switch.add_effect(lit(switch.parameter("r")), False, condition=lit(switch.parameter("r")))
    switch.add_effect(lit(switch.parameter("r")), True, condition=Not(lit(switch.parameter("r"))))
    unlock = InstantaneousAction("unlock", r=room)
    k = Variable("k", item)
    unlock.add_precondition(And(locked(unlock.parameter("r")), Exists(And(key(k), has(k)), k)))
    unlock.add_effect(locked(unlock.parameter("r")), False)
    pick = InstantaneousAction("pick", i=item, r=room)
    i, r = pick.parameters
    pick.add_precondition(And(at(r), inside(i, r), lit(r)))
    pick.add_effect(has(i), True)
    pick.add_effect(inside(i, r), False)
    finish = InstantaneousAction("finish")
    every = Variable("every", item)
    finish.add_precondition(Forall(has(every), every) if universal_goal_check else Exists(has(every), every))
    finish.add_effect(done(), True)

    problem = Problem("fetch")
    for fluent in (at, lit, locked, door, has, key, inside, done):
        problem.add_fluent(fluent, default_initial_value=False)
    problem.add_fluent(distance, default_initial_value=0)
    for action in (move, switch, unlock, pick, finish):
        problem.add_action(action)
    ra, rb, rc = (Object(name, room) for name in "abc")
    kk, gem = Object("k", item), Object("g", item)
    problem.add_objects([ra, rb, rc, kk, gem])
    for fact in (at(ra), lit(ra), door(ra, rb), door(rb, rc), locked(rc), key(kk), inside(kk, rb), inside(gem, rc)):
        problem.set_initial_value(fact, True)
    problem.set_initial_value(distance(ra, rb), 2)
    problem.set_initial_value(distance(rb, ra), 2)
    problem.set_initial_value(distance(rb, rc), 3)
    problem.set_initial_value(distance(rc, rb), 3)
    problem.add_goal(done())
    problem.add_quality_metric(MinimizeActionCosts(
        {move: distance(a, b), switch: 1, unlock: 1, pick: 1, finish: 1}))
    return problem


def test_adl_and_action_costs() -> None:
    from unified_planning.engines import PlanGenerationResultStatus

    from tamp.up_engine import TampEngine

    problem = fetch_problem(universal_goal_check=False)
    assert TampEngine.supports(problem.kind), problem.kind
    result = solve_with(problem)
    assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING, result
    assert_valid(problem, result.plan)
    assert result.metrics["plan_cost"] == "5"  # a -> b (2), switch, pick the key, finish


def test_universal_preconditions() -> None:
    from unified_planning.engines import PlanGenerationResultStatus

    problem = fetch_problem(universal_goal_check=True)
    result = solve_with(problem)
    assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING, result
    assert_valid(problem, result.plan)
    assert result.metrics["plan_cost"] == "11"  # fetch the key, unlock c, fetch the gem


def test_supported_kind_is_honest() -> None:
    from unified_planning.model import ProblemKind
    from unified_planning.model.problem_kind_versioning import LATEST_PROBLEM_KIND_VERSION

    from tamp.up_engine import TampEngine

    def kind(*features: str) -> ProblemKind:
        return ProblemKind({"ACTION_BASED", *features}, version=LATEST_PROBLEM_KIND_VERSION)

    assert TampEngine.supports(kind("FLAT_TYPING", "NEGATIVE_CONDITIONS", "CONDITIONAL_EFFECTS", "ACTIONS_COST",
                                    "STATIC_FLUENTS_IN_ACTIONS_COST"))
    for unsupported in ("INT_FLUENTS", "REAL_FLUENTS", "CONTINUOUS_TIME", "OBJECT_FLUENTS", "INCREASE_EFFECTS",
                        "FLUENTS_IN_ACTIONS_COST", "TRAJECTORY_CONSTRAINTS", "SIMULATED_EFFECTS",
                        "SIMPLE_NUMERIC_PLANNING", "BOUNDED_TYPES", "STATE_INVARIANTS"):
        assert not TampEngine.supports(kind(unsupported)), unsupported
    assert not TampEngine.supports(ProblemKind({"HIERARCHICAL"}, version=LATEST_PROBLEM_KIND_VERSION))


def test_costs_read_from_pddl_are_accepted_and_fractions_refused(tmp_path: Path) -> None:
    """UP's reader makes every PDDL function real: whole costs work, fractional ones are refused."""
    from unified_planning.engines import PlanGenerationResultStatus
    from unified_planning.io import PDDLReader

    domain = ("(define (domain toll) (:requirements :typing :action-costs) (:types town)"
              " (:predicates (at ?t - town) (road ?a ?b - town))"
              " (:functions (total-cost) - number (toll ?a ?b - town) - number)"
              " (:action drive :parameters (?a ?b - town) :precondition (and (at ?a) (road ?a ?b))"
              " :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (toll ?a ?b)))))")
    problem = ("(define (problem trip) (:domain toll) (:objects x y z - town)"
               " (:init (at x) (road x y) (road y z) (= (toll x y) 2) (= (toll y z) {toll}) (= (total-cost) 0))"
               " (:goal (at z)) (:metric minimize (total-cost)))")
    whole = PDDLReader().parse_problem_string(domain, problem.format(toll="5"))
    result = solve_with(whole)
    assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING
    assert result.metrics["plan_cost"] == "7"
    assert_valid(whole, result.plan, undefined_costs=True)  # (toll x z) etc. are left undefined

    fractional = PDDLReader().parse_problem_string(domain, problem.format(toll="2.5"))
    result = solve_with(fractional)
    assert result.status == PlanGenerationResultStatus.UNSUPPORTED_PROBLEM
    assert "Fractional" in result.log_messages[0].message

    missing = PDDLReader().parse_problem_string(domain, problem.format(toll="5").replace("(= (toll y z) 5)", ""))
    assert solve_with(missing).status == PlanGenerationResultStatus.UNSOLVABLE_PROVEN  # y -> z has no cost
