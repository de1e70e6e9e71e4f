"""Shared helpers for the planner-core tests: where the PDDL is, and independent checks.

Every plan a test accepts is checked twice, by two routes that share nothing with the
search: replayed on our ground ``Task`` (catches a search that returns a sequence its own
model rejects) and replayed by unified-planning's reader and validator on the original
files (``tamp.validation``; catches grounding or parsing that got the PDDL semantics
wrong).  Optimal costs come from a uniform-cost search over unified-planning's own
simulator, so they are independent of our parser, grounder and search alike.
"""

from __future__ import annotations

import contextlib
import heapq
import io
import itertools
import warnings
from collections import deque
from pathlib import Path

from tamp.grounding import GOAL_ACTION
from tamp.sexpr import Block, Word, parse_file, to_text
from tamp.task import Operator, Task

REPO = Path(__file__).resolve().parents[1]


def run_tamp_in_process(*args: str | Path) -> tuple[int, str]:
    """``tamp ARGS`` in this process (the real argument parser and commands): (exit code, stdout and
    stderr as one text).  Only SystemExit may end it: any other exception fails the test."""
    from cli.main import main

    output = io.StringIO()
    with contextlib.redirect_stdout(output), contextlib.redirect_stderr(output):
        try:
            main([str(arg) for arg in args])
        except SystemExit as ended:
            code = ended.code
        else:
            raise AssertionError("cli.main.main returned instead of exiting with a code")
    return (code if isinstance(code, int) else 0 if code is None else 1), output.getvalue()
CLASSICAL = REPO / "pddl" / "classical"
# Small IPC-style domains the project ships (blocks, gripper, delivery): the default set.
EXAMPLES = CLASSICAL / "examples"

# The IPC classical benchmark set is optional and lives outside the project: tests/conftest.py
# sets it from --benchmarks DIR or $TAMP_BENCHMARKS (use_benchmarks).  Until then BENCHMARKS
# names a placeholder folder that does not exist, so that a test that reaches for the set
# anyway fails with a path that says what is missing (conftest reports that as a skip).
BENCHMARKS_VARIABLE = "TAMP_BENCHMARKS"
BENCHMARKS_NOT_GIVEN = REPO / "benchmarks-not-given"
MISSING_BENCHMARKS = (f"needs the IPC classical benchmark set (<domain>/domain.pddl and its problems: blocks, "
                      f"depot, gripper, logistics00, ...), which was not given: run pytest with --benchmarks DIR "
                      f"or set {BENCHMARKS_VARIABLE}=DIR")
BENCHMARKS = BENCHMARKS_NOT_GIVEN

# The RA-L 2018 TAMP benchmark scenes (Lagriffoul et al.: problem1 hanoi, problem2 blocksworld,
# problem3 clutter, XML and OBJ files) are optional in the same way: --rss2018 DIR or $TAMP_RSS2018,
# set by tests/conftest.py (use_rss2018); the tests marked ``rss2018`` skip, saying so, without them.
RSS2018_VARIABLE = "TAMP_RSS2018"
MISSING_RSS2018 = (f"needs the RA-L 2018 TAMP benchmark scenes (problem1/hanoi_xml/hanoi3.xml, problem2/..., "
                   f"problem3/clutter.xml and their meshes), which were not given: run pytest with --rss2018 DIR "
                   f"or set {RSS2018_VARIABLE}=DIR")
RSS2018: Path | None = None

Step = tuple[str, ...]


def use_benchmarks(folder: Path) -> None:
    """Point BENCHMARKS at the given set (before the test modules import it)."""
    global BENCHMARKS
    BENCHMARKS = Path(folder)


def benchmarks_given() -> bool:
    return BENCHMARKS != BENCHMARKS_NOT_GIVEN


def use_rss2018(folder: Path) -> None:
    """Point RSS2018 at the given copy of the RA-L 2018 benchmark scenes."""
    global RSS2018
    RSS2018 = Path(folder)


def rss2018_file(relative: str) -> Path:
    """A file of the RA-L 2018 benchmark scenes (``problem1/hanoi_xml/hanoi3.xml``); inside a
    test, skips it with the reason when the scenes were not given or lack the file."""
    import pytest

    if RSS2018 is None:
        pytest.skip(MISSING_RSS2018)
    path = RSS2018 / relative
    if not path.exists():
        pytest.skip(f"the RA-L 2018 benchmark scenes {RSS2018} have no {path}")
    return path


def feature_files(feature: str) -> tuple[Path, list[Path]]:
    """The domain of ``pddl/classical/<feature>`` and its problems ``p*.pddl``, in name order."""
    folder = CLASSICAL / feature
    return folder / "domain.pddl", sorted(folder.glob("p*.pddl"))


def example(domain: str, problem: str) -> tuple[Path, Path]:
    """A shipped example: ``pddl/classical/examples/<domain>/domain.pddl`` and ``<problem>.pddl``."""
    return EXAMPLES / domain / "domain.pddl", EXAMPLES / domain / f"{problem}.pddl"


def benchmark(domain: str, problem: str) -> tuple[Path, Path]:
    """A domain and problem (file stem) of the benchmark set; inside a test, skips it with the
    reason when the set was not given or lacks these files."""
    import pytest

    if not benchmarks_given():
        pytest.skip(MISSING_BENCHMARKS)
    paths = BENCHMARKS / domain / "domain.pddl", BENCHMARKS / domain / f"{problem}.pddl"
    missing = [str(path) for path in paths if not path.is_file()]
    if missing:
        pytest.skip(f"the benchmark set {BENCHMARKS} has no {', '.join(missing)}")
    return paths


def benchmark_param(domain: str, problem: str, *values: object, id: str | None = None):
    """``pytest.param(domain_path, problem_path, *values)`` for a benchmark problem, marked
    ``benchmarks`` (skipped without the set)."""
    import pytest

    paths = BENCHMARKS / domain / "domain.pddl", BENCHMARKS / domain / f"{problem}.pddl"
    return pytest.param(*paths, *values, marks=pytest.mark.benchmarks, id=id or f"{domain}/{problem}")


def replay_on_task(task: Task, steps: list[Step]) -> int:
    """Apply the named steps to ``task``; return the plan cost, or fail naming the first bad step.

    Several operators may share a name (Fast Downward splits a disjunctive or existential
    precondition into one operator per case), so a step may use any applicable operator of
    its name.  A compiled ``(__goal)`` step, which plans do not show, is taken at the end.
    """
    by_name: dict[Step, list[Operator]] = {}
    for operator in task.operators:
        by_name.setdefault((operator.schema, *operator.args), []).append(operator)
    state = task.init
    cost = 0
    for number, step in enumerate(steps, start=1):
        candidates = by_name.get(tuple(step))
        assert candidates, f"step {number} {step}: no ground operator of that name"
        operator = next((op for op in candidates if op.applicable(state)), None)
        assert operator is not None, f"step {number} {step}: not applicable"
        state = operator.apply(state)
        cost += operator.cost
    if not task.is_goal(state):
        finish = next((op for op in by_name.get((GOAL_ACTION,), []) if op.applicable(state)), None)
        assert finish is not None, f"the plan ends in a non-goal state: {task.fact_names(state)}"
        state = finish.apply(state)
        cost += finish.cost
    assert task.is_goal(state)
    return cost


def up_verdict(domain: Path, problem: Path, steps: list[Step]):
    """unified-planning's verdict on the plan (``tamp.validation.Verdict``)."""
    from tamp.validation import validate_plan
    return validate_plan(domain, problem, steps)


def assert_valid(domain: Path, problem: Path, task: Task, steps: list[Step], cost: int | None) -> None:
    """The plan reaches the goal on our task and in unified-planning, at the cost we report."""
    assert replay_on_task(task, steps) == cost
    verdict = up_verdict(domain, problem, steps)
    assert verdict.valid, verdict.reason
    assert verdict.cost == cost, f"unified-planning prices the plan at {verdict.cost}, we said {cost}"


def without_either(path: Path, folder: Path, domain: Path | None = None) -> Path:
    """A copy of ``path`` with every ``(either a b ...)`` type replaced by the nearest common supertype.

    unified-planning 1.3's reader rejects ``either``; this copy lets it check everything
    about a plan except the ``either`` restrictions themselves, which the typing tests
    check directly on the ground operators.  ``domain`` gives the type hierarchy when
    ``path`` is a problem.
    """
    parents = _type_parents(parse_file(domain or path))

    def ancestors(kind: str) -> list[str]:
        chain = [kind]
        while chain[-1] in parents:
            chain.append(parents[chain[-1]])
        return chain + ["object"]

    def rewrite(item: object) -> object:
        if isinstance(item, list):
            if item and item[0] in ("forall", "exists") and len(item) == 3:
                split = _split_either_variables(item)
                if split is not None:
                    return rewrite(split)
            if item and item[0] == "either":
                others = [set(ancestors(str(kind))) for kind in item[2:]]
                common = next(kind for kind in ancestors(str(item[1])) if all(kind in s for s in others))
                return Word(common, item.where)
            block = Block(item.where)
            block.extend(rewrite(part) for part in item)
            return block
        return item

    target = folder / path.name
    target.write_text(to_text(rewrite(parse_file(path))) + "\n")
    return target


def _split_either_variables(quantifier: Block) -> Block | None:
    """``(forall (?x - (either a b)) F)`` -> ``(and (forall (?x - a) F) (forall (?x - b) F))``, ``exists`` with ``or``.

    Loosening a quantified variable's type would change the formula, so it is split instead.
    """
    head, variables, body = quantifier
    for position, kind in enumerate(variables):
        if isinstance(kind, list) and kind and kind[0] == "either":
            junctor = Block(quantifier.where)
            junctor.append(Word("and" if head == "forall" else "or", quantifier.where))
            for alternative in kind[1:]:
                narrowed = Block(variables.where)
                narrowed.extend(variables[:position] + [alternative] + variables[position + 1:])
                part = Block(quantifier.where)
                part.extend([head, narrowed, body])
                junctor.append(part)
            return junctor
    return None


def _type_parents(domain: Block) -> dict[str, str]:
    section = next((part for part in domain if isinstance(part, list) and part and part[0] == ":types"), [])
    parents: dict[str, str] = {}
    pending: list[str] = []
    words = list(section[1:])
    position = 0
    while position < len(words):
        if words[position] == "-":
            for name in pending:
                parents[str(name)] = str(words[position + 1])
            pending = []
            position += 2
        else:
            pending.append(words[position])
            position += 1
    return parents


def up_optimal_cost(domain: Path, problem: Path, max_states: int = 50_000) -> int | None:
    """The optimal plan cost by uniform-cost search over unified-planning's own simulator.

    Nothing of ours is involved but ``tamp.validation``'s file reading (which only smooths
    over UP's grammar).  Cost is the problem's action-cost metric, or plan length without
    one.  None when the problem is unsolvable.
    """
    from unified_planning.engines.sequential_simulator import (UPSequentialSimulator,
                                                               evaluate_quality_metric)
    from tamp.validation import read_up_problem

    up_problem = read_up_problem(domain, problem)
    metric = up_problem.quality_metrics[0] if up_problem.quality_metrics else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # undefined road lengths of absent roads: see tamp.validation
        simulator = UPSequentialSimulator(up_problem, error_on_failed_checks=False)
        initial = simulator.get_initial_state()
        tiebreak = itertools.count()
        queue = [(0, next(tiebreak), initial)]
        best = {initial: 0}
        while queue:
            g, _, state = heapq.heappop(queue)
            if g > best[state]:
                continue
            if simulator.is_goal(state):
                return int(g)
            assert len(best) < max_states, "too many states for an independent optimum"
            for action, parameters in simulator.get_applicable_actions(state):
                child = simulator.apply(state, action, parameters)
                if child is None:
                    continue
                step = 1 if metric is None else evaluate_quality_metric(
                    simulator, metric, 0, state, action, parameters, child)
                if g + step < best.get(child, float("inf")):
                    best[child] = g + step
                    heapq.heappush(queue, (g + step, next(tiebreak), child))
    return None


def task_optimal_cost(task: Task) -> int | None:
    """The optimal cost by uniform-cost search over our ground task, independent of ``tamp.search``."""
    tiebreak = itertools.count()
    queue = [(0, next(tiebreak), task.init)]
    best = {task.init: 0}
    while queue:
        g, _, state = heapq.heappop(queue)
        if g > best[state]:
            continue
        if task.is_goal(state):
            return g
        for operator in task.operators:
            if operator.applicable(state):
                child = operator.apply(state)
                if g + operator.cost < best.get(child, float("inf")):
                    best[child] = g + operator.cost
                    heapq.heappush(queue, (g + operator.cost, next(tiebreak), child))
    return None


def reachable_states(task: Task) -> int:
    """How many states are reachable from the initial state (breadth-first, every operator)."""
    seen = {task.init}
    frontier = deque([task.init])
    while frontier:
        state = frontier.popleft()
        for operator in task.operators:
            if operator.applicable(state):
                child = operator.apply(state)
                if child not in seen:
                    seen.add(child)
                    frontier.append(child)
    return len(seen)
