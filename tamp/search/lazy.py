"""Lazy greedy best-first search with preferred operators (as in LAMA's first iteration).

Successors are queued with their parent's heuristic value and evaluated only when taken
from the open list, so a state costs one evaluation, which also yields its preferred
operators.  Preferred successors also go into a second open list that takes turns with the
first and is boosted whenever the best heuristic value improves.  It is LAMA's search
(``tamp.search.lama``) with one heuristic.
"""

from __future__ import annotations

from tamp.heuristics.base import Heuristic
from tamp.search.base import Deadline, SearchResult, SearchStatistics, Space


def search(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics) -> SearchResult:
    from tamp.search import lama

    return lama.search(space, [heuristic], deadline, stats)
