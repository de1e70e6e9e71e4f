"""The reach bound rejects no pose the arm can take, and does reject far ones IK fails on.

`RobotWorld.may_reach` is a cheap necessary condition used before any IK: if it ever said
no to a reachable pose, a sample that IK would accept would be lost and the planner's
verdicts would change.  So it is checked against forward kinematics of random
configurations within the joint limits (every such TCP pose is reachable by definition),
and against a far pose that PyBullet's IK cannot reach either.
"""

from __future__ import annotations

import math

import numpy as np

from attachments.robot.grasping import tcp_in_object
from attachments.robot.workcell import Workcell
from conftest import SCENES


def test_every_pose_of_a_configuration_within_the_limits_may_be_reached(demo_cell: Workcell) -> None:
    world = demo_cell.world
    rng = np.random.default_rng(7)
    for hand in world.hands:
        lower, upper = world.joint_limits(hand)
        for _ in range(500):
            q = tuple(float(v) for v in rng.uniform(lower, upper))
            assert world.may_reach(hand, world.tcp_pose(hand, q)), (hand, q)
        # The arm stretched as far as its elbow allows: on the boundary, still accepted.
        stretched = tuple(upper[3] if index == 3 else 0.0 for index in range(len(upper)))
        assert world.may_reach(hand, world.tcp_pose(hand, stretched))


def test_a_can_beyond_the_elbow_limit_is_out_of_reach_before_ik() -> None:
    """The left arm and a can 0.87 m from its shoulder (wrist): the summed link lengths
    (0.88 m) let it through to IK, which fails from every start; the elbow's limit does not."""
    cell = Workcell.from_scene_file(SCENES / "p2_tray2.toml", seed=1)
    try:
        state, world = cell.initial_state(), cell.world
        can = cell.scene.object("can2")
        grasp = cell.scene.grasp(can.kind, "top")
        reach = world.arms["left"].reach
        for k in range(6):
            tcp = state.placement("can2").to_pose() * tcp_in_object(grasp, k / 6 * 2 * math.pi)
            wrist = (tcp * reach.wrist_in_tcp).position
            assert 0.82 < math.dist(reach.shoulder, wrist) < 0.879
            assert not world.may_reach("left", tcp)
            assert world.solve_ik("left", tcp, state.arm("left"), 10, np.random.default_rng(k)) is None
            assert world.may_reach("right", tcp)
    finally:
        cell.close()
