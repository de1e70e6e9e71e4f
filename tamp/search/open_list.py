"""The open list of the greedy searches: all entries, plus those reached by preferred operators.

Two priority queues take turns; a boost gives the preferred queue `boost` extra turns
whenever the best heuristic value improves, and boosts add up (Fast Downward's alternation
open list).  Fast Downward's defaults are kept: no boost in eager greedy search
(`eager_greedy`), 1000 in lazy greedy search (`lazy_greedy`, LAMA).  A boost in eager
search makes it take only preferred successors for thousands of expansions: on IPC
driverlog p02 it expanded 2275 states with a boost of 1000 and 30 without (Fast Downward's
eager_greedy with preferred operators: 31).  Entries are tuples whose second item is a
unique counter, so ties break first-in first-out and runs are deterministic.
"""

from __future__ import annotations

import heapq

EAGER_BOOST = 0
LAZY_BOOST = 1000


class AlternatingOpenList:
    def __init__(self, boost: int) -> None:
        self.boost_amount = boost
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
        self.boost_left += self.boost_amount


class TypeBuckets:
    """Type-based exploration (Xie, Mueller, Holte and Imai 2014): entries grouped by a type
    (LAMA with it: the hFF value and g); a pop takes a random entry of a random type.

    Greedy queues expand a plateau or a local minimum state by state, in the heuristic's
    order; this queue samples every part of the search space reached so far, in proportion
    to the number of types rather than of states, so a turn of it now and then leaves a
    plateau the heuristic cannot tell apart.  The random numbers come from a generator of
    its own with a fixed seed, so runs are deterministic.
    """

    def __init__(self, seed: int = 0) -> None:
        self.buckets: dict[tuple, list[tuple]] = {}
        self.kinds: list[tuple] = []  # the types with entries, for a uniform choice
        self.size = 0
        import random  # here: only --search lama-typed needs it, and it is 1.5 ms of start-up

        self.random = random.Random(seed)

    def __len__(self) -> int:
        return self.size

    def push(self, kind: tuple, entry: tuple) -> None:
        bucket = self.buckets.get(kind)
        if bucket is None:
            bucket = self.buckets[kind] = []
            self.kinds.append(kind)
        bucket.append(entry)
        self.size += 1

    def pop(self) -> tuple:
        which = self.random.randrange(len(self.kinds))
        kind = self.kinds[which]
        bucket = self.buckets[kind]
        chosen = self.random.randrange(len(bucket))
        bucket[chosen], bucket[-1] = bucket[-1], bucket[chosen]
        entry = bucket.pop()
        self.size -= 1
        if not bucket:
            del self.buckets[kind]
            self.kinds[which] = self.kinds[-1]
            self.kinds.pop()
        return entry


class PriorityAlternation:
    """Fast Downward's alternation open list over several sub-queues: each pop takes the
    best entry of the non-empty sub-queue with the lowest priority and raises that
    priority by one; a boost lowers the priority of every preferred-only sub-queue by
    `boost` (LAMA: one regular and one preferred-only queue per heuristic).  With `typed`,
    a type-based queue (``TypeBuckets``) takes its turns among them, last in the order."""

    def __init__(self, preferred_only: list[bool], boost: int, typed: TypeBuckets | None = None) -> None:
        self.queues: list[list[tuple]] = [[] for _ in preferred_only]
        self.preferred_only = preferred_only
        self.priorities = [0] * (len(preferred_only) + 1)
        self.boost_amount = boost
        self.typed = typed

    def __bool__(self) -> bool:
        return any(self.queues) or bool(self.typed)

    def push(self, keys: list[float], entry: tuple, preferred: bool, kind: tuple | None = None) -> None:
        """`entry` into every regular queue (and every preferred-only one if `preferred`),
        keyed by that queue's value in `keys` (one per queue); into the type-based queue,
        if there is one, under `kind`."""
        for queue, key, only in zip(self.queues, keys, self.preferred_only):
            if preferred or not only:
                heapq.heappush(queue, (key, *entry))
        if self.typed is not None:
            self.typed.push(kind, entry)

    def pop(self) -> tuple:
        turns = [k for k, queue in enumerate(self.queues) if queue]
        if self.typed:
            turns.append(len(self.queues))
        best = min(turns, key=lambda k: self.priorities[k])
        self.priorities[best] += 1
        if best == len(self.queues):
            return self.typed.pop()
        return heapq.heappop(self.queues[best])[1:]

    def boost(self) -> None:
        for k, only in enumerate(self.preferred_only):
            if only:
                self.priorities[k] -= self.boost_amount
