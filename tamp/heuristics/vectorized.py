"""hadd's exploration with numpy, level by level, for tasks with many relaxed operators.

The pure-Python Dijkstra (``relaxation._Relaxation._costs``) spends about 100 ns
per (fact, watching operator) pair; on tidybot's 30 000 operators that is 8-20 ms a state.
Here one cost level at a time is done with array operations: the facts of the level, the
operators they complete, those operators' effects.  A numpy call costs a few microseconds
whatever its size, so this pays only when the levels are wide; ``relaxation`` uses it
above a size measured for that (``VECTORIZED_MIN_OPERATORS``), and imports this module, and
numpy with it, only then.

It computes what the Python version computes, supporters included.  There, the facts of a
cost level are read first-in first-out, an operator fires when its last precondition is
read, and a fact keeps the first supporter that reached it at its final cost.  So an
operator's firing is ordered by (level, position in that level of its last precondition,
operator index) -- the order in which the Python loop meets it -- and a fact's position in
its level is the order of (its supporter's firing, the fact's place in the supporter's
add list).  Both orders are kept as integer keys: ``order`` ranks firings across the whole
exploration, and a fact's ``key`` is ``order * width + place``.  Within a level, the
supporter of a fact is the candidate with the least (cost, firing order).  Operators of
cost 0 would add facts to the level being read; tasks with them keep the Python version.
"""

from __future__ import annotations

from itertools import chain

import numpy as np

# Above any cost an exploration reaches: the marker of an unreached fact.
UNREACHED = np.iinfo(np.int64).max // 4


def _padded(rows: list[tuple[int, ...]], width: int, filler: int) -> np.ndarray:
    """The rows as a matrix of `width` columns, short rows filled with `filler` (built with
    array operations: a Python loop over tidybot's 30 000 rows takes a tenth of a second)."""
    lengths = np.fromiter(map(len, rows), dtype=np.int64, count=len(rows))
    flat = np.fromiter(chain.from_iterable(rows), dtype=np.int64, count=int(lengths.sum()))
    starts = np.cumsum(lengths) - lengths
    matrix = np.full((len(rows), width), filler, dtype=np.int64)
    matrix[np.repeat(np.arange(len(rows)), lengths), np.arange(len(flat)) - np.repeat(starts, lengths)] = flat
    return matrix


def _column_max(matrix: np.ndarray) -> np.ndarray:
    """The maximum of each row of a narrow matrix (column by column: numpy's reduction along
    a short axis is several times slower)."""
    result = matrix[:, 0].copy()
    for column in range(1, matrix.shape[1]):
        np.maximum(result, matrix[:, column], out=result)
    return result


def _column_sum(matrix: np.ndarray) -> np.ndarray:
    """The sum of each row of a narrow matrix (as `_column_max`)."""
    result = matrix[:, 0].copy()
    for column in range(1, matrix.shape[1]):
        result += matrix[:, column]
    return result


def worth_it(pre_lists: list[tuple[int, ...]], add_lists: list[tuple[int, ...]]) -> bool:
    """Whether the padded matrices (`VectorizedAdditive`) stay within 3 times the lists' size:
    a few operators with many more preconditions or effects than the rest would make most of
    every row padding."""
    def compact(rows: list[tuple[int, ...]]) -> bool:
        return max(map(len, rows), default=0) * len(rows) <= 3 * max(1, sum(map(len, rows)))

    return compact(pre_lists) and compact(add_lists)


class VectorizedAdditive:
    """The arrays of a task's relaxed operators (``relaxation._Relaxation``'s lists).

    Preconditions and effects are rows of padded matrices, so that the rows of many
    operators are read with one index operation; the padding points at an extra fact,
    ``num_facts``, of cost 0 and never read (a precondition), or never improved (an effect).
    A fact's watching operators stay one array per fact: their numbers differ too much."""

    def __init__(self, num_facts: int, pre_lists: list[tuple[int, ...]], add_lists: list[tuple[int, ...]],
                 op_costs: list[int], watchers: list[list[int]]) -> None:
        self.num_facts = num_facts
        self.num_operators = len(pre_lists)
        self.watchers = [np.array(row, dtype=np.int64) for row in watchers]
        self.no_watchers = np.zeros(0, dtype=np.int64)
        self.pre_counts = np.array([len(row) for row in pre_lists], dtype=np.int64)
        self.pre = _padded(pre_lists, max(map(len, pre_lists), default=0), num_facts)
        self.add = _padded(add_lists, max(map(len, add_lists), default=0), num_facts)
        self.width = self.add.shape[1] + 1
        self.op_costs = np.array(op_costs, dtype=np.int64)

    def explore(self, true_facts: list[int], free: list[tuple[int, int, int]], goal_facts: tuple[int, ...]
                ) -> tuple[np.ndarray, np.ndarray]:
        """Costs (``UNREACHED`` where unreached) and supporters (-1 where none) of the facts,
        exact at least for every fact of cost up to the costliest goal fact.

        ``free`` holds what the operators without preconditions did before the first level,
        as (fact, cost, supporter) in the order the Python version does it.  Each level
        touches its facts' watching operators once (a count per operator), and the operators
        that fire there once more (their preconditions' costs, and which of them was read
        last)."""
        num_facts, num_operators, width = self.num_facts, self.num_operators, self.width
        # One more fact at the end: the padding of the matrices (cost 0, read at no level).
        cost = np.full(num_facts + 1, UNREACHED, dtype=np.int64)
        cost[num_facts] = 0
        supporter = np.full(num_facts + 1, -1, dtype=np.int64)
        key = np.zeros(num_facts + 1, dtype=np.int64)  # order of reading within a level
        position = np.full(num_facts + 1, -1, dtype=np.int64)  # place in its level, once read
        # The first level is read in fact order; free operators fire before it (orders 0..).
        cost[true_facts] = 0
        key[true_facts] = true_facts
        order = 0
        for fact, fact_cost, relaxed in free:
            if fact_cost < cost[fact]:
                cost[fact], supporter[fact], key[fact] = fact_cost, relaxed, order * width
            order += 1
        done = np.zeros(num_facts + 1, dtype=bool)
        done[num_facts] = True
        remaining = self.pre_counts.copy()
        least = np.full(num_facts + 1, UNREACHED, dtype=np.int64)  # scratch, reset after each use
        goals = np.array(goal_facts, dtype=np.int64)
        watchers, no_watchers, pre, add = self.watchers, self.no_watchers, self.pre, self.add
        op_costs = self.op_costs
        level = 0
        read = no_watchers  # the facts of the level before
        while True:
            if not goals.size or cost[goals].max() <= level:
                break  # every goal fact has its final cost: what is left costs more
            facts = ((cost == level) & ~done).nonzero()[0]
            done[facts] = True
            facts = facts[key[facts].argsort(kind="stable")]
            position[read] = -1
            position[facts] = np.arange(len(facts))
            read = facts
            watching = np.concatenate([watchers[fact] for fact in facts.tolist()] or [no_watchers])
            np.subtract.at(remaining, watching, 1)
            candidates = watching[remaining[watching] == 0]  # an operator twice if two preconditions are here
            if candidates.size:
                # The last precondition read orders an operator's firing: sort by (that
                # position, operator) in one integer, which also drops the repeated ones.
                last = _column_max(position.take(pre.take(candidates, axis=0)))
                sequence = np.sort(last * num_operators + candidates)
                if len(sequence) > 1:
                    sequence = sequence[np.concatenate(([True], sequence[1:] != sequence[:-1]))]
                firing = sequence % num_operators
                count = len(firing)
                new_costs = _column_sum(cost.take(pre.take(firing, axis=0))) + op_costs.take(firing)
                effects = add.take(firing, axis=0)
                fired, places = (new_costs[:, None] < cost.take(effects)).nonzero()
                if fired.size:
                    effects, effect_costs = effects[fired, places], new_costs[fired]
                    # Per fact the least cost, and of those the first firing (the entries are
                    # in firing order).
                    np.minimum.at(least, effects, effect_costs)
                    cheapest = (least[effects] == effect_costs).nonzero()[0]
                    least[effects] = UNREACHED
                    np.minimum.at(least, effects[cheapest], cheapest)
                    wins = cheapest[least[effects[cheapest]] == cheapest]
                    least[effects] = UNREACHED
                    effects = effects[wins]
                    cost[effects] = effect_costs[wins]
                    supporter[effects] = firing[fired[wins]]
                    key[effects] = (order + fired[wins]) * width + places[wins]
                order += count
            pending = cost[~done]
            pending = pending[pending < UNREACHED]
            if not pending.size:
                break
            level = int(pending.min())
        return cost[:num_facts], supporter[:num_facts]
