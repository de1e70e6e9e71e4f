"""Eager greedy best-first search, with a second open list for preferred successors.

States are evaluated when generated.  When the heuristic names preferred operators,
successors reached by them also go into a preferred open list; the two lists take turns,
and each improvement of the best heuristic value gives the preferred list 1000 extra turns
(Fast Downward's "boost").  Ties break first-in first-out, so runs are deterministic.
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
    h, initial_preferred = heuristic(space.symbolic(initial))
    stats.evaluations += 1
    start_key = space.key(initial)
    parents = {start_key: (None, None, initial)}
    if h == math.inf:
        return SearchResult(UNSOLVABLE, statistics=stats)
    tiebreak = count()
    regular: list = [(h, next(tiebreak), start_key, initial_preferred)]
    preferred: list = []
    best_h = h
    boost = 0
    turn = 0
    pop = heapq.heappop
    push = heapq.heappush
    closed: set = set()
    while regular or preferred:
        deadline.check()
        use_preferred = preferred and (boost > 0 or turn % 2 == 1 or not regular)
        turn += 1
        if use_preferred:
            boost = max(0, boost - 1)
            _, _, key, preferred_ops = pop(preferred)
        else:
            _, _, key, preferred_ops = pop(regular)
        if key in closed:
            continue
        closed.add(key)
        state = parents[key][2]
        if space.is_goal(state):
            plan, path = trace_back(key, parents, space)
            return SearchResult(SOLVED, plan, path, stats)
        stats.expansions += 1
        preferred_set = {op.index for op in preferred_ops} if preferred_ops else ()
        for operator, symbolic in space.candidates(state):
            child = space.realize(state, operator, symbolic)
            if child is None:
                stats.unrealized += 1
                continue
            stats.generations += 1
            child_key = space.key(child)
            if child_key in parents:
                continue
            parents[child_key] = (key, operator, child)
            child_h, child_preferred = heuristic(space.symbolic(child))
            stats.evaluations += 1
            if child_h == math.inf:
                stats.dead_ends += 1
                continue
            if space.is_goal(child):
                plan, path = trace_back(child_key, parents, space)
                return SearchResult(SOLVED, plan, path, stats)
            entry = (child_h, next(tiebreak), child_key, child_preferred)
            push(regular, entry)
            if operator.index in preferred_set:
                push(preferred, entry)
            if child_h < best_h:
                best_h = child_h
                if preferred_set:
                    boost += BOOST
    return SearchResult(UNSOLVABLE, statistics=stats)
