"""Blind: 0 at a goal and the cheapest operator cost elsewhere, so A* with it is uniform-cost search."""

from __future__ import annotations

from tamp.task import Operator, Task


class BlindHeuristic:
    name = "blind"
    admissible = True

    def __init__(self, task: Task) -> None:
        self.is_goal = task.is_goal
        self.step = float(min((op.cost for op in task.operators), default=0))

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        return (0.0 if self.is_goal(state) else self.step), None
