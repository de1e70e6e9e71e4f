"""Goal count: how many goal facts are not yet true (negative goals included)."""

from __future__ import annotations

from tamp.task import Operator, Task


class GoalCountHeuristic:
    name = "goalcount"
    admissible = False

    def __init__(self, task: Task) -> None:
        self.goal = task.goal
        self.goal_neg = task.goal_neg

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        missing = (self.goal & ~state).bit_count() + (self.goal_neg & state).bit_count()
        return float(missing), None
