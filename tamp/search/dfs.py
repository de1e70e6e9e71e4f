"""Depth-first search: always extend the newest partial plan, best heuristic value first.

This is the progressive, JSHOP2-like behaviour of the seed paper: the planner commits to a
sequence and backtracks (symbolically) only when the newest state has no untried
successor.  States seen before anywhere are not entered again, so the search ends on a
finite space; the number of symbolic backtracks is counted.
"""

from __future__ import annotations

import math

from tamp.heuristics.base import Heuristic, notify
from tamp.search.base import (SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, Space, realized,
                              trace_back)


def search(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics) -> SearchResult:
    initial = space.initial()
    start_key = space.key(initial)
    parents = {start_key: (None, None, initial)}
    if space.is_goal(initial):
        return SearchResult(SOLVED, [], [initial], stats)
    # Each frame: (key, state, iterator over its ordered successors).
    stack = [(start_key, initial, iter(_ordered(space, heuristic, initial, stats)))]
    # Symbolic states on the current path: a hybrid state may differ from one of them only in
    # geometry, and going round such a cycle never helps (geometric backtracking revisits
    # geometric choices along the path instead).
    track_path = not getattr(space, "key_is_symbolic", False)  # classical: the closed set suffices
    on_path = {space.symbolic(initial)}
    path_symbolic = [space.symbolic(initial)]
    while stack:
        deadline.check()
        key, state, successors = stack[-1]
        untried = ((op, symbolic) for op, symbolic in successors if not (track_path and symbolic in on_path))
        for operator, child in realized(space, state, untried, stats):
            symbolic = space.symbolic(child)
            child_key = space.key(child)
            if child_key in parents:
                continue
            parents[child_key] = (key, operator, child)
            if space.is_goal(child):
                plan, path = trace_back(child_key, parents, space)
                return SearchResult(SOLVED, plan, path, stats)
            stack.append((child_key, child, iter(_ordered(space, heuristic, child, stats))))
            if track_path:
                on_path.add(symbolic)
                path_symbolic.append(symbolic)
            break
        else:
            stack.pop()
            if track_path:
                on_path.discard(path_symbolic.pop())
            if stack:
                stats.backtracks += 1
    return SearchResult(UNSOLVABLE, statistics=stats)


def _ordered(space: Space, heuristic: Heuristic, state, stats: SearchStatistics) -> list:
    """The candidate successors of ``state``, lowest heuristic value first, dead ends dropped."""
    stats.expansions += 1
    ranked = []
    for position, (operator, symbolic) in enumerate(space.candidates(state)):
        notify(heuristic, space.symbolic(state), symbolic)
        h, _ = heuristic(symbolic)
        stats.evaluations += 1
        if h == math.inf:
            stats.dead_ends += 1
            continue
        ranked.append((h, position, operator, symbolic))
    ranked.sort(key=lambda item: (item[0], item[1]))
    return [(operator, symbolic) for _, _, operator, symbolic in ranked]
