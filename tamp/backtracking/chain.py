"""One action sequence under geometric backtracking: its steps, choices and geometric states.

Position k (0-based) is the (k+1)-th action of the sequence; the last position is the
action that failed, or the goal (whose checkers failed in the last state).  ``before[k]``
is the geometric state in which step k is applied and ``before[k + 1]`` its result.
Positions with condition checkers are *geometric*: they hold a cursor index (their choice)
and a witness.  Other branches of the search are never touched: a successful episode ends
in a new chain of states sharing the unchanged prefix.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tamp.geometric import GeometricCalls, HybridState, StepGeometry, Success
from tamp.task import Operator


@dataclass
class Chain:
    root: HybridState
    nodes: list[HybridState]  # the states of positions 0 .. len(nodes) - 1 as the search made them
    specs: list[StepGeometry]
    operators: list[Operator | None]  # None: the goal
    symbolics: list[int]
    indices: list[int]  # -1 for positions without checkers (and for the last, failed one)
    witnesses: list[Any]
    before: list[Any]
    ends_in_goal: bool

    @classmethod
    def for_action(cls, parent: HybridState, spec_of, operator: Operator, symbolic: int) -> "Chain":
        """The parent's actions, then ``operator`` (whose samples all failed) leading to ``symbolic``."""
        return cls._ending(parent, spec_of, operator, spec_of(operator), symbolic, ends_in_goal=False)

    @classmethod
    def for_goal(cls, state: HybridState, spec_of, goal: StepGeometry) -> "Chain":
        """The actions that led to ``state``, then the goal, whose checkers failed in it."""
        return cls._ending(state, spec_of, None, goal, state.symbolic, ends_in_goal=True)

    @classmethod
    def _ending(cls, state: HybridState, spec_of, operator: Operator | None, last: StepGeometry, symbolic: int,
                ends_in_goal: bool) -> "Chain":
        root, nodes = _ancestry(state)
        return cls(root, nodes, [spec_of(n.operator) for n in nodes] + [last],
                   [n.operator for n in nodes] + [operator], [n.symbolic for n in nodes] + [symbolic],
                   [n.index for n in nodes] + [-1], [n.witness for n in nodes] + [None],
                   [root.geometry] + [n.geometry for n in nodes] + [None], ends_in_goal)

    @property
    def last(self) -> int:
        return len(self.specs) - 1

    def geometric(self) -> list[int]:
        """Positions with condition checkers, oldest first (the last position is one)."""
        return [k for k, spec in enumerate(self.specs) if spec.checkers]

    def attempt(self, calls: GeometricCalls, k: int, index: int, backtracking: bool, complete: bool = True):
        """Step k's checkers at ``index`` in ``before[k]`` (the goal: all its checkers, uncounted)."""
        if self.ends_in_goal and k == self.last:
            return calls.goal_outcome(self.specs[k], self.before[k])
        return calls.attempt(self.specs[k], self.before[k], index, k + 1, backtracking, complete)

    def resolution(self, k: int) -> int:
        return 1 if self.ends_in_goal and k == self.last else self.specs[k].resolution

    def assign(self, calls: GeometricCalls, k: int, index: int, success: Success) -> None:
        """Step k takes the sample ``index``: its witness, and the geometric state after it."""
        self.indices[k] = index
        self.witnesses[k] = success.witness
        if not (self.ends_in_goal and k == self.last):
            self.before[k + 1] = calls.apply(self.specs[k], self.before[k], success.witness)

    def replay(self, calls: GeometricCalls, k: int) -> None:
        """Re-apply step k (no checkers) to the state before it."""
        self.before[k + 1] = calls.apply(self.specs[k], self.before[k], None)

    def rebuild(self, first_changed: int) -> HybridState:
        """New states from ``first_changed`` on, over the unchanged prefix; the newest one."""
        node = self.nodes[first_changed - 1] if first_changed > 0 else self.root
        end = self.last if self.ends_in_goal else self.last + 1
        for k in range(first_changed, end):
            node = HybridState(self.symbolics[k], self.before[k + 1], node, self.operators[k],
                               self.indices[k] if self.specs[k].checkers else -1, self.witnesses[k])
        return node


def _ancestry(state: HybridState) -> tuple[HybridState, list[HybridState]]:
    nodes: list[HybridState] = []
    node = state
    while node.parent is not None:
        nodes.append(node)
        node = node.parent
    nodes.reverse()
    return node, nodes
