"""Which operators apply in a state, without testing every operator.

Operators are stored in a tree keyed on their precondition facts in increasing order, in
the spirit of Fast Downward's successor generator.  A node lists the operators whose
positive preconditions end there and maps "next precondition fact" to a child; only the
children whose fact holds in the state are visited (found by intersecting the state with
the node's mask of child facts), so the cost follows the applicable part of the tree.
"""

from __future__ import annotations

from tamp.task import Operator


class _Node:
    __slots__ = ("operators", "children", "child_mask")

    def __init__(self) -> None:
        self.operators: list[Operator] = []
        self.children: dict[int, _Node] = {}
        self.child_mask = 0


class SuccessorGenerator:
    def __init__(self, operators: list[Operator]) -> None:
        self.root = _Node()
        for operator in operators:
            node = self.root
            for fact in operator.pre_facts:
                child = node.children.get(fact)
                if child is None:
                    child = node.children[fact] = _Node()
                    node.child_mask |= 1 << fact
                node = child
            node.operators.append(operator)

    def applicable(self, state: int) -> list[Operator]:
        """The applicable operators, in the order of their indices (deterministic)."""
        result: list[Operator] = []
        stack = [self.root]
        while stack:
            node = stack.pop()
            for operator in node.operators:
                if not operator.neg_facts or not state & operator.neg:  # most operators have none
                    result.append(operator)
            present = state & node.child_mask
            if present:
                children = node.children
                while present:
                    low = present & -present
                    stack.append(children[low.bit_length() - 1])
                    present ^= low
        result.sort(key=_index)
        return result


def _index(operator: Operator) -> int:
    return operator.index
