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


BasePose = tuple[float, float, float]  # x, y of the middle of the arms' bases, and its heading


@dataclass(frozen=True)
class DriveWitness:
    """A drive of the base from station `start` to station `end` (`driving`): the arms'
    paths home first (in the start station; `obj` is what the arm holds, or ""), then the
    base's waypoints."""

    start: int
    end: int
    homes: tuple[MoveAwayWitness, ...]
    base_path: tuple[BasePose, ...]


@dataclass
class MotionStats:
    """How the arm motions of some queries were answered (mutable: an accumulator).

    With the scenes of the RA-L 2018 benchmarks the RRT-Connect node limit matters, so a
    run reports how many path queries (transit and carry paths) the direct joint-space
    segment answered, how many needed trees and how large those grew, and which limit
    stopped the trees that found nothing.  Every path query ends in exactly one way:
    ``path_queries == direct_paths + rrt_queries + invalid_ends`` and
    ``rrt_queries == rrt_solved + failed_node_limit + failed_extension_limit +
    failed_time_limit + failed_other``.
    """

    path_queries: int = 0
    direct_paths: int = 0
    invalid_ends: int = 0  # an end in collision or out of the joint limits: no tree grown
    rrt_solved: int = 0
    failed_node_limit: int = 0
    failed_extension_limit: int = 0
    failed_time_limit: int = 0
    failed_other: int = 0
    tree_sizes: list[int] = field(default_factory=list)  # both trees' vertices, per RRT-Connect query
    line_queries: int = 0  # straight TCP lines: approach, descent, retreat, lift
    line_failures: int = 0

    @property
    def rrt_queries(self) -> int:
        return len(self.tree_sizes)

    def add_path(self, ended: str, tree_nodes: int) -> None:
        """Count one path query by how it ended (`attachments.robot.motion`'s names)."""
        from attachments.robot import motion

        self.path_queries += 1
        if ended == motion.DIRECT:
            self.direct_paths += 1
            return
        if ended == motion.ENDS_INVALID:
            self.invalid_ends += 1
            return
        self.tree_sizes.append(tree_nodes)
        if ended == motion.SOLVED:
            self.rrt_solved += 1
        elif ended == motion.NODE_LIMIT:
            self.failed_node_limit += 1
        elif ended == motion.EXTENSION_LIMIT:
            self.failed_extension_limit += 1
        elif ended == motion.TIME_LIMIT:
            self.failed_time_limit += 1
        else:
            self.failed_other += 1

    def add_line(self, found: bool) -> None:
        self.line_queries += 1
        self.line_failures += not found

    def merge(self, other: "MotionStats") -> None:
        """Add another tally's counts (one query's, into a run's)."""
        for name in ("path_queries", "direct_paths", "invalid_ends", "rrt_solved", "failed_node_limit",
                     "failed_extension_limit", "failed_time_limit", "failed_other", "line_queries",
                     "line_failures"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.tree_sizes.extend(other.tree_sizes)


@dataclass
class PrimitiveStats:
    """Optional running tally a caller passes to the predicates (mutable on
    purpose: it is the caller's accumulator, never part of a state's value)."""

    calls: int = 0
    successes: int = 0
    seconds: float = 0.0
    failures: Counter[str] = field(default_factory=Counter)  # by reason
    # Work over all calls, failed ones included:
    ik_queries: int = 0
    rrt_nodes: int = 0
    collision_checks: int = 0
    motion: MotionStats = field(default_factory=MotionStats)

    @property
    def failed(self) -> int:
        return self.calls - self.successes
