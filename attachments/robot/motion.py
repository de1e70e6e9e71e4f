"""Arm motions: OMPL RRT-Connect between two configurations, and straight
TCP lines through IK.

Both produce joint-space waypoint lists whose consecutive entries are joined
by straight joint-space segments, and every such segment is collision-checked
at `MotionSettings.check_resolution`: intermediate configurations are tested
so densely that no point of the arm (or of the held object) moves more than
that distance between two tested configurations. The bound uses each joint's
lever arm (distance from the joint to the farthest point it carries), so it
holds for any configuration. `SegmentChecker` hands a segment to its
collision context whole (`ArmCollisionContext.segment_collision`), which
tests the configurations in bisection order with the answer, and the count,
of a one-by-one test.

Determinism: OMPL draws its random numbers from a process-wide generator
whose seed `seed_ompl` fixes, before the first planner exists. For a given
seed the same sequence of queries in a process gives the same paths.
"""

from __future__ import annotations

import math
import sys
import time
import weakref
from dataclasses import dataclass

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

from attachments.robot.collision import ArmCollisionContext
from attachments.robot.pose import Pose, interpolate_pose
from attachments.robot.scene import ARM_DOF
from attachments.robot.world import Configuration, IkCounter, RobotWorld

# A Cartesian step whose IK answer jumps more than this in any joint is a
# reconfiguration, not a small motion along the line: the line fails.
MAX_JOINT_STEP_ON_LINE = 0.35  # radians

_ompl_seed: int | None = None


def seed_ompl(seed: int) -> None:
    """Seed OMPL's process-wide generator (once; OMPL ignores later seeds).

    OMPL derives every sampler's and simplifier's seed from one generator that
    is seeded when the first OMPL random number generator is created; setting
    the seed after that has no effect, so a second, different seed raises.
    """
    global _ompl_seed
    if _ompl_seed is None:
        ou.setLogLevel(ou.LOG_ERROR)
        ou.RNG.setSeed(int(seed) + 1)  # OMPL ignores a seed of 0
        _ompl_seed = int(seed)
    elif _ompl_seed != int(seed):
        raise RuntimeError(f"OMPL was already seeded with {_ompl_seed} in this process; cannot reseed with {seed}")


@dataclass(frozen=True)
class MotionSettings:
    """Knobs of arm motion planning (defaults follow the paper where it says)."""

    max_nodes: int = 500  # RRT-Connect tree size limit per query (paper: 500)
    # Extension attempts (valid or not) per query: in a cluttered space most
    # attempts fail without adding a node, so the node limit alone can let a
    # hopeless query run for seconds.
    max_extensions: int = 1500
    time_limit: float = 10.0  # seconds; a safety net behind the node limit
    rrt_range: float = 0.6  # longest tree edge, joint-space L2 (radians)
    # Metres, see the module docstring. 2 cm cannot tunnel: the thinnest
    # things that meet are a finger (2 cm) and a tray rim (1 cm), and the
    # bound is conservative (true displacements are usually about half).
    check_resolution: float = 0.02
    simplify: bool = True


@dataclass(frozen=True)
class ArmPath:
    """A collision-free joint-space path and what it cost to find."""

    waypoints: tuple[Configuration, ...]
    tree_nodes: int  # vertices in both RRT-Connect trees (2 for a direct line)
    planning_time: float


class SegmentChecker:
    """Tests straight joint-space segments for one collision context.

    `last_collision` is the last configuration found in collision (None
    until one is), so that after a failed path or line a caller can ask
    what blocked it: `context.colliding_entities(segments.last_collision)`.
    """

    def __init__(self, world: RobotWorld, context: ArmCollisionContext, resolution: float) -> None:
        self.context = context
        self.resolution = resolution
        arms = _lever_arms_of.get(context)
        if arms is None:
            arms = _lever_arms_of[context] = lever_arms(world, context)
        self.lever_arms = arms
        self.valid_segments = 0
        self.states_checked = 0
        self.last_collision: Configuration | None = None

    def steps(self, a: Configuration, b: Configuration) -> int:
        sweep = sum(r * abs(y - x) for r, x, y in zip(self.lever_arms, a, b))
        return max(1, math.ceil(sweep / self.resolution))

    def state_free(self, q: Configuration) -> bool:
        self.states_checked += 1
        if self.context.in_collision(q):
            self.last_collision = tuple(q)
            return False
        return True

    def segment_free(self, a: Configuration, b: Configuration, check_ends: bool = False) -> bool:
        """Whether the straight segment a-b is collision-free (the end points
        only if `check_ends`: planners have already tested them).

        The interior configurations a + k / n * (b - a) are tested in
        bisection order and the first collision ends the test
        (`ArmCollisionContext.segment_collision`, which tests the whole
        segment at once and rules out intervals of it by bounds). The
        configurations, the verdict, the first colliding configuration and
        the count (the configurations up to the first collision, or all of
        them) are those of a one-by-one test in that order.
        """
        n = self.steps(a, b)
        if check_ends and not (self.state_free(a) and self.state_free(b)):
            return False
        found = self.context.segment_collision(np.asarray(a, dtype=float), np.asarray(b, dtype=float), n)
        if found is not None:
            row, configuration = found
            self.states_checked += row + 1
            self.last_collision = tuple(configuration.tolist())
            return False
        self.states_checked += n - 1
        self.valid_segments += 1
        return True


# `lever_arms` of each live context (a context serves many queries).
_lever_arms_of: weakref.WeakKeyDictionary[ArmCollisionContext, tuple[float, ...]] = weakref.WeakKeyDictionary()


def held_extent(context: ArmCollisionContext) -> float:
    """How far the held object (if any) reaches from the TCP."""
    if context.held is None:
        return 0.0
    name, placement, _ = context.held
    obj = context.checker.world.scene.object(name)
    offset = math.dist(placement.tcp_in_object.position, (0.0, 0.0, obj.height / 2.0))
    return offset + math.hypot(obj.radius, obj.height / 2.0)


def lever_arms(world: RobotWorld, context: ArmCollisionContext) -> tuple[float, ...]:
    """For each arm joint, an upper bound on the distance from its axis to any
    point it moves.

    A point of link L lies within L's hull radius of L's origin, which lies
    within the summed origin offsets of the chain from the joint out to L;
    the held object lies within its extent of the TCP. A rotation by d
    radians moves a point at distance r from the axis by at most r*d, so the
    sum of r_i * |dq_i| bounds every point's displacement along a segment.
    """
    arm = world.arms[context.hand]
    reach = [0.0] * len(arm.arm_joints)
    held = held_extent(context)
    for i, joint in enumerate(arm.arm_joints):
        for shape in context.checker.link_shapes:
            if shape.link_index != -1 and arm.descends_from(shape.link_index, joint):
                reach[i] = max(reach[i], arm.chain_length(joint, shape.link_index) + shape.bounding_radius)
        if held > 0.0:
            reach[i] = max(reach[i], arm.chain_length(joint, arm.tcp_link) + held)
    return tuple(reach)


class _CountingMotionValidator(ob.MotionValidator):
    """OMPL motion validator that delegates to a `SegmentChecker`.

    RRT-Connect adds exactly one tree vertex per valid motion it checks, so
    counting valid motions counts the tree's growth; the termination
    condition reads that count to enforce the node limit.
    """

    def __init__(self, si: ob.SpaceInformation, segments: SegmentChecker, max_valid_motions: int) -> None:
        super().__init__(si)
        self.segments = segments
        self.max_valid_motions = max_valid_motions
        self.valid_motions = 0
        self.checked_motions = 0

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        if self.valid_motions >= self.max_valid_motions:
            # The tree is full: refusing further motions makes the node limit
            # exact even inside RRT-Connect's inner "connect" loop.
            return False
        self.checked_motions += 1
        a = tuple(s1[i] for i in range(ARM_DOF))
        b = tuple(s2[i] for i in range(ARM_DOF))
        ok = self.segments.segment_free(a, b) and self.segments.state_free(b)
        if ok:
            self.valid_motions += 1
        return ok


# How a path query ended (`RrtOutcome.ended`): statistics tell the direct answers from
# the grown trees, and a tree that found nothing by which of its limits stopped it.
ENDS_INVALID = "invalid-ends"  # an end in collision or outside the joint limits: no tree grown
DIRECT = "direct"  # the straight joint-space segment was free: no tree grown
SOLVED = "solved"  # RRT-Connect found a path
NODE_LIMIT = "node-limit"  # the trees reached `MotionSettings.max_nodes`
EXTENSION_LIMIT = "extension-limit"  # `MotionSettings.max_extensions` attempts made
TIME_LIMIT = "time-limit"  # `MotionSettings.time_limit` passed
STOPPED = "stopped"  # OMPL gave up with no limit reached (not expected; kept apart so it shows)


@dataclass(frozen=True)
class RrtOutcome:
    """One RRT-Connect query: the path if found, and its cost either way."""

    path: ArmPath | None
    tree_nodes: int
    seconds: float
    raw_waypoints: int = 0  # before simplification
    ended: str = SOLVED  # one of the names above
    extensions: int = 0  # motions RRT-Connect checked (valid or not)


def plan_arm_path(
    world: RobotWorld,
    segments: SegmentChecker,
    q_start: Configuration,
    q_goal: Configuration,
    settings: MotionSettings,
) -> ArmPath | None:
    """A collision-free path from q_start to q_goal (see run_rrt_connect)."""
    return run_rrt_connect(world, segments, q_start, q_goal, settings).path


def run_rrt_connect(
    world: RobotWorld,
    segments: SegmentChecker,
    q_start: Configuration,
    q_goal: Configuration,
    settings: MotionSettings,
) -> RrtOutcome:
    """RRT-Connect for the arm `segments` checks, from q_start to q_goal.

    Cheap checks first: both ends must be collision-free, and a direct
    segment is tried before any tree is grown. The two trees together hold
    at most `settings.max_nodes` vertices; `settings.max_extensions` and
    `settings.time_limit` bound the effort when the trees cannot grow. The
    found path is shortened by OMPL's PathSimplifier (vertex reduction and
    rope shortcutting), whose every new segment is checked the same way.
    """
    started = time.perf_counter()
    hand = segments.context.hand
    if not (world.within_limits(hand, q_goal) and segments.state_free(q_start) and segments.state_free(q_goal)):
        return RrtOutcome(None, 0, time.perf_counter() - started, ended=ENDS_INVALID)
    if segments.segment_free(q_start, q_goal):
        seconds = time.perf_counter() - started
        return RrtOutcome(ArmPath((tuple(q_start), tuple(q_goal)), 2, seconds), 2, seconds, 2, ended=DIRECT)

    lower, upper = world.joint_limits(hand)
    space = ob.RealVectorStateSpace(ARM_DOF)
    bounds = ob.RealVectorBounds(ARM_DOF)
    for i in range(ARM_DOF):
        # The start may sit a hair outside a limit after IK round-off.
        bounds.setLow(i, min(lower[i], q_start[i]))
        bounds.setHigh(i, max(upper[i], q_start[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: segments.state_free(tuple(s[i] for i in range(ARM_DOF))))
    validator = _CountingMotionValidator(si, segments, settings.max_nodes - 2)  # + start and goal
    si.setMotionValidator(validator)
    si.setup()

    start = si.allocState()
    goal = si.allocState()
    for i in range(ARM_DOF):
        start[i] = q_start[i]
        goal[i] = q_goal[i]
    problem = ob.ProblemDefinition(si)
    problem.setStartAndGoalStates(start, goal)
    planner = og.RRTConnect(si)
    planner.setRange(settings.rrt_range)
    planner.setProblemDefinition(problem)
    planner.setup()

    deadline = started + settings.time_limit

    def out_of_budget() -> bool:
        return (
            validator.valid_motions >= validator.max_valid_motions
            or validator.checked_motions >= settings.max_extensions
            or time.perf_counter() > deadline
        )

    planner.solve(ob.PlannerTerminationCondition(out_of_budget))
    tree_nodes = validator.valid_motions + 2
    extensions = validator.checked_motions
    if not problem.hasExactSolution():
        if validator.valid_motions >= validator.max_valid_motions:
            ended = NODE_LIMIT
        elif extensions >= settings.max_extensions:
            ended = EXTENSION_LIMIT
        elif time.perf_counter() > deadline:
            ended = TIME_LIMIT
        else:
            ended = STOPPED
        return RrtOutcome(None, tree_nodes, time.perf_counter() - started, ended=ended, extensions=extensions)
    path = problem.getSolutionPath()
    raw_waypoints = path.getStateCount()
    if settings.simplify:
        validator.max_valid_motions = sys.maxsize  # the limit is for the trees only
        simplifier = og.PathSimplifier(si)
        simplifier.reduceVertices(path)
        simplifier.ropeShortcutPath(path)
        simplifier.reduceVertices(path)
    waypoints = tuple(tuple(path.getState(k)[i] for i in range(ARM_DOF)) for k in range(path.getStateCount()))
    seconds = time.perf_counter() - started
    return RrtOutcome(ArmPath(waypoints, tree_nodes, seconds), tree_nodes, seconds, raw_waypoints, ended=SOLVED,
                      extensions=extensions)


def interpolate_cartesian(
    world: RobotWorld,
    hand: str,
    q_start: Configuration,
    pose_goal: Pose,
    steps: int,
    segments: SegmentChecker,
    ik_counter: IkCounter | None = None,
) -> tuple[Configuration, ...] | None:
    """Move the TCP on a straight line (slerped orientation) to `pose_goal`.

    The line is cut into `steps` poses; each is solved by IK seeded with the
    previous configuration (no random restarts, so the arm does not jump to
    another IK branch), must not move any joint by more than
    MAX_JOINT_STEP_ON_LINE, and every configuration and every segment between
    consecutive ones is collision-checked. Returns the configurations from
    q_start to the one at `pose_goal`, or None.
    """
    start_pose = world.tcp_pose(hand, q_start)
    path = [tuple(q_start)]
    for k in range(1, steps + 1):
        target = interpolate_pose(start_pose, pose_goal, k / steps)
        q = world.solve_ik_near(hand, target, path[-1], counter=ik_counter)
        if q is None:
            return None
        if max(abs(a - b) for a, b in zip(q, path[-1])) > MAX_JOINT_STEP_ON_LINE:
            return None
        if not (segments.state_free(q) and segments.segment_free(path[-1], q)):
            return None
        path.append(q)
    return tuple(path)


def path_is_collision_free(segments: SegmentChecker, waypoints: tuple[Configuration, ...]) -> bool:
    """Re-verify a whole waypoint path at the checker's resolution."""
    return all(segments.segment_free(a, b, check_ends=True) for a, b in zip(waypoints, waypoints[1:]))
