"""What a successful geometric predicate found, kept for the effect and
for the robot program.

A witness is the proof that a precondition such as can-move-pick holds: the
chosen grasp or pose and every path the action will execute. The matching
effect (is-picked, is-placed, ...) is computed from the witness alone, and
the paths are what an executor would run. Counters say what the answer cost,
for statistics like the paper's Table 1.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from attachments.robot.pose import Pose, UprightPose
from attachments.robot.state import Configuration

JointPath = tuple[Configuration, ...]


@dataclass(frozen=True)
class QueryCounters:
    """Work done by one predicate evaluation."""

    ik_queries: int = 0  # calls of RobotWorld.solve_ik (incl. line steps)
    ik_restarts: int = 0  # IK starts tried over those queries
    rrt_nodes: int = 0  # RRT-Connect tree vertices (2 for a direct segment)
    collision_checks: int = 0  # configurations tested by FCL
    seconds: float = 0.0

    def __add__(self, other: "QueryCounters") -> "QueryCounters":
        """The work of two stages of one evaluation (IK and lines, then the transit)."""
        return QueryCounters(self.ik_queries + other.ik_queries, self.ik_restarts + other.ik_restarts,
                             self.rrt_nodes + other.rrt_nodes, self.collision_checks + other.collision_checks,
                             self.seconds + other.seconds)


@dataclass(frozen=True)
class PickGrip:
    """The part of a pick witness its cheap tests fix: which grasp, at which yaw.

    The effect applied to it puts the object in the hand but leaves the arm
    where it was: IK and paths (the rest of the witness) come later.
    """

    hand: str
    obj: str
    grasp: str
    grasp_yaw: float
    tcp_in_object: Pose
    finger_opening: float
    object_pose: UprightPose


@dataclass(frozen=True)
class PlaceSpot:
    """The part of a place witness its cheap tests fix: where the object goes."""

    hand: str
    obj: str
    region: str
    pose: UprightPose


@dataclass(frozen=True)
class PickWitness:
    """can-move-pick(h, g, o): reach the approach pose by RRT-Connect, go down
    the line to the grasp, close the fingers."""

    hand: str
    obj: str
    grasp: str
    grasp_yaw: float  # radians about the object's vertical axis
    tcp_in_object: Pose
    finger_opening: float  # per-finger joint value once closed
    object_pose: UprightPose  # where the object was picked from
    transit_path: JointPath  # current configuration -> approach
    approach_path: JointPath  # approach -> grasp (straight TCP line)
    counters: QueryCounters

    @property
    def grasp_configuration(self) -> Configuration:
        return self.approach_path[-1]


@dataclass(frozen=True)
class PlaceWitness:
    """can-move-place(h, r, o): lift, RRT-Connect to above the target, go
    down, open the fingers, and back off straight up."""

    hand: str
    obj: str
    region: str
    pose: UprightPose  # where the object is put down
    lift_path: JointPath  # current configuration -> lift (straight up)
    transit_path: JointPath  # lift -> approach, object in hand
    descend_path: JointPath  # approach -> place (straight down)
    retreat_path: JointPath  # place -> approach, object released
    counters: QueryCounters

    @property
    def place_configuration(self) -> Configuration:
        return self.descend_path[-1]

    @property
    def final_configuration(self) -> Configuration:
        return self.retreat_path[-1]


@dataclass(frozen=True)
class MoveAwayWitness:
    """move-hand-away(h, o): take the empty hand back to its home
    configuration, clearing the space above the object for the other hand."""

    hand: str
    obj: str
    path: JointPath
    counters: QueryCounters

    @property
    def final_configuration(self) -> Configuration:
        return self.path[-1]


@dataclass
class PrimitiveStats:
    """Optional running tally a caller passes to the predicates (mutable on
    purpose: it is the caller's accumulator, never part of a state)."""

    calls: int = 0
    successes: int = 0
    seconds: float = 0.0
    failures: Counter[str] = field(default_factory=Counter)  # by reason
    # Work over all calls, failed ones included:
    ik_queries: int = 0
    rrt_nodes: int = 0
    collision_checks: int = 0

    @property
    def failed(self) -> int:
        return self.calls - self.successes
