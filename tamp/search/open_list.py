"""The open list of the greedy searches: all entries, plus those reached by preferred operators.

Two priority queues take turns; a boost gives the preferred queue extra turns (Fast
Downward's alternation open list, boosted by 1000 whenever the best heuristic value
improves).  Entries are tuples whose second item is a unique counter, so ties break
first-in first-out and runs are deterministic.
"""

from __future__ import annotations

import heapq

BOOST = 1000


class AlternatingOpenList:
    def __init__(self) -> None:
        self.regular: list[tuple] = []
        self.preferred: list[tuple] = []
        self.boost_left = 0
        self.turn = 0

    def __bool__(self) -> bool:
        return bool(self.regular or self.preferred)

    def push(self, entry: tuple, preferred: bool) -> None:
        heapq.heappush(self.regular, entry)
        if preferred:
            heapq.heappush(self.preferred, entry)

    def pop(self) -> tuple:
        use_preferred = self.preferred and (self.boost_left > 0 or self.turn % 2 == 1 or not self.regular)
        self.turn += 1
        if use_preferred:
            self.boost_left = max(0, self.boost_left - 1)
            return heapq.heappop(self.preferred)
        return heapq.heappop(self.regular)

    def boost(self) -> None:
        self.boost_left += BOOST
