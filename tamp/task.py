"""The planner's own ground task: integer facts, states as bitsets, operators as masks.

A state is a Python ``int`` whose bit ``f`` is set when fact ``f`` holds.  Testing a
precondition or applying an effect is then a couple of big-integer operations done in C,
and states hash and compare as fast as anything Python has.  The task is only data;
search and heuristics live elsewhere.
"""

from __future__ import annotations

from tamp.records import FrozenRecord, Record


class ConditionalEffect(FrozenRecord):
    """Adds ``add_facts`` and deletes ``delete_facts`` when ``pre_facts`` hold and no fact of ``neg_facts`` does.

    Compares and hashes by identity, as its operator does."""

    _fields = ("pre_facts", "neg_facts", "add_facts", "delete_facts")
    __slots__ = (*_fields, "_masks")
    pre_facts: tuple[int, ...]
    neg_facts: tuple[int, ...]
    add_facts: tuple[int, ...]
    delete_facts: tuple[int, ...]
    _masks: "tuple[int, int, int, int] | None"  # made on first use (fact_masks)

    def __init__(self, pre_facts: tuple[int, ...], neg_facts: tuple[int, ...], add_facts: tuple[int, ...],
                 delete_facts: tuple[int, ...]) -> None:
        set_field = object.__setattr__
        set_field(self, "pre_facts", pre_facts)
        set_field(self, "neg_facts", neg_facts)
        set_field(self, "add_facts", add_facts)
        set_field(self, "delete_facts", delete_facts)
        set_field(self, "_masks", None)

    __eq__ = object.__eq__
    __hash__ = object.__hash__

    masks = property(lambda self: fact_masks(self))
    pre = property(lambda self: fact_masks(self)[0])
    neg = property(lambda self: fact_masks(self)[1])
    add = property(lambda self: fact_masks(self)[2])
    delete = property(lambda self: fact_masks(self)[3])


class Operator(FrozenRecord):
    """A ground action.  ``schema`` and ``args`` name it as in the PDDL file.

    Operators compare and hash by identity: a task holds each one once.

    The bitsets ``pre``, ``neg``, ``add`` and ``delete`` are made from the fact tuples on
    first use.  A bitset is as long as the index of its highest fact, so made eagerly they
    cost operators x facts bits: 4 GB for a task of 137 000 operators and as many facts,
    where a search touches a few thousand operators.
    """

    _fields = ("index", "schema", "args", "cost", "pre_facts", "neg_facts", "add_facts", "delete_facts",
               "conditional")
    __slots__ = (*_fields, "_masks")
    index: int
    schema: str
    args: tuple[str, ...]
    cost: int
    pre_facts: tuple[int, ...]
    neg_facts: tuple[int, ...]
    add_facts: tuple[int, ...]
    delete_facts: tuple[int, ...]
    conditional: tuple[ConditionalEffect, ...]
    _masks: "tuple[int, int, int, int] | None"  # made on first use (fact_masks)

    def __init__(self, index: int, schema: str, args: tuple[str, ...], cost: int, pre_facts: tuple[int, ...],
                 neg_facts: tuple[int, ...], add_facts: tuple[int, ...], delete_facts: tuple[int, ...],
                 conditional: tuple[ConditionalEffect, ...] = ()) -> None:
        set_field = object.__setattr__
        set_field(self, "index", index)
        set_field(self, "schema", schema)
        set_field(self, "args", args)
        set_field(self, "cost", cost)
        set_field(self, "pre_facts", pre_facts)
        set_field(self, "neg_facts", neg_facts)
        set_field(self, "add_facts", add_facts)
        set_field(self, "delete_facts", delete_facts)
        set_field(self, "conditional", conditional)
        set_field(self, "_masks", None)

    __eq__ = object.__eq__
    __hash__ = object.__hash__

    @property
    def name(self) -> str:
        return "(" + " ".join((self.schema, *self.args)) + ")"

    masks = property(lambda self: fact_masks(self))
    pre = property(lambda self: fact_masks(self)[0])
    neg = property(lambda self: fact_masks(self)[1])
    add = property(lambda self: fact_masks(self)[2])
    delete = property(lambda self: fact_masks(self)[3])

    def applicable(self, state: int) -> bool:
        pre, neg, _, _ = self._masks or self.masks
        return state & pre == pre and not state & neg

    def apply(self, state: int) -> int:
        _, _, add, delete = self._masks or self.masks
        if not self.conditional:
            return (state & ~delete) | add
        for effect in self.conditional:
            pre, neg, effect_add, effect_delete = effect._masks or effect.masks
            if state & pre == pre and not state & neg:
                add |= effect_add
                delete |= effect_delete
        # As in PDDL and Fast Downward: when an action both adds and deletes a fact, the add wins.
        return (state & ~delete) | add


class Task(Record):
    """A ground planning task.  ``goal_neg`` holds facts that must be false at the goal."""

    __slots__ = _fields = ("name", "facts", "init", "goal", "goal_neg", "operators", "goal_facts",
                           "has_action_costs", "objects")
    name: str
    facts: list[str]
    init: int
    goal: int
    goal_neg: int
    operators: list[Operator]
    goal_facts: tuple[int, ...]
    has_action_costs: bool
    objects: list[str]

    def __init__(self, name: str, facts: list[str], init: int, goal: int, goal_neg: int, operators: list[Operator],
                 goal_facts: tuple[int, ...], has_action_costs: bool = False, objects: list[str] | None = None
                 ) -> None:
        self.name = name
        self.facts = facts
        self.init = init
        self.goal = goal
        self.goal_neg = goal_neg
        self.operators = operators
        self.goal_facts = goal_facts
        self.has_action_costs = has_action_costs
        self.objects = [] if objects is None else objects

    def is_goal(self, state: int) -> bool:
        return state & self.goal == self.goal and not state & self.goal_neg

    def fact_names(self, state: int) -> list[str]:
        return [self.facts[f] for f in bits(state)]


# The set bits of each byte value, for `bits`.
_BYTE_BITS = [tuple(bit for bit in range(8) if byte >> bit & 1) for byte in range(256)]


def bits(value: int) -> list[int]:
    """The indices of the set bits of ``value``, lowest first.

    Taking the lowest bit off costs a pass over the whole integer, so a state with many
    true facts (visitall's visited cells: 900 of 1 800 bits) reads its bytes instead, each
    byte's bits from a table: 4 times faster there, and faster from about 30 facts on."""
    if value.bit_count() * 32 < value.bit_length():
        result = []
        while value:
            low = value & -value
            result.append(low.bit_length() - 1)
            value ^= low
        return result
    result = []
    append = result.append
    base = 0
    for byte in value.to_bytes((value.bit_length() + 7) >> 3, "little"):
        if byte:
            for bit in _BYTE_BITS[byte]:
                append(base + bit)
        base += 8
    return result


def fact_masks(item: "Operator | ConditionalEffect") -> tuple[int, int, int, int]:
    """(pre, neg, add, delete) of an operator or conditional effect as bitsets, made on first
    use and kept (a large task's operators mostly never need them)."""
    masks = item._masks
    if masks is None:
        masks = (mask(item.pre_facts), mask(item.neg_facts), mask(item.add_facts), mask(item.delete_facts))
        object.__setattr__(item, "_masks", masks)
    return masks


def mask(facts: "tuple[int, ...] | list[int] | set[int]") -> int:
    """The bitset of ``facts``.  Each ``|=`` copies the whole integer, so many facts are set in
    a byte array instead (one pass)."""
    if len(facts) <= 32:
        value = 0
        for fact in facts:
            value |= 1 << fact
        return value
    bits = bytearray((max(facts) >> 3) + 1)
    for fact in facts:
        bits[fact >> 3] |= 1 << (fact & 7)
    return int.from_bytes(bits, "little")
