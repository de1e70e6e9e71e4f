"""A Fast Downward ``pddl.Task`` -> the planner's compact ground ``Task``.

Grounding is Fast Downward's: normalisation, then a Datalog model of the relaxed
reachable atoms and actions (``instantiate.explore``), so only reachable ground actions
exist.  Before it runs we expand universally quantified conditions over the (finite)
objects and compile a goal that is not a conjunction of literals into one extra
``(__goal)`` action; both keep the task free of axioms, so a state is only its facts.
"""

from __future__ import annotations

import contextlib
import io
import itertools
from collections import defaultdict

from fast_downward.translate import instantiate, normalize, options, pddl
from fast_downward.translate.pddl.conditions import QuantifiedCondition

from tamp.task import ConditionalEffect, Operator, Task, mask

GOAL_ACTION = "__goal"
GOAL_FACT = "__goal-reached"


def _objects_by_type(task: pddl.Task) -> dict[str, list[str]]:
    by_type = instantiate.get_objects_by_type(task.objects, task.types)
    return {kind: sorted(objects) for kind, objects in by_type.items()}


def _substitute(condition: pddl.Condition, mapping: dict[str, str]) -> pddl.Condition:
    if isinstance(condition, pddl.Literal):
        return condition.rename_variables(mapping)
    if isinstance(condition, QuantifiedCondition):
        bound = {parameter.name for parameter in condition.parameters}
        inner = {var: value for var, value in mapping.items() if var not in bound}
        return condition.change_parts([_substitute(part, inner) for part in condition.parts])
    return condition.change_parts([_substitute(part, mapping) for part in condition.parts])


def _expand_universals(condition: pddl.Condition, objects: dict[str, list[str]]) -> pddl.Condition:
    """Replace ``forall`` by the conjunction over its objects (conditions are in NNF already)."""
    if isinstance(condition, pddl.Literal):
        return condition
    parts = [_expand_universals(part, objects) for part in condition.parts]
    if isinstance(condition, pddl.UniversalCondition):
        body = pddl.Conjunction(parts)
        names = [parameter.name for parameter in condition.parameters]
        domains = [objects.get(parameter.type_name, []) for parameter in condition.parameters]
        return pddl.Conjunction([_substitute(body, dict(zip(names, values)))
                                 for values in itertools.product(*domains)]).simplified()
    # Flatten: an expanded forall inside (and ...) would leave a conjunction in a conjunction,
    # which Fast Downward's normalisation does not accept ("Condition not normalized").
    return condition.change_parts(parts).simplified()


def _expand_effect_conditions(effect: pddl.Effect, objects: dict[str, list[str]]) -> None:
    effect.condition = _expand_universals(effect.condition, objects)


def _is_literal_conjunction(condition: pddl.Condition) -> bool:
    if isinstance(condition, pddl.Literal | pddl.Truth):
        return True
    return isinstance(condition, pddl.Conjunction) and all(
        isinstance(part, pddl.Literal) for part in condition.parts)


def prepare(task: pddl.Task) -> None:
    """Rewrite ``task`` in place so that Fast Downward's normalisation introduces no axioms."""
    objects = _objects_by_type(task)
    for action in task.actions:
        action.precondition = _expand_universals(action.precondition, objects)
        for effect in action.effects:
            _expand_effect_conditions(effect, objects)
    task.goal = _expand_universals(task.goal, objects)
    if isinstance(task.goal, pddl.Truth):  # e.g. a forall over a type without objects
        task.goal = pddl.Conjunction([])  # Fast Downward would compile a bare Truth into an axiom
    if not _is_literal_conjunction(task.goal):
        task.predicates.append(pddl.Predicate(GOAL_FACT, []))
        effect = pddl.Effect([], pddl.Truth(), pddl.Atom(GOAL_FACT, []))
        task.actions.append(pddl.Action(GOAL_ACTION, [], 0, task.goal, [effect], None))
        task.goal = pddl.Atom(GOAL_FACT, [])


def fact_name(literal: pddl.Literal) -> str:
    """``(on a b)`` for the atom of ``literal``, whatever its sign."""
    return "(" + " ".join((literal.predicate, *literal.args)) + ")"


def _split_name(name: str) -> tuple[str, tuple[str, ...]]:
    words = name.strip("()").split()
    return words[0], tuple(words[1:])


def ground(task: pddl.Task, keep_no_ops: bool = False) -> Task:
    """Ground ``task`` (which ``prepare`` has rewritten); the result has only reachable operators."""
    arguments = ["domain.pddl", "problem.pddl"] + (["--keep-no-ops"] if keep_no_ops else [])
    options.set_options(arguments)
    with contextlib.redirect_stdout(io.StringIO()):
        normalize.normalize(task)
        relaxed_reachable, atoms, actions, goal_literals, axioms, _ = instantiate.explore(task)
    assert not axioms, "prepare() keeps the task free of axioms"

    fact_names = sorted(fact_name(atom) for atom in atoms)
    index = {name: number for number, name in enumerate(fact_names)}

    def facts_of(literals) -> list[int]:
        return [index[fact_name(literal)] for literal in literals]

    init_facts = {fact_name(atom) for atom in task.init if isinstance(atom, pddl.Atom)}
    init = mask([index[name] for name in init_facts if name in index])

    operators: list[Operator] = []
    for action in sorted(actions, key=lambda a: a.name):
        positive = [lit for lit in action.precondition if not lit.negated]
        negative = [lit for lit in action.precondition if lit.negated]
        pre_facts = tuple(sorted(set(facts_of(positive))))
        neg_facts = [f for f in facts_of(negative)]
        plain_add: set[int] = set()
        plain_delete: set[int] = set()
        conditional: dict[tuple, list[set[int]]] = defaultdict(lambda: [set(), set()])
        for condition, atom in action.add_effects:
            fact = index[fact_name(atom)]
            if condition:
                conditional[tuple(sorted(map(str, condition)))][0].add(fact)
            else:
                plain_add.add(fact)
        for condition, atom in action.del_effects:
            fact = index.get(fact_name(atom))
            if fact is None:
                continue
            if condition:
                conditional[tuple(sorted(map(str, condition)))][1].add(fact)
            else:
                plain_delete.add(fact)
        plain_delete -= plain_add
        conditional_effects = []
        for key, (adds, deletes) in sorted(conditional.items()):
            condition = next(c for c, _ in action.add_effects + action.del_effects
                             if tuple(sorted(map(str, c))) == key)
            cpos = sorted(set(facts_of([lit for lit in condition if not lit.negated])))
            cneg = facts_of([lit for lit in condition if lit.negated])
            conditional_effects.append(ConditionalEffect(
                mask(cpos), mask(cneg), mask(adds), mask(deletes), tuple(cpos), tuple(sorted(adds))))
        schema, args = _split_name(action.name)
        # Fast Downward gives every action cost 1 when there is no metric; reaching the
        # compiled goal is not a step of the plan, so it must cost nothing.
        cost = 0 if schema == GOAL_ACTION else action.cost
        operators.append(Operator(
            index=len(operators), schema=schema, args=args, pre=mask(pre_facts), neg=mask(neg_facts),
            add=mask(plain_add), delete=mask(plain_delete), cost=cost, pre_facts=pre_facts,
            add_facts=tuple(sorted(plain_add)), conditional=tuple(conditional_effects)))

    if goal_literals is None:  # the goal contradicts static facts
        goal_pos, goal_neg, goal_facts = 1 << len(fact_names), 0, (len(fact_names),)
        fact_names.append("<impossible goal>")
    else:
        goal_facts = tuple(sorted(set(facts_of([g for g in goal_literals if not g.negated]))))
        goal_pos = mask(goal_facts)
        goal_neg = mask(facts_of([g for g in goal_literals if g.negated and fact_name(g) in index]))
    del relaxed_reachable  # an unreachable goal shows as an infinite heuristic value or an exhausted search
    return Task(
        name=task.problem_name, facts=fact_names, init=init, goal=goal_pos, goal_neg=goal_neg,
        operators=operators, goal_facts=goal_facts, has_action_costs=bool(task.use_min_cost_metric),
        objects=[obj.name for obj in task.objects])
