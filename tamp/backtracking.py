"""Geometric backtracking along one action sequence (the seed paper's Fig. 4).

The sequence is fixed: the parent's actions a_1 .. a_{n-1} and the new action a_n, whose
checkers failed at every cursor index.  Each geometric action (one with condition
checkers) keeps the index that realised it.  We advance the index of the newest action
before a_n; at its resolution limit we reset it to 0 and advance the action before it, and
so on up the sequence.  Whenever an action gets a new witness, its geometric state is
recomputed and every later action is re-applied from index 0 (advancing where it fails),
down to a_n.  Only when the first geometric action's indices are used up is a_n given up.
Actions without checkers are replayed as they are.  Other branches of the search are not
touched: the result is a new chain of states sharing the unchanged prefix.
"""

from __future__ import annotations

from typing import Any

from tamp.hybrid import FAILED, HybridSpace, HybridState
from tamp.task import Operator


def backtrack(space: HybridSpace, parent: HybridState, operator: Operator, symbolic: int) -> HybridState | None:
    chain: list[HybridState] = []
    node = parent
    while node.parent is not None:
        chain.append(node)
        node = node.parent
    root = node
    chain.reverse()
    operators = [n.operator for n in chain] + [operator]
    symbolics = [n.symbolic for n in chain] + [symbolic]
    resolutions = [space.geometry_of[op.index].resolution for op in operators]
    geometric = [k for k, op in enumerate(operators) if space.geometry_of[op.index].checkers]
    if len(geometric) < 2:
        return None
    space.statistics.geometric_backtracks += 1
    indices = [n.index for n in chain] + [resolutions[-1] - 1]
    witnesses: list[Any] = [n.witness for n in chain] + [None]
    # before[k] is the geometric state in which step k is applied; before[k + 1] is its result.
    before: list[Any] = [root.geometry] + [n.geometry for n in chain] + [None]
    first_changed = len(operators)

    level = len(geometric) - 2  # the newest geometric action before the new one
    while level >= 0:
        k = geometric[level]
        witness = _advance(space, operators[k], before[k], indices, k, resolutions[k])
        if witness is FAILED:
            indices[k] = 0
            level -= 1
            continue
        witnesses[k] = witness
        first_changed = min(first_changed, k)
        failed_level = _descend(space, operators, geometric, level, before, indices, witnesses, resolutions)
        if failed_level is None:
            return _rebuild(root, chain, operators, symbolics, before, indices, witnesses, first_changed)
        level = failed_level - 1
    return None


def _advance(space: HybridSpace, operator: Operator, geometry: Any, indices: list[int], k: int,
             resolution: int) -> Any:
    """Move step k's index forward until its checkers succeed; FAILED at the resolution limit."""
    while indices[k] + 1 < resolution:
        indices[k] += 1
        witness = space.attempt(operator, geometry, indices[k], k + 1, backtracking=True)
        if witness is not FAILED:
            return witness
    return FAILED


def _descend(space: HybridSpace, operators: list[Operator], geometric: list[int], level: int,
             before: list[Any], indices: list[int], witnesses: list[Any], resolutions: list[int]) -> int | None:
    """Re-apply everything after geometric level ``level``; the level that failed, or None."""
    k = geometric[level]
    before[k + 1] = space.apply(operators[k], before[k], witnesses[k])
    position = k + 1
    for later in range(level + 1, len(geometric)):
        target = geometric[later]
        while position < target:  # actions without checkers in between: replay them
            before[position + 1] = space.apply(operators[position], before[position], None)
            position += 1
        for index in range(resolutions[target]):
            witness = space.attempt(operators[target], before[target], index, target + 1, backtracking=True)
            if witness is not FAILED:
                indices[target] = index
                witnesses[target] = witness
                break
        else:
            indices[target] = 0
            return later
        before[target + 1] = space.apply(operators[target], before[target], witnesses[target])
        position = target + 1
    return None


def _rebuild(root: HybridState, chain: list[HybridState], operators: list[Operator], symbolics: list[int],
             before: list[Any], indices: list[int], witnesses: list[Any], first_changed: int) -> HybridState:
    node = chain[first_changed - 1] if first_changed > 0 else root
    for k in range(first_changed, len(operators)):
        has_checkers = indices[k] >= 0
        node = HybridState(symbolics[k], before[k + 1], node, operators[k],
                           indices[k] if has_checkers else -1, witnesses[k])
    return node
