"""Eager greedy best-first search, with a second open list for preferred successors.

States are evaluated when generated.  When the heuristic names preferred operators,
successors reached by them also go into the preferred queue of an alternating open list
(``tamp.search.open_list``), which takes turns with the regular queue (no boost, as in
Fast Downward's eager greedy search).
"""

from __future__ import annotations

import math
from itertools import count

from tamp.heuristics.base import Heuristic, notify
from tamp.search.base import (SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, Space, realized,
                              trace_back)
from tamp.search.open_list import EAGER_BOOST, AlternatingOpenList


def search(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics) -> SearchResult:
    initial = space.initial()
    h, initial_preferred = heuristic(space.symbolic(initial))
    stats.evaluations += 1
    start_key = space.key(initial)
    parents = {start_key: (None, None, initial)}
    if h == math.inf:
        return SearchResult(UNSOLVABLE, statistics=stats)
    tiebreak = count()
    open_list = AlternatingOpenList(EAGER_BOOST)
    # An entry: (h, tiebreak, key, the state's preferred operators).
    open_list.push((h, next(tiebreak), start_key, initial_preferred), False)
    best_h = h
    closed: set = set()
    while open_list:
        deadline.check()
        _, _, key, preferred_ops = open_list.pop()
        if key in closed:
            continue
        closed.add(key)
        state = parents[key][2]
        if space.is_goal(state):
            plan, path = trace_back(key, parents, space)
            return SearchResult(SOLVED, plan, path, stats)
        stats.expansions += 1
        preferred_set = {op.index for op in preferred_ops} if preferred_ops else ()
        for operator, child in realized(space, state, space.candidates(state), stats):
            child_key = space.key(child)
            if child_key in parents:
                continue
            parents[child_key] = (key, operator, child)
            notify(heuristic, space.symbolic(state), space.symbolic(child))
            child_h, child_preferred = heuristic(space.symbolic(child))
            stats.evaluations += 1
            if child_h == math.inf:
                stats.dead_ends += 1
                continue
            if space.is_goal(child):
                plan, path = trace_back(child_key, parents, space)
                return SearchResult(SOLVED, plan, path, stats)
            open_list.push((child_h, next(tiebreak), child_key, child_preferred), operator.index in preferred_set)
            if child_h < best_h:
                best_h = child_h
                if preferred_set:
                    open_list.boost()
    return SearchResult(UNSOLVABLE, statistics=stats)
