"""A disjunctive goal searched one alternative at a time, in turns of growing length.

A goal that is a disjunction of conjunctions (the RA-L blocksworld's "the tower on the
table, or on either tray") is compiled into one ground goal action per alternative
(``tamp.grounding.GOAL_ACTION``).  A heuristic then steers to the alternative that looks
cheapest symbolically, and with attachments that may be one the geometry rules out deep
down (a tower that outgrows the arms' reach on one tray only), where a depth-first search
that does not exhaust its space never turns to another.  So with attachments and several
alternatives, each alternative gets a search of its own, on the task with the other goal
actions blocked, in turns: every alternative a budget of work (the search's steps and
geometric calls, counted by its deadline: the same on any machine), then again with twice
the budget, until one is solved.  An alternative whose search space is exhausted drops out, and
when all have, the space may deepen (``HybridSpace.deepen``) and they start again.  The
searches share the space, so geometric answers memoised in one turn serve the next; a
problem with one alternative costs at most about twice the alternatives' count more
than a search for it alone would.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from tamp.heuristics.base import Heuristic
from tamp.records import Record, replace
from tamp.search.base import SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, WorkExhausted
from tamp.task import Operator, Task, mask

FIRST_TURN = 256  # work (checks of the deadline) of each alternative's first turn; doubled every round
BLOCKED = "<another goal alternative is searched>"

Engine = Callable[[Any, Heuristic, Deadline, SearchStatistics], SearchResult]


class TurnsReport(Record):
    """What the turns did, for the statistics: the alternatives, which one was solved
    (1-based, in the problem's order), how many turns ran, the exhausted ones."""

    _fields = ("alternatives", "solved", "turns", "exhausted")

    def __init__(self, alternatives: int, solved: int | None = None, turns: int = 0,
                 exhausted: tuple[int, ...] = ()) -> None:
        self.alternatives = alternatives
        self.solved = solved
        self.turns = turns
        self.exhausted = exhausted


def goal_operators(task: Task, goal_action: str) -> list[Operator]:
    """The ground goal actions: one per alternative of a disjunctive goal."""
    return [op for op in task.operators if op.schema == goal_action]


def task_for(task: Task, keep: Operator, goal_action: str) -> Task:
    """The task whose goal is `keep`'s alternative, as a conjunction of facts: a path-
    dependent heuristic (the landmark count) must see them as goals, which it requires again
    when they are undone, not as the preconditions of a goal action, which it does not.
    The goal actions need a fact that never holds (the new last fact), so that the
    operators keep their indices (the space's geometry is indexed by them)."""
    blocked = len(task.facts)
    operators = [op if op.schema != goal_action else replace(op, pre_facts=op.pre_facts + (blocked,))
                 for op in task.operators]
    return replace(task, facts=[*task.facts, BLOCKED], operators=operators, goal=mask(keep.pre_facts),
                   goal_neg=mask(keep.neg_facts), goal_facts=tuple(sorted(keep.pre_facts)))


def search_in_turns(space: Any, task: Task, goal_action: str, make_heuristic: Callable[[Task], Heuristic],
                    engine: Engine, deadline: Deadline, stats: SearchStatistics,
                    report: TurnsReport, first_turn: int = FIRST_TURN) -> SearchResult:
    """The module docstring's turns; raises SearchTimeout when the run's deadline passes."""
    goals = goal_operators(task, goal_action)
    tasks = [task_for(task, goal, goal_action) for goal in goals]
    report.alternatives = len(goals)
    while True:
        views = [space.for_task(variant) for variant in tasks]
        open_ = list(range(len(goals)))
        work = first_turn
        while open_:
            for k in list(open_):
                report.turns += 1
                result = _turn(views[k], make_heuristic(tasks[k]), engine, deadline, stats, work)
                if result is None:
                    continue
                if result.status == SOLVED:
                    report.solved = k + 1
                    return result
                open_.remove(k)
                report.exhausted = tuple(sorted({*report.exhausted, k + 1}))
            work *= 2
        if not space.deepen():
            return SearchResult(UNSOLVABLE, statistics=stats)
        report.exhausted = ()


def _turn(view: Any, heuristic: Heuristic, engine: Engine, deadline: Deadline, stats: SearchStatistics,
          work: int) -> SearchResult | None:
    """One search of at most `work` checks of the deadline (its steps and geometric calls,
    so that the turns do not depend on the machine's speed): its result, or None when the
    budget ran out first."""
    deadline.work_limit = deadline.work + work
    try:
        return engine(view, heuristic, deadline, stats)
    except WorkExhausted:
        return None
    finally:
        deadline.work_limit = None
