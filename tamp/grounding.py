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
from collections.abc import Iterator

from fast_downward.translate import build_model, instantiate, normalize, pddl, pddl_to_prolog
from fast_downward.translate.pddl.conditions import QuantifiedCondition

from tamp.parsing import use_translator_options
from tamp.records import Record
from tamp.sexpr import Check, no_deadline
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


def prepare(task: pddl.Task, check: Check = no_deadline) -> None:
    """Rewrite ``task`` in place so that Fast Downward's normalisation introduces no axioms."""
    objects = _objects_by_type(task)
    for action in task.actions:
        check()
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


def ground(task: pddl.Task, keep_no_ops: bool = False, check: Check = no_deadline) -> Task:
    """Ground ``task`` (which ``prepare`` has rewritten); the result has only reachable operators.

    ``check`` is called in every long loop and raises once the time limit has passed.

    Each of the translator's ground actions is turned into ours as soon as it is made and
    then let go: held all at once, they were most of the memory of a large grounding.
    Operators are then put in the order of their names, as before (a stable sort of the
    translator's order), so that searches expand the same states.
    """
    use_translator_options(keep_no_ops)
    with contextlib.redirect_stdout(io.StringIO()):
        normalize.normalize(task)
        check()
        model = relaxed_model(task, check)
    atoms = instantiate.get_fluent_facts(task, model)
    check()

    # Facts are numbered in the order of their names; they are looked up by (predicate, args).
    key_of: dict[str, tuple] = {}
    for number, atom in enumerate(atoms):
        if not number & 4095:
            check()
        key_of[fact_name(atom)] = (atom.predicate, atom.args)
    fact_names = sorted(key_of)
    check()
    index: dict[tuple, int] = {}
    for number, name in enumerate(fact_names):
        if not number & 4095:
            check()
        index[key_of[name]] = number
    del key_of

    def facts_of(literals) -> list[int]:
        return [index[(literal.predicate, literal.args)] for literal in literals]

    init_keys = {(atom.predicate, atom.args) for atom in task.init if isinstance(atom, pddl.Atom)}
    init = mask([index[key] for key in init_keys if key in index])
    del init_keys

    made: list[tuple] = []  # (name, operator fields), in the translator's order
    instantiation = instantiated(task, model, atoms, check)
    del model  # the generator holds it and lets each atom go once it has been used
    goal_literals = None
    for item in instantiation:
        if isinstance(item, pddl.PropositionalAction):
            made.append((item.name, _operator_fields(item, index, facts_of)))
        else:
            goal_literals = item.goal
    del atoms, instantiation
    made.sort(key=_first)
    check()
    operators: list[Operator] = []
    for number in range(len(made)):
        fields = made[number][1]
        made[number] = None
        operators.append(Operator(number, *fields))

    if goal_literals is None:  # the goal contradicts static facts
        goal_pos, goal_neg, goal_facts = 1 << len(fact_names), 0, (len(fact_names),)
        fact_names.append("<impossible goal>")
    else:
        goal_facts = tuple(sorted(set(facts_of([g for g in goal_literals if not g.negated]))))
        goal_pos = mask(goal_facts)
        goal_neg = mask(facts_of([g for g in goal_literals if g.negated and (g.predicate, g.args) in index]))
    return Task(
        name=task.problem_name, facts=fact_names, init=init, goal=goal_pos, goal_neg=goal_neg,
        operators=operators, goal_facts=goal_facts, has_action_costs=bool(task.use_min_cost_metric),
        objects=[obj.name for obj in task.objects])


def _first(item: tuple) -> str:
    return item[0]


def _operator_fields(action: pddl.PropositionalAction, index: dict, facts_of) -> tuple:
    """The fields of our operator for the translator's ground action, all but its index."""
    positive: set[int] = set()
    negative: set[int] = set()
    for literal in action.precondition:
        (negative if literal.negated else positive).add(index[(literal.predicate, literal.args)])
    plain_add: set[int] = set()
    plain_delete: set[int] = set()
    conditional: dict[tuple, list[set[int]]] = {}
    for condition, atom in action.add_effects:
        fact = index[(atom.predicate, atom.args)]
        if condition:
            conditional.setdefault(tuple(sorted(map(str, condition))), [set(), set()])[0].add(fact)
        else:
            plain_add.add(fact)
    for condition, atom in action.del_effects:
        fact = index.get((atom.predicate, atom.args))
        if fact is None:
            continue
        if condition:
            conditional.setdefault(tuple(sorted(map(str, condition))), [set(), set()])[1].add(fact)
        else:
            plain_delete.add(fact)
    plain_delete -= plain_add
    pre_facts = tuple(sorted(positive))
    neg_facts = tuple(sorted(negative))
    conditional_effects = []
    for key, (adds, deletes) in sorted(conditional.items()):
        condition = next(c for c, _ in action.add_effects + action.del_effects
                         if tuple(sorted(map(str, c))) == key)
        cpos = tuple(sorted(set(facts_of([lit for lit in condition if not lit.negated]))))
        cneg = tuple(sorted(set(facts_of([lit for lit in condition if lit.negated]))))
        conditional_effects.append(ConditionalEffect(cpos, cneg, tuple(sorted(adds)), tuple(sorted(deletes))))
    schema, args = _split_name(action.name)
    # Fast Downward gives every action cost 1 when there is no metric; reaching the
    # compiled goal is not a step of the plan, so it must cost nothing.
    cost = 0 if schema == GOAL_ACTION else action.cost
    return (schema, args, cost, pre_facts, neg_facts, tuple(sorted(plain_add)), tuple(sorted(plain_delete)),
            tuple(conditional_effects))


def relaxed_model(task: pddl.Task, check: Check = no_deadline) -> list:
    """The translator's relaxed reachability analysis (a Datalog fixpoint), checking the time limit.

    This and the instantiation of each reachable action take nearly all of the grounding
    time of a large task (about 5 s each for 200 000 reachable actions) and cannot be
    stopped from outside, so both are the translator's steps written out here with
    ``check`` in their loops: ``build_model.compute_model`` and ``instantiate.instantiate``,
    in the same order, so that the result is the same.
    """
    program = pddl_to_prolog.translate(task)
    check()
    rules = build_model.convert_rules(program)
    unifier = build_model.Unifier(rules)
    queue = build_model.Queue(sorted(fact.atom for fact in program.facts))
    del program
    popped = 0
    while queue:
        atom = queue.pop()
        for rule, position in unifier.unify(atom):
            rule.update_index(atom, position)
            rule.fire(atom, position, queue.push)
        popped += 1
        if not popped & 15:
            check()
    return queue.queue


class _Goal(Record):
    _fields = ("goal",)

    def __init__(self, goal: "list[pddl.Literal] | None") -> None:
        self.goal = goal  # None: the goal contradicts the static facts


def instantiated(task: pddl.Task, model: list, fluent_facts: set, check: Check = no_deadline) -> Iterator:
    """The reachable ground actions of ``model`` in the translator's order, then the ground goal (``_Goal``).

    ``model`` is emptied on the way (each atom is let go once instantiated).
    """
    init_facts = set()
    init_assignments = {}
    for element in task.init:
        if isinstance(element, pddl.Assign):
            init_assignments[element.fluent] = element.expression
        else:
            init_facts.add(element)
    type_to_objects = instantiate.get_objects_by_type(task.objects, task.types)
    for number in range(len(model)):
        if not number & 255:
            check()
        atom = model[number]
        model[number] = None
        predicate = atom.predicate
        if isinstance(predicate, pddl.Action):
            mapping = {parameter.name: arg for parameter, arg in zip(predicate.parameters, atom.args)}
            action = predicate.instantiate(mapping, init_facts, init_assignments, fluent_facts,
                                           type_to_objects, task.use_min_cost_metric)
            if action:
                yield action
        else:
            assert not isinstance(predicate, pddl.Axiom), "prepare() keeps the task free of axioms"
    yield _Goal(instantiate.instantiate_goal(task.goal, init_facts, fluent_facts))
