"""From a stored grasp and a sampled yaw to TCP poses.

A grasp set stores, per object kind, where the TCP goes relative to the
object; the one free parameter is the rotation of the hand about the
object's vertical axis, which the planner samples (u[0] * 2*pi in the
paper's van der Corput scheme). For top grasps the TCP's z axis (the
approach direction of the Panda hand) points straight down.
"""

from __future__ import annotations

import math

from attachments.robot.pose import Pose, quaternion_from_axis_angle, quaternion_multiply, rotate_vector
from attachments.robot.scene import GraspSpec

_POINT_DOWN = quaternion_from_axis_angle((1.0, 0.0, 0.0), math.pi)


def tcp_in_object(grasp: GraspSpec, yaw: float) -> Pose:
    """The TCP frame in the object frame for this grasp turned by `yaw`."""
    turn = quaternion_from_axis_angle((0.0, 0.0, 1.0), yaw)
    rotation = _POINT_DOWN if grasp.tcp_rotation is None else grasp.tcp_rotation
    return Pose(rotate_vector(turn, grasp.tcp_offset), quaternion_multiply(turn, rotation))


def approach_pose(tcp: Pose, distance: float) -> Pose:
    """The pose `distance` straight above `tcp` (same orientation)."""
    return tcp.translated(0.0, 0.0, distance)


def finger_opening_for(grasp: GraspSpec, finger_offset: float = 0.0) -> float:
    """Per-finger joint value that closes the hand to the grasp's width
    (each Panda finger moves half the gap, from `finger_offset` out: `wide_hand`)."""
    return grasp.finger_width / 2.0 - finger_offset


def yaw_from_unit(u: float) -> float:
    """Map a sample in [0, 1] to a yaw in [0, 2*pi)."""
    return (u % 1.0) * 2.0 * math.pi
