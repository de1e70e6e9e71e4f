"""Chronological geometric backtracking: the seed paper's Fig. 4, exactly.

The sequence is fixed: the parent's actions a_1 .. a_{n-1} and the new action a_n, whose
checkers failed at every cursor index (or the goal, whose checkers failed after a_{n-1}).
Each geometric action (one with condition checkers) keeps the index that realised it.  We
advance the index of the newest action before a_n; at its resolution limit we reset it to
0 and advance the action before it, and so on up the sequence.  Whenever an action gets a
new witness, its geometric state is recomputed and every later action is re-applied from
index 0 (advancing where it fails), down to a_n.  Only when the first geometric action's
indices are used up is a_n given up.  Actions without checkers are replayed as they are.
Nothing is memoised: every attempt calls its checkers, as in the paper.
"""

from __future__ import annotations

from tamp.backtracking.chain import Chain
from tamp.geometric import GeometricCalls, HybridState, Success
from tamp.task import Operator


class ChronologicalBacktracker:
    name = "chronological"
    memoise = False
    orders_values = False  # the paper's cursor order

    def backtrack(self, space, parent: HybridState, operator: Operator, symbolic: int) -> HybridState | None:
        return run(space.calls, Chain.for_action(parent, space.spec_of, operator, symbolic))

    def fix_goal(self, space, state: HybridState) -> HybridState | None:
        return run(space.calls, Chain.for_goal(state, space.spec_of, space.goal_geometry))


def run(calls: GeometricCalls, chain: Chain) -> HybridState | None:
    geometric = chain.geometric()
    if len(geometric) < 2:
        return None
    calls.statistics.geometric_backtracks += 1
    first_changed = chain.last + 1
    level = len(geometric) - 2  # the newest geometric action before the last one
    while level >= 0:
        k = geometric[level]
        if not _advance(calls, chain, k):
            chain.indices[k] = 0
            level -= 1
            continue
        first_changed = min(first_changed, k)
        failed_level = _descend(calls, chain, geometric, level)
        if failed_level is None:
            return chain.rebuild(first_changed)
        level = failed_level - 1
    return None


def _advance(calls: GeometricCalls, chain: Chain, k: int) -> bool:
    """Move step k's index forward until its checkers succeed; False at the resolution limit."""
    while chain.indices[k] + 1 < chain.resolution(k):
        index = chain.indices[k] + 1
        chain.indices[k] = index
        outcome = chain.attempt(calls, k, index, backtracking=True)
        if isinstance(outcome, Success):
            chain.assign(calls, k, index, outcome)
            return True
    return False


def _descend(calls: GeometricCalls, chain: Chain, geometric: list[int], level: int) -> int | None:
    """Re-apply everything after geometric level ``level``; the level that failed, or None."""
    position = geometric[level] + 1
    for later in range(level + 1, len(geometric)):
        target = geometric[later]
        while position < target:  # actions without checkers in between: replay them
            chain.replay(calls, position)
            position += 1
        for index in range(chain.resolution(target)):
            outcome = chain.attempt(calls, target, index, backtracking=True)
            if isinstance(outcome, Success):
                chain.assign(calls, target, index, outcome)
                break
        else:
            chain.indices[target] = 0
            return later
        position = target + 1
    return None


class NoBacktracker:
    """``off``: an action whose own samples all fail is given up (the seed paper's ablation)."""

    name = "off"
    memoise = False
    orders_values = False

    def backtrack(self, space, parent: HybridState, operator: Operator, symbolic: int) -> HybridState | None:
        return None

    def fix_goal(self, space, state: HybridState) -> HybridState | None:
        return None
