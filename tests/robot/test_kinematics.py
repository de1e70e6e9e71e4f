"""Forward and inverse kinematics of the PyBullet world."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from attachments.robot.pose import Pose, quaternion_angle, quaternion_from_rpy
from attachments.robot.world import IK_ORIENTATION_TOLERANCE, IK_POSITION_TOLERANCE, IkCounter, RobotWorld
from attachments.robot.workcell import Workcell


def test_joint_limits_come_from_the_urdf(demo_cell: Workcell) -> None:
    lower, upper = demo_cell.world.joint_limits("left")
    assert len(lower) == len(upper) == 7
    assert lower[3] == pytest.approx(-3.0718, abs=0.1) and upper[3] == pytest.approx(0.0, abs=0.1)
    assert all(lo < hi for lo, hi in zip(lower, upper))


def _tcp_as_it_stands(world: RobotWorld, hand: str) -> tuple[float, ...]:
    """The TCP position from PyBullet's current joint values (nothing is set first)."""
    arm = world.arms[hand]
    state = pybullet.getLinkState(arm.body, arm.tcp_link, computeForwardKinematics=True,
                                  physicsClientId=world.client)
    return tuple(state[4])


def test_each_world_has_its_own_client(demo_cell: Workcell) -> None:
    ours = demo_cell.world
    ours.set_arm("left", ours.home("left"))
    before = _tcp_as_it_stands(ours, "left")
    bodies = pybullet.getNumBodies(physicsClientId=ours.client)
    with RobotWorld(demo_cell.scene) as other:
        assert other.client != ours.client
        client = other.client
        # The other world's bodies went into its own client, not ours.
        assert pybullet.getNumBodies(physicsClientId=ours.client) == bodies
        other_before = _tcp_as_it_stands(other, "left")
        other.set_arm("left", (0.5,) * 7)
        # The other world's arm moved ...
        assert math.dist(_tcp_as_it_stands(other, "left"), other_before) > 0.05
        # ... and ours did not.
        assert _tcp_as_it_stands(ours, "left") == before
    assert other.client == -1
    assert not pybullet.isConnected(physicsClientId=client)
    assert pybullet.isConnected(physicsClientId=ours.client)


def test_home_tcp_points_down_in_front_of_the_arm(demo_cell: Workcell) -> None:
    world = demo_cell.world
    for hand in world.hands:
        tcp = world.tcp_pose(hand, world.home(hand))
        base = world.arms[hand].base
        assert tcp.position[0] > base.position[0] + 0.2
        down = tcp.rotation_matrix()[:, 2]
        assert down[2] == pytest.approx(-1.0, abs=1e-3)


def test_ik_answers_are_verified_by_fk(demo_cell: Workcell) -> None:
    world = demo_cell.world
    rng = np.random.default_rng(11)
    solved = 0
    for _ in range(30):
        # Reachable by construction: the TCP pose of a random configuration.
        target = world.tcp_pose("right", world.random_configuration("right", rng))
        q = world.solve_ik("right", target, world.home("right"), restarts=8, rng=rng)
        if q is None:
            continue
        solved += 1
        reached = world.tcp_pose("right", q)
        assert math.dist(reached.position, target.position) <= IK_POSITION_TOLERANCE
        assert quaternion_angle(reached.orientation, target.orientation) <= IK_ORIENTATION_TOLERANCE
        assert world.within_limits("right", q)
    # Random configurations include awkward poses near singularities and
    # limits; most are found, and every answer returned was verified above.
    assert solved >= 20


def test_ik_for_top_down_grasps_on_the_table(demo_cell: Workcell) -> None:
    world = demo_cell.world
    rng = np.random.default_rng(5)
    counter = IkCounter()
    for x, y in [(0.45, 0.3), (0.6, 0.1), (0.5, 0.5)]:
        target = Pose((x, y, 0.78), quaternion_from_rpy(math.pi, 0.0, 0.4))
        q = world.solve_ik("left", target, world.home("left"), restarts=6, rng=rng, counter=counter)
        assert q is not None
        assert math.dist(world.tcp_pose("left", q).position, target.position) <= IK_POSITION_TOLERANCE
    assert counter.queries == 3 and counter.restarts >= 3


def test_unreachable_pose_gives_none(demo_cell: Workcell) -> None:
    world = demo_cell.world
    far = Pose((2.0, 0.3, 0.8), quaternion_from_rpy(math.pi, 0.0, 0.0))
    assert not world.may_reach("left", far)
    assert world.solve_ik("left", far, world.home("left"), restarts=3, rng=np.random.default_rng(0)) is None


def test_reach_bound_never_rejects_a_reachable_pose(demo_cell: Workcell) -> None:
    world = demo_cell.world
    rng = np.random.default_rng(2)
    for _ in range(200):
        assert world.may_reach("left", world.tcp_pose("left", world.random_configuration("left", rng)))


def test_accept_filter_rejects_answers(demo_cell: Workcell) -> None:
    world = demo_cell.world
    target = world.tcp_pose("left", world.home("left"))
    q = world.solve_ik("left", target, world.home("left"), 3, np.random.default_rng(0), accept=lambda q: False)
    assert q is None


def test_ik_is_deterministic_for_a_seeded_generator(demo_cell: Workcell) -> None:
    world = demo_cell.world
    target = Pose((0.55, -0.2, 0.8), quaternion_from_rpy(math.pi, 0.0, 1.0))
    start = (1.0, 0.5, -1.0, -1.0, 0.0, 1.0, 0.0)
    a = world.solve_ik("right", target, start, 5, np.random.default_rng(9))
    b = world.solve_ik("right", target, start, 5, np.random.default_rng(9))
    assert a is not None and a == b


def test_panda_arms_get_the_closed_form_solver(demo_cell: Workcell) -> None:
    world = demo_cell.world
    assert all(world.analytic_ik[hand] is not None for hand in world.hands)
    with RobotWorld(demo_cell.scene, analytic_ik=False) as numeric:
        assert all(numeric.analytic_ik[hand] is None for hand in numeric.hands)


def test_closed_form_answers_reach_the_pose_within_the_limits(demo_cell: Workcell) -> None:
    """Every answer the closed form lists puts PyBullet's TCP (the URDF's model, not
    frankik's) on the target; the seed's own configuration comes first (with the elbow
    bent: nearly straight, the solver can miss the seed's branch and give others)."""
    world = demo_cell.world
    solver = world.analytic_ik["left"]
    assert solver is not None
    rng = np.random.default_rng(4)
    for _ in range(20):
        upper = solver.upper.copy()
        upper[3] = -0.6
        q = tuple(float(v) for v in rng.uniform(solver.lower, upper))
        target = world.tcp_pose("left", q)
        answers = solver.solutions(target, q)
        assert len(answers)
        assert np.abs(answers[0] - np.array(q)).max() < 1e-4
        for answer in answers[::7]:
            reached = world.tcp_pose("left", tuple(float(v) for v in answer))
            assert math.dist(reached.position, target.position) <= IK_POSITION_TOLERANCE
            assert quaternion_angle(reached.orientation, target.orientation) <= IK_ORIENTATION_TOLERANCE
            assert world.within_limits("left", tuple(float(v) for v in answer))


def test_closed_form_finds_what_random_restarts_miss(demo_cell: Workcell) -> None:
    """Top-down poses near the edge of the reach (0.75-0.8 m from the shoulder): the
    numeric solver with 6 restarts misses some that the closed form solves, and never
    solves one the closed form misses."""
    rng = np.random.default_rng(7)
    world = demo_cell.world
    shoulder = world.arms["left"].reach.shoulder
    with RobotWorld(demo_cell.scene, analytic_ik=False) as numeric:
        closed_only = numeric_only = 0
        for k in range(40):
            angle, distance = rng.uniform(-0.8, 0.8), rng.uniform(0.72, 0.8)
            target = Pose((shoulder[0] + distance * math.cos(angle), shoulder[1] + distance * math.sin(angle),
                           shoulder[2] - 0.35), quaternion_from_rpy(math.pi, 0.0, rng.uniform(-math.pi, math.pi)))
            a = world.solve_ik("left", target, world.home("left"), 6, np.random.default_rng(k))
            b = numeric.solve_ik("left", target, numeric.home("left"), 6, np.random.default_rng(k))
            closed_only += a is not None and b is None
            numeric_only += a is None and b is not None
    assert closed_only > 0
    assert numeric_only == 0


def test_a_rejected_answer_rules_out_its_neighbours(demo_cell: Workcell) -> None:
    world = demo_cell.world
    target = world.tcp_pose("left", world.home("left"))
    offered: list[tuple[float, ...]] = []

    def reject(q: tuple[float, ...]) -> bool:
        offered.append(q)
        return False

    assert world.solve_ik("left", target, world.home("left"), 6, np.random.default_rng(0), accept=reject) is None
    assert 1 <= len(offered) <= 12
    for i, a in enumerate(offered):
        for b in offered[:i]:
            assert max(abs(x - y) for x, y in zip(a, b)) >= 0.3 - 1e-9
