"""The robot package's geometric state: which workcell, and where everything is.

The planner keeps thousands of states and compares and hashes them to detect duplicates,
so the state must be an immutable value.  The `Workcell` (PyBullet client, FCL models,
scene) is neither immutable nor cheap to compare, and there is one per scene per process,
so it is carried along but compared and hashed by identity only (`cell_id`); the part that
changes from state to state is the `GeometricState`.

A workcell serves every run in a process that uses its scene and settings, so what one run
costs (`tally`: calls, failures, IK, paths, trees) is not kept there but in the run's
states: the initial-state builder makes a new tally, and every state derived from that
state shares it.  It is an accumulator, not part of the state's value (never compared).

Plan outputs read `state.cell.scene` and `state.geometry`; keep those names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from attachments.robot.state import GeometricState
from attachments.robot.witnesses import PrimitiveStats

if TYPE_CHECKING:  # the workcell module pulls in PyBullet, FCL and OMPL
    from attachments.robot.workcell import Workcell


BASE_ENTITY = "@base"  # the entity of the base's station ('@' is in no PDDL or scene name)


@dataclass(frozen=True)
class RobotState:
    """A workcell (by identity) and the arms' configurations and objects' placements."""

    cell: "Workcell" = field(compare=False, repr=False)
    geometry: GeometricState
    tally: PrimitiveStats = field(default_factory=PrimitiveStats, compare=False, repr=False)  # this run's
    cell_id: int = field(init=False)  # id(cell): equal states are states of one workcell

    def __post_init__(self) -> None:
        object.__setattr__(self, "cell_id", id(self.cell))

    def __hash__(self) -> int:  # the geometry keeps its hash: states are hashed for every memoised check
        return hash(self.geometry) ^ self.cell_id

    @property
    def here(self) -> "Workcell":
        """The workcell of the station the base stands at (the workcell itself for a base
        that never moves)."""
        return self.cell.at_station(self.geometry.station)

    def entities(self) -> dict[str, object]:
        """Each hand's configuration and each movable object's placement, by name, and
        where the base stands (BASE_ENTITY) if it can drive.

        Failures name these entities as culprits; the planner compares their values.
        """
        found: dict[str, object] = {**dict(self.geometry.arms), **dict(self.geometry.objects)}
        if self.cell.scene.stations:
            found[BASE_ENTITY] = self.geometry.station
        return found

    def entity_of(self, name: str) -> str | None:
        """The entity a problem object stands for (a hand, a movable object; the benchmark
        scenes' names by import rule ii: rs2 -> stick_red2), None for anything else: the
        planner tells by it which actions act on what a failure blamed."""
        from attachments.robot.benchmark_import import match_name

        if name in self.cell.scene.robot.hands:
            return name
        return match_name(name, self._movable_names())

    def _movable_names(self) -> tuple[str, ...]:
        return tuple(spec.name for spec in self.cell.scene.objects)

    def with_geometry(self, geometry: GeometricState) -> RobotState:
        """The same workcell with a new geometric component (what every effect returns)."""
        return RobotState(self.cell, geometry, self.tally)
