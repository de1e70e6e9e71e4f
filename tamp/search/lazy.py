"""Lazy greedy best-first search with preferred operators (as in LAMA's first iteration).

Successors are queued with their parent's heuristic value and evaluated only when taken
from the open list, so a state costs one evaluation, which also yields its preferred
operators.  Preferred successors also go into a second open list that takes turns with the
first and is boosted whenever the best heuristic value improves.
"""

from __future__ import annotations

import heapq
import math
from itertools import count

from tamp.heuristics.base import Heuristic
from tamp.search.base import (SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, Space,
                              trace_back)

BOOST = 1000


def search(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics) -> SearchResult:
    initial = space.initial()
    parents: dict = {}
    # When a state is its symbolic part, closed states can be skipped before they are made.
    key_is_symbolic = getattr(space, "key_is_symbolic", False)
    closed_symbolic: set[int] = set()
    tiebreak = count()
    # An entry: (parent's h, tiebreak, parent key, parent state, operator, symbolic successor).
    # The successor state is made only when the entry is taken.
    regular: list = [(0.0, next(tiebreak), None, None, None, 0)]
    preferred: list = []
    best_h = math.inf
    boost = 0
    turn = 0
    pop, push = heapq.heappop, heapq.heappush
    while regular or preferred:
        deadline.check()
        use_preferred = preferred and (boost > 0 or turn % 2 == 1 or not regular)
        turn += 1
        if use_preferred:
            boost = max(0, boost - 1)
            _, _, parent_key, parent, operator, symbolic = pop(preferred)
        else:
            _, _, parent_key, parent, operator, symbolic = pop(regular)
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
        h, preferred_ops = heuristic(space.symbolic(state))
        stats.evaluations += 1
        if h == math.inf:
            stats.dead_ends += 1
            continue
        if h < best_h:
            if best_h != math.inf and preferred_ops is not None:
                boost += BOOST
            best_h = h
        stats.expansions += 1
        preferred_indices = {op.index for op in preferred_ops} if preferred_ops else ()
        for child_operator, child_symbolic in space.candidates(state):
            if child_symbolic in closed_symbolic:
                continue
            entry = (h, next(tiebreak), key, state, child_operator, child_symbolic)
            push(regular, entry)
            if child_operator.index in preferred_indices:
                push(preferred, entry)
    return SearchResult(UNSOLVABLE, statistics=stats)
