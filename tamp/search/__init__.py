"""Search engines, chosen by name (``--search gbfs``), all over the same ``Space`` interface."""

from __future__ import annotations

from collections.abc import Callable

from tamp.heuristics.base import Heuristic
from tamp.search.base import Deadline, SearchResult, SearchStatistics, Space

Engine = Callable[[Space, Heuristic, Deadline, SearchStatistics, float], SearchResult]


def _gbfs(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
          weight: float) -> SearchResult:
    from tamp.search import gbfs
    return gbfs.search(space, heuristic, deadline, stats)


def _lazy(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
          weight: float) -> SearchResult:
    from tamp.search import lazy
    return lazy.search(space, heuristic, deadline, stats)


def _lama(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
          weight: float) -> SearchResult:
    from tamp.search import lama
    return lama.search(space, list(getattr(heuristic, "members", [heuristic])), deadline, stats)


def _lama_typed(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
                weight: float) -> SearchResult:
    from tamp.search import lama
    return lama.search(space, list(getattr(heuristic, "members", [heuristic])), deadline, stats, type_based=True)


def _astar(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
          weight: float) -> SearchResult:
    from tamp.search import astar
    return astar.search(space, heuristic, deadline, stats, 1.0)


def _wastar(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
          weight: float) -> SearchResult:
    from tamp.search import astar
    return astar.search(space, heuristic, deadline, stats, weight)


def _dfs(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics,
          weight: float) -> SearchResult:
    from tamp.search import dfs
    return dfs.search(space, heuristic, deadline, stats)


# The engines that alternate the chosen heuristic with the landmark count.
LAMA_ENGINES = frozenset({"lama", "lama-typed"})

ENGINES: dict[str, tuple[Engine, str]] = {
    "lama": (_lama, "LAMA's first iteration: lazy greedy best-first search alternating the heuristic (default hFF) "
                    "and the landmark count, each with a preferred-operator queue, boosted on progress"),
    "lama-typed": (_lama_typed, "lama with one more queue in its alternation: type-based exploration (Xie et al. "
                                "2014), a random successor of a random (hFF, g) type, which leaves plateaus "
                                "the heuristics cannot tell apart"),
    "lazy-gbfs": (_lazy, "lazy greedy best-first search with preferred operators (LAMA-style)"),
    "gbfs": (_gbfs, "eager greedy best-first search, preferred operators in a second queue taking turns (no boost, as Fast Downward)"),
    "astar": (_astar, "A*: optimal with an admissible heuristic (hmax, blind)"),
    "wastar": (_wastar, "weighted A*: f = g + w*h (w from --weight)"),
    "dfs": (_dfs, "depth-first search, successors tried best heuristic value first; when the best one's geometry fails blaming other objects, the actions on those come next"),
}


def run_engine(name: str, space: Space, heuristic: Heuristic, deadline: Deadline,
               stats: SearchStatistics, weight: float = 2.0) -> SearchResult:
    """Run engine ``name``; ``stats`` is filled in as it goes, so it is valid even after a timeout."""
    try:
        engine, _ = ENGINES[name]
    except KeyError:
        raise ValueError(f"unknown search '{name}'; choose one of {', '.join(ENGINES)}") from None
    return engine(space, heuristic, deadline, stats, weight)
