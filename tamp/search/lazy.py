"""Lazy greedy best-first search with preferred operators (as in LAMA's first iteration).

Successors are queued with their parent's heuristic value and evaluated only when taken
from the open list, so a state costs one evaluation, which also yields its preferred
operators.  Preferred successors also go into a second open list that takes turns with the
first and is boosted whenever the best heuristic value improves.
"""

from __future__ import annotations

import math
from itertools import count

from tamp.heuristics.base import Heuristic, notify
from tamp.search.base import SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, Space, trace_back
from tamp.search.open_list import LAZY_BOOST, AlternatingOpenList


def search(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics) -> SearchResult:
    initial = space.initial()
    parents: dict = {}
    # When a state is its symbolic part, closed states can be skipped before they are made.
    key_is_symbolic = getattr(space, "key_is_symbolic", False)
    closed_symbolic: set[int] = set()
    tiebreak = count()
    # An entry: (parent's h, tiebreak, parent key, parent state, operator, symbolic successor).
    # The successor state is made only when the entry is taken.
    open_list = AlternatingOpenList(LAZY_BOOST)
    open_list.push((0.0, next(tiebreak), None, None, None, 0), False)
    best_h = math.inf
    while open_list:
        deadline.check()
        _, _, parent_key, parent, operator, symbolic = open_list.pop()
        if operator is None:
            state = initial
        else:
            if symbolic in closed_symbolic:
                continue
            state = space.realize(parent, operator, symbolic)
            if state is None:
                stats.unrealized += 1
                continue
            stats.generations += 1
        key = space.key(state)
        if key in parents:
            continue
        if key_is_symbolic:
            closed_symbolic.add(space.symbolic(state))
        parents[key] = (parent_key, operator, state)
        if space.is_goal(state):
            plan, path = trace_back(key, parents, space)
            return SearchResult(SOLVED, plan, path, stats)
        if parent is not None:
            notify(heuristic, space.symbolic(parent), space.symbolic(state))
        h, preferred_ops = heuristic(space.symbolic(state))
        stats.evaluations += 1
        if h == math.inf:
            stats.dead_ends += 1
            continue
        if h < best_h:
            if best_h != math.inf and preferred_ops is not None:
                open_list.boost()
            best_h = h
        stats.expansions += 1
        preferred_indices = {op.index for op in preferred_ops} if preferred_ops else ()
        for child_operator, child_symbolic in space.candidates(state):
            if child_symbolic in closed_symbolic:
                continue
            open_list.push((h, next(tiebreak), key, state, child_operator, child_symbolic),
                           child_operator.index in preferred_indices)
    return SearchResult(UNSOLVABLE, statistics=stats)
