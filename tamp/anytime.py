"""Anytime plan improvement after the first plan, as LAMA does (Richter and Westphal 2010).

Weighted A* runs with decreasing weights (5, 3, 2, 1), each pruning every state whose cost
so far reaches the best plan's cost, so each plan it finds is strictly cheaper.  After the
last weight it goes on with weight 1 while that still improves; a weight-1 search that ends
without a plan has looked at every path cheaper than the best plan, so the best plan is then
optimal and the improvement stops.  It also stops at the deadline; the caller keeps the best
plan found.  Each search gets a fresh heuristic (a path-dependent one keeps no state from
the previous search).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from tamp.heuristics.base import Heuristic
from tamp.search.base import SOLVED, Deadline, SearchResult, SearchStatistics, SearchTimeout, Space

WEIGHTS = (5.0, 3.0, 2.0, 1.0)


@dataclass(frozen=True)
class Improvement:
    """One plan of an anytime run: its cost and length, when it was found, by what weight."""

    cost: float
    length: int
    seconds: float  # since the search started
    weight: float | None  # None: the first search's plan


def improve(space: Space, make_heuristic: Callable[[], Heuristic], first: SearchResult, deadline: Deadline,
            stats: SearchStatistics, started: float,
            on_plan: Callable[[SearchResult, Improvement], None] | None = None) -> tuple[SearchResult, list[Improvement], bool]:
    """The best plan after improving on `first` until the deadline; every plan found (the
    first one too), and whether the best is proven optimal."""
    from tamp.search import astar

    best = first
    found = [Improvement(first.cost, len(first.plan), time.perf_counter() - started, None)]
    weights = list(WEIGHTS)
    proven = False
    try:
        while weights:
            weight = weights.pop(0)
            result = astar.search(space, make_heuristic(), deadline, stats, weight, bound=best.cost)
            if result.status == SOLVED and result.cost < best.cost:
                best = result
                found.append(Improvement(result.cost, len(result.plan), time.perf_counter() - started, weight))
                if on_plan is not None:
                    on_plan(result, found[-1])
                if not weights:
                    weights.append(1.0)  # weight 1 again, while it improves
            elif weight == 1.0:
                proven = result.status != SOLVED  # no cheaper plan exists
                break
    except SearchTimeout:
        pass
    return best, found, proven
