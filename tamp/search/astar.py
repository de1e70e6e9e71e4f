"""A* and weighted A*: f = g + w * h, with re-opening when a cheaper path is found.

With w = 1 and an admissible heuristic the first goal taken from the open list is optimal.
Ties on f prefer smaller h, then first-in first-out.
"""

from __future__ import annotations

import heapq
import math
from itertools import count

from tamp.heuristics.base import Heuristic, notify
from tamp.search.base import (SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, Space, realized,
                              trace_back)


def search(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
           weight: float = 1.0, bound: float = math.inf) -> SearchResult:
    """A* (weighted by `weight`); with a `bound`, only plans cheaper than it (states whose
    cost so far reaches it are pruned: the anytime search's later iterations)."""
    initial = space.initial()
    start_key = space.key(initial)
    h, _ = heuristic(space.symbolic(initial))
    stats.evaluations += 1
    if h == math.inf:
        return SearchResult(UNSOLVABLE, statistics=stats)
    parents = {start_key: (None, None, initial)}
    best_g = {start_key: 0}
    h_values = {start_key: h}
    tiebreak = count()
    open_list = [(weight * h, h, next(tiebreak), 0, start_key)]
    pop, push = heapq.heappop, heapq.heappush
    expanded_g: dict = {}
    while open_list:
        deadline.check()
        _, _, _, g, key = pop(open_list)
        if g > best_g[key]:
            continue
        state = parents[key][2]
        if space.is_goal(state):
            plan, path = trace_back(key, parents, space)
            return SearchResult(SOLVED, plan, path, stats)
        if key in expanded_g:
            stats.reopenings += 1
        expanded_g[key] = g
        stats.expansions += 1
        for operator, child in realized(space, state, space.candidates(state), stats):
            child_key = space.key(child)
            child_g = g + operator.cost
            if child_g >= bound:
                continue
            known = best_g.get(child_key)
            if known is not None and known <= child_g:
                continue
            child_h = h_values.get(child_key)
            if child_h is None:
                notify(heuristic, space.symbolic(state), space.symbolic(child))
                child_h, _ = heuristic(space.symbolic(child))
                stats.evaluations += 1
                h_values[child_key] = child_h
            if child_h == math.inf:
                stats.dead_ends += 1
                continue
            best_g[child_key] = child_g
            parents[child_key] = (key, operator, child)
            push(open_list, (child_g + weight * child_h, child_h, next(tiebreak), child_g, child_key))
    return SearchResult(UNSOLVABLE, statistics=stats)
