"""What the search engines share: the state-space interface, statistics, limits and results.

Engines never look inside a state.  A *space* gives them the initial state, successors,
the goal test, the symbolic part a heuristic reads, and the key used for duplicate
detection.  For a classical task a state is its bitset; for a hybrid task it is a
symbolic bitset plus a geometric state (``tamp.hybrid``) -- the engines are the same.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable, Iterable, Iterator
from typing import Any, Protocol

from tamp.records import Record
from tamp.task import Operator

SOLVED = "solved"
UNSOLVABLE = "unsolvable"
TIMEOUT = "timeout"


class Space(Protocol):
    """A state space seen by the engines.

    Generating a successor has two steps so that costly checks happen only for the
    successors an engine actually takes: ``candidates`` lists the operators whose symbolic
    preconditions hold with the symbolic successor (cheap), ``realize`` makes the full
    successor state, or returns None when it cannot be made (e.g. a geometric
    precondition fails).
    """

    def initial(self) -> Any: ...

    def candidates(self, state: Any) -> Iterable[tuple[Operator, int]]: ...

    def realize(self, state: Any, operator: Operator, symbolic: int) -> Any | None: ...

    def is_goal(self, state: Any) -> bool: ...

    def symbolic(self, state: Any) -> int: ...

    def key(self, state: Any) -> Hashable: ...


class SearchStatistics(Record):
    _fields = ("expansions", "generations", "evaluations", "reopenings", "dead_ends", "unrealized", "backtracks")

    def __init__(self, expansions: int = 0, generations: int = 0, evaluations: int = 0, reopenings: int = 0,
                 dead_ends: int = 0, unrealized: int = 0, backtracks: int = 0) -> None:
        self.expansions = expansions
        self.generations = generations
        self.evaluations = evaluations
        self.reopenings = reopenings
        self.dead_ends = dead_ends
        self.unrealized = unrealized  # candidates whose successor could not be made
        self.backtracks = backtracks  # symbolic backtracks of depth-first search


class SearchResult(Record):
    _fields = ("status", "plan", "states", "statistics")

    def __init__(self, status: str, plan: list[Operator] | None = None, states: list[Any] | None = None,
                 statistics: SearchStatistics | None = None) -> None:
        self.status = status
        self.plan: list[Operator] = [] if plan is None else plan
        self.states: list[Any] = [] if states is None else states  # along the plan, initial state first
        self.statistics = SearchStatistics() if statistics is None else statistics

    @property
    def cost(self) -> int:
        return sum(operator.cost for operator in self.plan)


class SearchTimeout(Exception):
    """Raised inside an engine when its time limit has passed."""


class WorkExhausted(SearchTimeout):
    """Raised inside an engine when its work budget (`Deadline.work_limit`) is spent."""


class Deadline:
    """A cheap time-limit check: reads the clock only every ``stride`` calls.

    ``progress``, if given, is called about every ``progress_every`` seconds so that a long
    run can show that it is alive.
    """

    def __init__(self, seconds: float | None, stride: int = 32,
                 progress: "Callable[[float], None] | None" = None, progress_every: float = 5.0) -> None:
        self.start = time.perf_counter()
        self.end = None if seconds is None else self.start + seconds
        self.stride = stride
        self.progress = progress
        self.progress_every = progress_every
        self.next_progress = self.start + progress_every
        # The checks so far (a search's steps and geometric calls): the clock is read every
        # `stride` of them, and a budget of them does not depend on the machine's speed
        # (`WorkExhausted` past `work_limit`).
        self.work = 0
        self.work_limit: int | None = None

    def check(self) -> None:
        self.work += 1
        if self.work_limit is not None and self.work > self.work_limit:
            raise WorkExhausted
        if self.work % self.stride:
            return
        now = time.perf_counter()
        if self.end is not None and now > self.end:
            raise SearchTimeout
        if self.progress is not None and now >= self.next_progress:
            self.next_progress = now + self.progress_every
            self.progress(now - self.start)


def realized(space: Space, state: Any, candidates: Iterable[tuple[Operator, int]],
             stats: SearchStatistics) -> Iterator[tuple[Operator, Any]]:
    """The successors among ``candidates`` that can be made, counting those that cannot."""
    for operator, symbolic in candidates:
        child = space.realize(state, operator, symbolic)
        if child is None:
            stats.unrealized += 1
            continue
        stats.generations += 1
        yield operator, child


def trace_back(goal_key: Hashable, parents: dict, space: Space) -> tuple[list[Operator], list[Any]]:
    """The plan to the goal and its states, initial state first.

    Follows ``parents[key] = (parent_key, operator, state)``, unless the space's states know
    their own history (``space.plan_of``): hybrid states do, because geometric backtracking
    can give a state a new chain of ancestors that the engine never saw.
    """
    plan_of = getattr(space, "plan_of", None)
    if plan_of is not None:
        return plan_of(parents[goal_key][2])
    plan: list[Operator] = []
    path: list[Any] = []
    key = goal_key
    while True:
        parent_key, operator, state = parents[key]
        path.append(state)
        if operator is None:
            break
        plan.append(operator)
        key = parent_key
    plan.reverse()
    path.reverse()
    return plan, path
