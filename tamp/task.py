"""The planner's own ground task: integer facts, states as bitsets, operators as masks.

A state is a Python ``int`` whose bit ``f`` is set when fact ``f`` holds.  Testing a
precondition or applying an effect is then a couple of big-integer operations done in C,
and states hash and compare as fast as anything Python has.  The task is only data;
search and heuristics live elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True)
class ConditionalEffect:
    """Adds ``add`` and deletes ``delete`` when ``pre`` holds and no fact of ``neg`` does."""

    pre: int
    neg: int
    add: int
    delete: int
    pre_facts: tuple[int, ...]
    add_facts: tuple[int, ...]


@dataclass(frozen=True, slots=True, eq=False)
class Operator:
    """A ground action.  ``schema`` and ``args`` name it as in the PDDL file.

    Operators compare and hash by identity: a task holds each one once.
    """

    index: int
    schema: str
    args: tuple[str, ...]
    pre: int
    neg: int
    add: int
    delete: int
    cost: int
    pre_facts: tuple[int, ...]
    add_facts: tuple[int, ...]
    conditional: tuple[ConditionalEffect, ...] = ()

    @property
    def name(self) -> str:
        return "(" + " ".join((self.schema, *self.args)) + ")"

    def applicable(self, state: int) -> bool:
        return state & self.pre == self.pre and not state & self.neg

    def apply(self, state: int) -> int:
        if not self.conditional:
            return (state & ~self.delete) | self.add
        add, delete = self.add, self.delete
        for effect in self.conditional:
            if state & effect.pre == effect.pre and not state & effect.neg:
                add |= effect.add
                delete |= effect.delete
        # As in PDDL and Fast Downward: when an action both adds and deletes a fact, the add wins.
        return (state & ~delete) | add


@dataclass(slots=True)
class Task:
    """A ground planning task.  ``goal_neg`` holds facts that must be false at the goal."""

    name: str
    facts: list[str]
    init: int
    goal: int
    goal_neg: int
    operators: list[Operator]
    goal_facts: tuple[int, ...]
    has_action_costs: bool = False
    objects: list[str] = field(default_factory=list)

    def is_goal(self, state: int) -> bool:
        return state & self.goal == self.goal and not state & self.goal_neg

    def fact_names(self, state: int) -> list[str]:
        return [self.facts[f] for f in bits(state)]


def bits(value: int) -> list[int]:
    """The indices of the set bits of ``value``, lowest first."""
    result = []
    while value:
        low = value & -value
        result.append(low.bit_length() - 1)
        value ^= low
    return result


def mask(facts: "tuple[int, ...] | list[int] | set[int]") -> int:
    value = 0
    for fact in facts:
        value |= 1 << fact
    return value
