"""LAMA's first iteration: lazy greedy best-first search alternating several heuristics.

As in Fast Downward's ``lazy_greedy([hff, hlm], preferred=[hff, hlm])`` (Richter and
Westphal 2010): each heuristic has a regular queue and a queue of preferred successors
(those reached by an operator some heuristic prefers), the queues take turns by FD's
alternation priorities, and every preferred queue is boosted by 1000 turns whenever any
heuristic reaches a value better than its best so far.  Successors are queued with their
parent's values and evaluated when taken; a state any heuristic finds a dead end is dropped.
Path-dependent heuristics (landmark count) are told each transition before they evaluate.
With one heuristic it is lazy greedy best-first search (``--search lazy-gbfs``).

``type_based``: one more queue takes turns, type-based exploration over the first
heuristic's value and g (``open_list.TypeBuckets``; ``--search lama-typed``).
"""

from __future__ import annotations

import math
from itertools import count

from tamp.heuristics.base import Heuristic, notify
from tamp.search.base import SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, Space, trace_back
from tamp.search.open_list import LAZY_BOOST, PriorityAlternation, TypeBuckets


def search(space: Space, heuristics: list[Heuristic], deadline: Deadline, stats: SearchStatistics,
           type_based: bool = False) -> SearchResult:
    initial = space.initial()
    parents: dict = {}
    depth: dict = {}  # key -> g (steps from the initial state), for the type-based queue
    key_is_symbolic = getattr(space, "key_is_symbolic", False)
    closed_symbolic: set[int] = set()
    tiebreak = count()
    open_list = PriorityAlternation([only for _ in heuristics for only in (False, True)], LAZY_BOOST,
                                    TypeBuckets() if type_based else None)
    # An entry: (tiebreak, parent key, parent state, operator, symbolic successor).
    open_list.push([0.0] * 2 * len(heuristics), (next(tiebreak), None, None, None, 0), False, (0.0, 0))
    best = [math.inf] * len(heuristics)
    while open_list:
        deadline.check()
        _, parent_key, parent, operator, symbolic = open_list.pop()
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
        if type_based:
            g = depth[key] = 0 if parent_key is None else depth[parent_key] + 1
        if space.is_goal(state):
            plan, path = trace_back(key, parents, space)
            return SearchResult(SOLVED, plan, path, stats)
        here = space.symbolic(state)
        if parent is not None:
            for heuristic in heuristics:
                notify(heuristic, space.symbolic(parent), here)
        values, preferred = [], set()
        for heuristic in heuristics:
            h, preferred_ops = heuristic(here)
            values.append(h)
            preferred.update(op.index for op in preferred_ops or ())
        stats.evaluations += 1
        if math.inf in values:
            stats.dead_ends += 1
            continue
        progress = False
        for k, h in enumerate(values):
            if h < best[k]:
                progress = progress or best[k] != math.inf
                best[k] = h
        if progress:
            open_list.boost()
        stats.expansions += 1
        keys = [h for h in values for _ in (0, 1)]
        # The successors' type: their parent's value (lazy) and their g.
        kind = (values[0], g + 1) if type_based else None
        for child_operator, child_symbolic in space.candidates(state):
            if child_symbolic in closed_symbolic:
                continue
            open_list.push(keys, (next(tiebreak), key, state, child_operator, child_symbolic),
                           child_operator.index in preferred, kind)
    return SearchResult(UNSOLVABLE, statistics=stats)
