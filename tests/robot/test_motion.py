"""RRT-Connect with OMPL, segment checking, and straight TCP lines."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from attachments.robot.motion import (
    DIRECT,
    ENDS_INVALID,
    EXTENSION_LIMIT,
    NODE_LIMIT,
    SOLVED,
    TIME_LIMIT,
    MotionSettings,
    SegmentChecker,
    interpolate_cartesian,
    path_is_collision_free,
    run_rrt_connect,
)
from attachments.robot.collision import bisection_order
from attachments.robot.pose import Pose, quaternion_angle, quaternion_from_rpy
from attachments.robot.world import IK_ORIENTATION_TOLERANCE, IK_POSITION_TOLERANCE, Configuration
from attachments.robot.workcell import Workcell

REPO_ROOT = Path(__file__).resolve().parents[2]
DOWN = quaternion_from_rpy(math.pi, 0.0, 0.0)


def either_side_of_the_box(cell: Workcell) -> tuple[SegmentChecker, Configuration, Configuration]:
    """Right hand low on the right of the P1 box and low in front-left of it:
    the straight joint-space segment between them goes through the box."""
    world = cell.world
    segments = SegmentChecker(world, cell.checker.context(cell.initial_state(), "right"), 0.02)
    start = world.solve_ik("right", Pose((0.57, -0.28, 0.80), DOWN), world.home("right"), 6,
                           np.random.default_rng(0), accept=segments.state_free)
    goal = world.solve_ik("right", Pose((0.35, 0.25, 0.80), DOWN), world.home("right"), 6,
                          np.random.default_rng(0), accept=segments.state_free)
    assert start is not None and goal is not None
    return segments, start, goal


def test_rrt_connect_finds_a_collision_free_path(box_cell: Workcell) -> None:
    segments, start, goal = either_side_of_the_box(box_cell)
    assert not segments.segment_free(start, goal)  # the tree is really needed
    outcome = run_rrt_connect(box_cell.world, segments, start, goal, MotionSettings())
    assert outcome.path is not None
    waypoints = outcome.path.waypoints
    assert waypoints[0] == pytest.approx(start) and waypoints[-1] == pytest.approx(goal)
    assert 2 < outcome.tree_nodes <= 500
    assert outcome.ended == SOLVED and outcome.extensions >= outcome.tree_nodes - 2
    assert len(waypoints) <= outcome.raw_waypoints  # simplified
    # Every segment is free at the planner's resolution, and at a 4x finer one.
    assert path_is_collision_free(segments, waypoints)
    finer = SegmentChecker(box_cell.world, segments.context, 0.005)
    assert path_is_collision_free(finer, waypoints)


class _Wall:
    """A small 7-D test problem for OMPL: the slab -0.1 <= q0 <= 0.1 is blocked except
    where |q1| > `hole`; straight segments are checked at 50 points."""

    def __init__(self, hole: float) -> None:
        self.hole = hole

    def state_free(self, q: Configuration) -> bool:
        return not (-0.1 <= q[0] <= 0.1 and abs(q[1]) <= self.hole)

    def segment_free(self, a: Configuration, b: Configuration) -> bool:
        return all(self.state_free(tuple(x + k / 50 * (y - x) for x, y in zip(a, b))) for k in range(51))


def _grow_limited_rrt_connect(max_nodes: int, hole: float) -> tuple[int, int, bool]:
    """RRT-Connect across the wall, limited as run_rrt_connect limits it (its motion validator
    refuses motions once the trees are full; the termination condition reads the same count).
    Returns the trees' vertex count as OMPL's PlannerData reports it, the limiter's own
    count + 2 (start and goal) and whether a path was found."""
    import ompl.base as ob
    import ompl.geometric as og

    from attachments.robot.motion import _CountingMotionValidator, seed_ompl

    seed_ompl(int(os.environ.get("ROBOT_TEST_SEED", "1")))  # the session's seed (OMPL takes one per process)
    space = ob.RealVectorStateSpace(7)
    bounds = ob.RealVectorBounds(7)
    bounds.setLow(-1.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    wall = _Wall(hole)
    si.setStateValidityChecker(lambda s: wall.state_free(tuple(s[i] for i in range(7))))
    validator = _CountingMotionValidator(si, wall, max_nodes - 2)
    si.setMotionValidator(validator)
    si.setup()
    start, goal = si.allocState(), si.allocState()
    for i in range(7):
        start[i] = goal[i] = 0.0
    start[0], goal[0] = -0.9, 0.9
    problem = ob.ProblemDefinition(si)
    problem.setStartAndGoalStates(start, goal)
    planner = og.RRTConnect(si)
    planner.setRange(0.3)
    planner.setProblemDefinition(problem)
    planner.setup()
    planner.solve(ob.PlannerTerminationCondition(
        lambda: validator.valid_motions >= validator.max_valid_motions or validator.checked_motions >= 5000))
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    return data.numVertices(), validator.valid_motions + 2, problem.hasExactSolution()


@pytest.mark.parametrize("max_nodes", [6, 40, 200])
def test_node_limit_is_exact(max_nodes: int) -> None:
    """OMPL's own count of the trees' vertices, not the limiter's: with a hole too narrow to
    find in time the trees grow exactly to the limit, and no further."""
    vertices, counted, solved = _grow_limited_rrt_connect(max_nodes, hole=0.8)
    assert vertices == max_nodes and not solved
    assert counted == vertices  # the limiter's premise: one vertex per valid motion


def test_node_limit_leaves_an_easy_query_alone() -> None:
    vertices, counted, solved = _grow_limited_rrt_connect(500, hole=0.2)
    assert solved and 2 < vertices < 500
    assert counted == vertices


def test_direct_segment_needs_no_tree(demo_cell: Workcell) -> None:
    world = demo_cell.world
    segments = SegmentChecker(world, demo_cell.checker.context(demo_cell.initial_state(), "left"), 0.02)
    home = world.home("left")
    nearby = tuple(v + 0.1 for v in home)
    outcome = run_rrt_connect(world, segments, home, nearby, MotionSettings())
    assert outcome.path is not None and outcome.path.waypoints == (home, nearby) and outcome.tree_nodes == 2
    assert outcome.ended == DIRECT


def test_goal_in_collision_fails_at_once(demo_cell: Workcell) -> None:
    world = demo_cell.world
    segments = SegmentChecker(world, demo_cell.checker.context(demo_cell.initial_state(), "left"), 0.02)
    into_table = (0.0, 1.7, 0.0, -0.2, 0.0, 1.6, 0.0)
    outcome = run_rrt_connect(world, segments, world.home("left"), into_table, MotionSettings())
    assert outcome.path is None and outcome.tree_nodes == 0 and outcome.ended == ENDS_INVALID


@pytest.mark.parametrize("settings, ended", [
    (MotionSettings(max_nodes=3), NODE_LIMIT),
    (MotionSettings(max_extensions=1), EXTENSION_LIMIT),
    (MotionSettings(time_limit=0.0), TIME_LIMIT),
])
def test_a_query_that_finds_nothing_says_which_limit_stopped_it(box_cell: Workcell, settings: MotionSettings,
                                                                ended: str) -> None:
    """What the statistics count as failures at the node, extension or time limit."""
    segments, start, goal = either_side_of_the_box(box_cell)
    outcome = run_rrt_connect(box_cell.world, segments, start, goal, settings)
    assert outcome.path is None and outcome.ended == ended
    assert outcome.tree_nodes <= settings.max_nodes and outcome.extensions <= settings.max_extensions


def test_resolution_bounds_the_displacement_of_every_hull_point(demo_cell: Workcell) -> None:
    """Between consecutive checked configurations no vertex of any link hull
    moves farther than the stated resolution."""
    world, checker = demo_cell.world, demo_cell.checker
    segments = SegmentChecker(world, checker.context(demo_cell.initial_state(), "left"), 0.02)
    rng = np.random.default_rng(8)

    def hull_points(q: Configuration) -> np.ndarray:
        frames = checker.link_frames("left", q, world.finger_open)
        return np.vstack([
            shape.hull.vertices @ frames[shape.link_index].rotation_matrix().T + frames[shape.link_index].position
            for shape in checker.link_shapes
        ])

    worst = 0.0
    for _ in range(10):
        a, b = world.random_configuration("left", rng), world.random_configuration("left", rng)
        n = segments.steps(a, b)
        previous = hull_points(a)
        for k in range(1, n + 1):
            current = hull_points(tuple(x + k / n * (y - x) for x, y in zip(a, b)))
            worst = max(worst, float(np.max(np.linalg.norm(current - previous, axis=1))))
            previous = current
    assert worst <= 0.02


def test_bisection_order_visits_each_interior_index_once() -> None:
    for n in range(1, 40):
        order = bisection_order(n)
        assert sorted(order) == list(range(1, n))
    assert bisection_order(8)[:3] == [4, 2, 6]


def test_cartesian_line_stays_on_the_line(demo_cell: Workcell) -> None:
    world = demo_cell.world
    segments = SegmentChecker(world, demo_cell.checker.context(demo_cell.initial_state(), "left"), 0.02)
    start_q = world.home("left")
    start = world.tcp_pose("left", start_q)
    goal = start.translated(0.05, 0.0, -0.25)
    path = interpolate_cartesian(world, "left", start_q, goal, 10, segments)
    assert path is not None and len(path) == 11
    direction = np.subtract(goal.position, start.position)
    for q in path:
        tcp = world.tcp_pose("left", q)
        offset = np.subtract(tcp.position, start.position)
        off_line = np.linalg.norm(offset - direction * np.dot(offset, direction) / np.dot(direction, direction))
        assert off_line <= IK_POSITION_TOLERANCE
        assert quaternion_angle(tcp.orientation, start.orientation) <= IK_ORIENTATION_TOLERANCE
    assert math.dist(world.tcp_pose("left", path[-1]).position, goal.position) <= IK_POSITION_TOLERANCE
    assert path_is_collision_free(segments, path)


def test_cartesian_line_into_the_table_fails(demo_cell: Workcell) -> None:
    world = demo_cell.world
    segments = SegmentChecker(world, demo_cell.checker.context(demo_cell.initial_state(), "left"), 0.02)
    start_q = world.home("left")
    goal = world.tcp_pose("left", start_q).translated(0.0, 0.0, -0.60)  # 10 cm below the table top
    assert interpolate_cartesian(world, "left", start_q, goal, 20, segments) is None


_DETERMINISM_SCRIPT = """
import numpy as np, sys
sys.path.insert(0, {root!r})
sys.path.insert(0, {tests!r})
from attachments.robot.workcell import Workcell
from attachments.robot.motion import MotionSettings, run_rrt_connect
from test_motion import either_side_of_the_box
cell = Workcell.from_scene_file({scene!r}, seed=7)
segments, start, goal = either_side_of_the_box(cell)
outcome = run_rrt_connect(cell.world, segments, start, goal, MotionSettings())
print(outcome.tree_nodes, repr(outcome.path.waypoints))
"""


def test_same_seed_same_paths_in_fresh_processes() -> None:
    script = _DETERMINISM_SCRIPT.format(
        root=str(REPO_ROOT), tests=str(Path(__file__).parent), scene=str(REPO_ROOT / "scenes" / "p1_box.toml")
    )
    runs = [
        subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True).stdout
        for _ in range(2)
    ]
    assert runs[0] and runs[0] == runs[1]
