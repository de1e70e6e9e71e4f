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

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from attachments.robot.pose import UprightPose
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

        Failures name these entities as culprits; the planner compares their values.  A
        resting object that looks the same at every heading has its heading left out, as
        in `search_key`: a failure it was blamed for holds at every heading.
        """
        found: dict[str, object] = {**dict(self.geometry.arms), **dict(self._placements())}
        if self.cell.scene.stations:
            found[BASE_ENTITY] = self.geometry.station
        return found

    def search_key(self) -> tuple[int, int, tuple]:
        """The workcell, the base's station and every object's placement (held ones by
        hand and grasp), not the arms' configurations, and without the heading of a
        resting object that looks the same at every heading (`Workcell.turn_free`).

        An arm is left wherever its last action ended, and every action plans its own
        path from there (RRT-Connect), so two states that differ only in where the arms
        were left offer the same actions.  Likewise a Hanoi disc turned about its peg.
        Without this the search entered the same towers again once per configuration and
        heading: Hanoi with 5 discs, which its geometry makes impossible, never ran out
        of states.  (The checks still see the true configurations and headings; an arm
        blamed for a failure sends geometric backtracking to the choice that left it there,
        as before.)
        """
        return self.cell_id, self.geometry.station, self._placements()

    def _placements(self) -> tuple[tuple[str, object], ...]:
        """The objects' placements, a turn-free resting object's at heading 0."""
        turn_free = self.cell.turn_free
        if not turn_free:
            return self.geometry.objects
        return tuple((name, replace(placement, yaw=0.0))
                     if name in turn_free and isinstance(placement, UprightPose) else (name, placement)
                     for name, placement in self.geometry.objects)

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
