"""hadd, hmax and hFF (tamp/heuristics/relaxation.py, and its numpy exploration in
tamp/heuristics/vectorized.py) against a plain reference: a heap-based Dijkstra over the
relaxed operators, written here from the definitions, that explores every reachable fact.

The fast versions stop at the last goal fact, pack counters into integers, or work level by
level with arrays; none of that may change a value, a supporter (hFF's relaxed plan) or a
preferred operator.  Ties between supporters of equal cost go to the first one to reach the
fact, reading facts of equal cost first-in first-out, as the heap's counter does here."""

from __future__ import annotations

import heapq
import itertools
import math
import random
from pathlib import Path

import pytest

import helpers
from tamp.heuristics import relaxation
from tamp.heuristics.relaxation import AdditiveHeuristic, FFHeuristic, MaxHeuristic
from tamp.loading import load
from tamp.task import Task, bits

SHIPPED = [
    helpers.example("blocks", "p03"), helpers.example("gripper", "p03"), helpers.example("delivery", "p03"),
    *[(helpers.CLASSICAL / feature / "domain.pddl", helpers.CLASSICAL / feature / "p02.pddl")
      for feature in ("action-costs", "conditional-effects", "road-costs", "negative-preconditions",
                      "universal-effects")],
]
BENCHMARK = [helpers.benchmark_param("depot", "p05"), helpers.benchmark_param("satellite", "p05-pfile5"),
             helpers.benchmark_param("visitall-sat11", "problem12")]


def reference(task: Task, state: int, targets: tuple[int, ...], combine: str
              ) -> tuple[dict[int, float], dict[int, tuple[tuple[int, ...], int]]]:
    """Every reachable fact's relaxed cost (sum or max of the preconditions' costs plus the
    operator's) and its supporter: (preconditions, operator index) of the first operator to
    reach it at that cost."""
    relaxed = []  # (preconditions, added facts, cost, operator index), in the operators' order
    for operator in task.operators:
        if operator.add_facts:
            relaxed.append((tuple(operator.pre_facts), operator.add_facts, operator.cost, operator.index))
        for effect in operator.conditional:
            if effect.add_facts:
                pre = tuple(sorted(set(operator.pre_facts) | set(effect.pre_facts)))
                relaxed.append((pre, effect.add_facts, operator.cost, operator.index))
    watching: dict[int, list[int]] = {}
    for number, (pre, _, _, _) in enumerate(relaxed):
        for fact in pre:
            watching.setdefault(fact, []).append(number)
    cost: dict[int, float] = {}
    supporter: dict[int, tuple[tuple[int, ...], int]] = {}
    tick = itertools.count()
    heap: list[tuple[float, int, int]] = []

    def reach(fact: int, value: float, by: int | None) -> None:
        if value < cost.get(fact, math.inf):
            cost[fact] = value
            if by is not None:
                supporter[fact] = (relaxed[by][0], relaxed[by][3])
            heapq.heappush(heap, (value, next(tick), fact))

    for fact in bits(state):
        reach(fact, 0, None)
    for number, (pre, added, price, _) in enumerate(relaxed):
        if not pre:
            for fact in added:
                reach(fact, price, number)
    missing = [len(pre) for pre, _, _, _ in relaxed]
    gathered = [0.0] * len(relaxed)
    done: set[int] = set()
    while heap:
        value, _, fact = heapq.heappop(heap)
        if fact in done or value != cost[fact]:
            continue
        done.add(fact)
        for number in watching.get(fact, ()):
            gathered[number] = max(gathered[number], value) if combine == "max" else gathered[number] + value
            missing[number] -= 1
            if not missing[number]:
                for added in relaxed[number][1]:
                    reach(added, gathered[number] + relaxed[number][2], number)
    return cost, supporter


def reference_ff(task: Task, state: int, targets: tuple[int, ...]) -> tuple[float, list[int]]:
    """hFF's value and preferred operators' indices from the reference's supporters."""
    cost, supporter = reference(task, state, targets, "sum")
    if any(target not in cost for target in targets):
        return math.inf, []
    chosen: set[int] = set()
    stack = [fact for fact in targets if not state >> fact & 1]
    seen: set[int] = set()
    while stack:
        fact = stack.pop()
        if fact in seen:
            continue
        seen.add(fact)
        pre, operator = supporter[fact]
        chosen.add(operator)
        stack.extend(p for p in pre if not state >> p & 1)
    value = sum(task.operators[index].cost for index in chosen)
    return float(value), [index for index in sorted(chosen) if task.operators[index].applicable(state)]


def walk_states(task: Task, count: int, seed: int = 0) -> list[int]:
    """States along random walks from the initial state (a walk restarts at a dead end)."""
    generator = random.Random(seed)
    states, state = [task.init], task.init
    while len(states) < count:
        applicable = [operator for operator in task.operators if operator.applicable(state)]
        state = generator.choice(applicable).apply(state) if applicable else task.init
        states.append(state)
    return states


def check_task(domain: Path, problem: Path, vectorized: bool, monkeypatch: pytest.MonkeyPatch, count: int) -> None:
    if vectorized:
        monkeypatch.setattr(relaxation, "VECTORIZED_MIN_OPERATORS", 0)
    task = load(domain, problem).task
    ff, additive, maximum = FFHeuristic(task), AdditiveHeuristic(task), MaxHeuristic(task)
    if vectorized:
        assert (ff.vectorized is not None) == (min(operator.cost for operator in task.operators) > 0)
    generator = random.Random(1)
    for state in walk_states(task, count):
        goals = task.goal_facts
        value, preferred = ff(state)
        assert (value, [operator.index for operator in preferred or ()]) == reference_ff(task, state, goals)
        costs, _ = reference(task, state, goals, "sum")
        assert additive(state)[0] == (sum(costs.get(goal, math.inf) for goal in goals))
        costs, _ = reference(task, state, goals, "max")
        assert maximum(state)[0] == max((costs.get(goal, math.inf) for goal in goals), default=0)
        # Other targets, as the landmark count asks for (towards the landmarks due).
        targets = tuple(sorted(generator.sample(range(len(task.facts)), min(3, len(task.facts)))))
        value, preferred = ff.towards(state, targets)
        expected_value, expected_preferred = reference_ff(task, state, targets)
        assert value == expected_value
        if value != math.inf:
            assert [operator.index for operator in preferred] == expected_preferred


@pytest.mark.parametrize("vectorized", [False, True], ids=["python", "numpy"])
@pytest.mark.parametrize("domain, problem", SHIPPED, ids=lambda path: path.parent.name if path.stem == "domain" else path.stem)
def test_relaxation_heuristics_agree_with_the_reference_on_shipped_tasks(
        domain: Path, problem: Path, vectorized: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    check_task(domain, problem, vectorized, monkeypatch, 40)


@pytest.mark.parametrize("vectorized", [False, True], ids=["python", "numpy"])
@pytest.mark.parametrize("domain, problem", BENCHMARK)
def test_relaxation_heuristics_agree_with_the_reference_on_ipc_tasks(
        domain: Path, problem: Path, vectorized: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    check_task(domain, problem, vectorized, monkeypatch, 25)


def test_small_tasks_do_not_import_numpy_for_the_relaxation() -> None:
    """Start-up: numpy is imported only for a task above VECTORIZED_MIN_OPERATORS."""
    import subprocess
    import sys

    code = ("import sys; from tamp.loading import load; from tamp.heuristics.relaxation import FFHeuristic; "
            f"FFHeuristic(load({str(SHIPPED[0][0])!r}, {str(SHIPPED[0][1])!r}).task); print('numpy' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                            cwd=helpers.REPO)
    assert result.stdout.strip() == "False"


def test_the_speed_script_times_both_explorations_and_finds_them_equal(capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("relaxation_speed", helpers.REPO / "scripts" / "relaxation_speed.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    domain, problem = SHIPPED[1]
    saved = sys.argv
    sys.argv = ["relaxation_speed.py", str(domain), str(problem), "--states", "20", "--rounds", "1"]
    try:
        script.main()
    finally:
        sys.argv = saved
    row = capsys.readouterr().out.splitlines()[-1]
    assert row.startswith("gripper/p03") and row.endswith("yes")
