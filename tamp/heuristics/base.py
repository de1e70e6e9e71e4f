"""What every heuristic offers the search engines."""

from __future__ import annotations

from typing import Protocol

from tamp.task import Operator


class Heuristic(Protocol):
    name: str
    admissible: bool

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        """Estimate the cost to a goal from ``state``; the list holds preferred operators, if any."""
        ...
