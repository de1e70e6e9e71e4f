"""The state space of a ground task with no attachments: a state is its fact bitset."""

from __future__ import annotations

from tamp.successors import SuccessorGenerator
from tamp.task import Operator, Task


class ClassicalSpace:
    key_is_symbolic = True

    def __init__(self, task: Task) -> None:
        self.task = task
        self.generator = SuccessorGenerator(task.operators)
        self.is_goal = task.is_goal

    def initial(self) -> int:
        return self.task.init

    def candidates(self, state: int) -> list[tuple[Operator, int]]:
        return [(operator, operator.apply(state)) for operator in self.generator.applicable(state)]

    @staticmethod
    def realize(state: int, operator: Operator, symbolic: int) -> int:
        return symbolic

    @staticmethod
    def symbolic(state: int) -> int:
        return state

    @staticmethod
    def key(state: int) -> int:
        return state
