"""Our grounding yields exactly the reachable ground actions of an independent reference.

The reference is unified-planning's own grounding (``GrounderHelper``: every type-correct
substitution, simplified, with statically false ones pruned), filtered by a relaxed
reachability fixpoint written here: starting from the initial state, an action is
reachable when its precondition holds with every reached atom true and negative fluent
literals ignored (static atoms are evaluated exactly), and its add effects whose
conditions hold that way are reached in turn.  Nothing of Fast Downward is involved.

Two differences are legitimate and accounted for explicitly:

* no-ops: Fast Downward drops a reachable action none of whose effects can ever change a
  state (every effect's condition is impossible, or it only deletes atoms that are never
  true); ``keep_no_ops=True`` keeps them, and the reference lists them;
* repeated names: Fast Downward splits a disjunctive or existential precondition into one
  operator per case, all named as the action; such a name may appear more than once.
  And a goal that is not a conjunction of literals becomes an extra ``(__goal)`` action
  (split in the same way).
"""

from __future__ import annotations

import itertools
import subprocess
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest

from helpers import CLASSICAL, REPO, benchmark
from tamp.grounding import GOAL_ACTION
from tamp.loading import load
from tamp.task import Task

Name = tuple[str, ...]


@dataclass
class Reference:
    reachable: set[Name]  # reachable ground actions, no-ops included
    no_ops: set[Name]  # the reachable ones that can change no state
    splittable: set[str]  # schemas whose precondition Fast Downward may split into cases
    goal_splits: bool  # the goal is no conjunction of literals (once foralls are expanded)


def _grounder_helper_class():
    from unified_planning.engines.compilers.grounder import GrounderHelper

    class FixedGrounderHelper(GrounderHelper):
        """UP 1.3's parameter pruning removes an object once per static precondition it
        fails, and raises ``ValueError: list.remove(x)`` when it fails two (miconic,
        satellite, logistics00).  Same pruning, each object removed at most once."""

        def _purge_items_list(self, items_list, params, conds):
            manager = self._problem.environment.expression_manager
            result = []
            for param, objects in zip(params, items_list):
                kept = list(objects)
                for condition in conds:
                    position = next((i for i, arg in enumerate(condition.args)
                                     if arg == manager.ParameterExp(param)), -1)
                    if position != -1:
                        valid = self._bool_static_fluent_valid_parameters(condition, position)
                        kept = [obj for obj in kept if obj in valid]
                result.append(kept)
            return result

    return FixedGrounderHelper


class _Relaxed:
    """Relaxed truth of unified-planning conditions, given the atoms reached so far."""

    def __init__(self, problem) -> None:
        self.problem = problem
        self.static = set(problem.get_static_fluents())
        self.initial = {atom for atom, value in problem.initial_values.items()
                        if value.is_bool_constant() and value.bool_constant_value()}
        self.reached = {atom for atom in self.initial if atom.fluent() not in self.static}

    def holds(self, node, positive: bool = True) -> bool:
        if node.is_bool_constant():
            return node.bool_constant_value() == positive
        if node.is_fluent_exp():
            if node.fluent() in self.static:
                return (node in self.initial) == positive
            return node in self.reached if positive else True  # the relaxation drops negative literals
        if node.is_not():
            return self.holds(node.arg(0), not positive)
        if node.is_and() or node.is_or():
            conjunctive = node.is_and() == positive
            parts = (self.holds(part, positive) for part in node.args)
            return all(parts) if conjunctive else any(parts)
        if node.is_implies():  # a -> b is (not a) or b
            left, right = node.args
            if positive:
                return self.holds(left, False) or self.holds(right, True)
            return self.holds(left, True) and self.holds(right, False)
        if node.is_equals():
            left, right = node.args
            return (left == right) == positive
        if node.is_exists() or node.is_forall():
            body = node.arg(0)
            domains = [list(self.problem.objects(variable.type)) for variable in node.variables()]
            instances = (body.substitute(dict(zip(node.variables(), values)))
                         for values in itertools.product(*domains))
            conjunctive = node.is_forall() == positive
            parts = (self.holds(instance.simplify(), positive) for instance in instances)
            return all(parts) if conjunctive else any(parts)
        raise NotImplementedError(f"relaxed truth of {node}")


def _effect_parts(problem, effect) -> list[tuple]:
    """``effect`` as (atom, value, condition) triples, its ``forall`` variables (if any) replaced
    by every object combination; numeric effects (action costs) are left out."""
    variables = list(effect.forall) if effect.is_forall() else []
    parts = []
    for values in itertools.product(*(list(problem.objects(v.type)) for v in variables)):
        mapping = dict(zip(variables, values))
        fluent, value, condition = effect.fluent, effect.value, effect.condition
        if mapping:
            fluent, value, condition = (node.substitute(mapping).simplify() for node in (fluent, value, condition))
        if fluent.type.is_bool_type():
            parts.append((fluent, value, condition))
    return parts


def _splits(node) -> bool:
    """Whether Fast Downward's normalisation may make several operators of one action."""
    if node.is_or() or node.is_exists() or node.is_implies():
        return True
    if node.is_not():
        inner = node.arg(0)
        return inner.is_and() or inner.is_forall() or _splits(inner)
    return any(_splits(part) for part in node.args)


def reference(domain: Path, problem: Path) -> Reference:
    from tamp.validation import read_up_problem

    up_problem = read_up_problem(domain, problem)
    helper = _grounder_helper_class()(up_problem)
    ground: list[tuple[Name, list, list]] = []
    for action, parameters, grounded in helper.get_grounded_actions():
        if grounded is None:  # UP found it statically impossible or effect-free
            continue
        name = (action.name.lower(), *(str(p.object().name).lower() for p in parameters))
        effects = [part for effect in grounded.effects for part in _effect_parts(up_problem, effect)]
        ground.append((name, list(grounded.preconditions), effects))

    relaxed = _Relaxed(up_problem)
    reachable: set[int] = set()
    changed = True
    while changed:
        changed = False
        for number, (_, preconditions, effects) in enumerate(ground):
            if number not in reachable:
                if not all(relaxed.holds(condition) for condition in preconditions):
                    continue
                reachable.add(number)
                changed = True
            for fluent, value, condition in effects:
                if value.is_true() and fluent not in relaxed.reached and relaxed.holds(condition):
                    relaxed.reached.add(fluent)
                    changed = True

    def changes_something(effects: list) -> bool:
        for fluent, value, condition in effects:
            if not relaxed.holds(condition):
                continue  # this effect can never fire
            if value.is_true() or fluent in relaxed.reached:
                return True  # an add, or a delete of an atom that can be true
        return False

    names = {ground[n][0] for n in reachable}
    no_ops = {ground[n][0] for n in reachable if not changes_something(ground[n][2])}
    splittable = {action.name.lower() for action in up_problem.actions
                  if any(_splits(condition) for condition in action.preconditions)}
    goal_splits = any(_splits(goal) for goal in up_problem.goals)
    return Reference(names, no_ops, splittable, goal_splits)


def _our_names(task: Task) -> Counter:
    return Counter((operator.schema, *operator.args) for operator in task.operators)


BENCHMARK_CASES = [
    ("blocks", "probBLOCKS-4-0"), ("blocks", "probBLOCKS-4-1"), ("blocks", "probBLOCKS-5-0"),
    ("gripper", "prob01"), ("miconic", "s1-0"), ("miconic", "s2-0"), ("depot", "p01"),
    ("rovers", "p01"), ("satellite", "p01-pfile1"), ("logistics00", "probLOGISTICS-4-0"),
]
FEATURE_CASES = [
    (folder.name, problem.stem) for folder in sorted(CLASSICAL.iterdir()) if (folder / "domain.pddl").exists()
    for problem in sorted(folder.glob("p*.pddl"))
    if folder.name != "typing"  # unified-planning cannot read `either`; see test_requirements
]


def _paths(base: Path, domain: str, problem: str) -> tuple[Path, Path]:
    return base / domain / "domain.pddl", base / domain / f"{problem}.pddl"


def _check_against_reference(domain_path: Path, problem_path: Path) -> Reference:
    expected = reference(domain_path, problem_path)
    ours = _our_names(load(domain_path, problem_path).task)
    goal_actions = ours.pop((GOAL_ACTION,), 0)
    assert (goal_actions > 0) == expected.goal_splits  # one per case of a split goal
    missing = expected.reachable - expected.no_ops - set(ours)
    extra = set(ours) - (expected.reachable - expected.no_ops)
    assert not missing and not extra, f"missing {sorted(missing)[:5]}, extra {sorted(extra)[:5]}"
    repeated = {name for name, count in ours.items() if count > 1}
    assert {name[0] for name in repeated} <= expected.splittable, sorted(repeated)[:5]
    return expected


@pytest.mark.parametrize("domain, problem", BENCHMARK_CASES, ids=[f"{d}/{p}" for d, p in BENCHMARK_CASES])
def test_benchmark_grounding_matches_reference(domain: str, problem: str) -> None:
    expected = _check_against_reference(*benchmark(domain, problem))
    assert expected.reachable  # a reference that finds nothing would agree with an empty grounding


@pytest.mark.parametrize("domain, problem", FEATURE_CASES, ids=[f"{d}/{p}" for d, p in FEATURE_CASES])
def test_feature_grounding_matches_reference(domain: str, problem: str) -> None:
    _check_against_reference(*_paths(CLASSICAL, domain, problem))


@pytest.mark.parametrize("domain, problem", [("blocks", "probBLOCKS-4-0"), ("gripper", "prob01"),
                                             ("miconic", "s1-0"), ("rovers", "p01")])
def test_benchmark_ground_action_counts(domain: str, problem: str) -> None:
    """Counts, spelled out: these STRIPS tasks have neither no-ops nor split actions."""
    domain_path, problem_path = benchmark(domain, problem)
    expected = reference(domain_path, problem_path)
    assert not expected.no_ops
    assert len(load(domain_path, problem_path).task.operators) == len(expected.reachable)


def test_no_ops_are_dropped_and_kept_on_request() -> None:
    from tamp import grounding, parsing
    from tamp.loading import read_files

    domain_path, problem_path = _paths(CLASSICAL, "no-ops", "p01")
    expected = reference(domain_path, problem_path)
    assert expected.no_ops == {("clean", "hall"), ("wave",), ("rest",)}
    assert expected.reachable == {("go", "kitchen", "hall"), ("go", "hall", "kitchen"),
                                  ("clean", "kitchen"), ("clean", "hall"), ("wave",), ("rest",)}
    assert set(_our_names(load(domain_path, problem_path).task)) == expected.reachable - expected.no_ops

    fd_task = parsing.parse_task(*read_files(domain_path, problem_path))
    grounding.prepare(fd_task)
    kept = grounding.ground(fd_task, keep_no_ops=True)
    assert set(_our_names(kept)) == expected.reachable


def test_written_out_translator_defaults_are_the_translators() -> None:
    """``tamp.parsing.TRANSLATOR_DEFAULTS`` spares a run the translator's argument parser; they
    must stay what that parser gives (update them with the translator)."""
    from tamp import parsing

    assert parsing.TRANSLATOR_DEFAULTS == vars(parsing._translator_defaults())
    parsing.use_translator_options(True)
    from fast_downward.translate import options

    assert vars(options.options) == {**parsing.TRANSLATOR_DEFAULTS, "keep_no_ops": True}
    # An option the list lacks (as a newer translator's would be) comes from the translator's parser.
    fewer = parsing._TranslatorOptions(**{name: value for name, value in parsing.TRANSLATOR_DEFAULTS.items()
                                          if name != "layer_strategy"})
    assert fewer.layer_strategy == "min"
    with pytest.raises(AttributeError):
        fewer.no_such_option  # noqa: B018


def test_action_without_effects_loads_in_a_fresh_process() -> None:
    """Fast Downward's parser asks its global options about effect-free actions like (rest);
    a new process has none set until grounding, which once made ``tamp solve`` crash."""
    domain_path, problem_path = _paths(CLASSICAL, "no-ops", "p01")
    completed = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(domain_path), str(problem_path),
                                "--quiet"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert "(clean kitchen)" in completed.stdout


def test_split_preconditions_give_operators_of_one_name() -> None:
    """``pass`` has a three-way disjunction: with all three true, one name, three operators."""
    domain_path, problem_path = _paths(CLASSICAL, "disjunction", "p02")
    ours = _our_names(load(domain_path, problem_path).task)
    assert max(ours.values()) > 1
    assert {name[0] for name, count in ours.items() if count > 1} == {"pass"}


def test_compiled_goal_costs_nothing() -> None:
    task = load(*_paths(CLASSICAL, "existential", "p02")).task
    goal_operators = [op for op in task.operators if op.schema == GOAL_ACTION]
    assert len(goal_operators) == 2  # one per coastal tower
    assert all(op.cost == 0 for op in goal_operators)


@pytest.mark.slow
@pytest.mark.parametrize("domain, problem", [("visitall-sat11", "problem12"), ("depot", "p02"),
                                             ("satellite", "p02-pfile2"), ("rovers", "p03")])
def test_larger_benchmark_grounding_matches_reference(domain: str, problem: str) -> None:
    _check_against_reference(*benchmark(domain, problem))
