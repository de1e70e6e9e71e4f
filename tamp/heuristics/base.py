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


class Alternated:
    """Several heuristics a search alternates between (LAMA: hFF and landmark count); as a
    single heuristic it is the first member's value."""

    admissible = False

    def __init__(self, members: list[Heuristic]) -> None:
        self.members = members
        self.name = "+".join(member.name for member in members)

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        return self.members[0](state)

    def notify(self, parent: int, child: int) -> None:
        for member in self.members:
            notify(member, parent, child)


def notify(heuristic: Heuristic, parent: int, child: int) -> None:
    """Tell a path-dependent heuristic (landmark count) that the search went from `parent`
    to `child`; others ignore it."""
    tell = getattr(heuristic, "notify", None)
    if tell is not None:
        tell(parent, child)
