"""From a stored grasp and a sampled yaw to TCP poses.

A grasp set stores, per object kind, where the TCP goes relative to the
object; the one free parameter is the rotation of the hand about the
object's vertical axis, which the planner samples (u[0] * 2*pi in the
paper's van der Corput scheme). For top grasps the TCP's z axis (the
approach direction of the Panda hand) points straight down.
"""

from __future__ import annotations

import math

import numpy as np

from attachments.robot.meshes import TriangleMesh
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


def grasp_width(mesh: TriangleMesh, tcp: Pose) -> float:
    """The mesh's extent along the line through the TCP along its y axis (the fingers'
    closing axis): where the closed fingers touch it.  0 if the line misses the mesh."""
    origin = np.array(tcp.position)
    direction = tcp.rotation_matrix()[:, 1]
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    edge1, edge2 = b - a, c - a
    p = np.cross(direction, edge2)
    det = np.einsum("ij,ij->i", edge1, p)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origin - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, edge1)
    v = (q @ direction) * inv
    t = np.einsum("ij,ij->i", edge2, q) * inv
    hit = ok & (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1.0 + 1e-9)
    if not hit.any():
        return 0.0
    return float(t[hit].max() - t[hit].min())


def too_wide_to_straddle(mesh: TriangleMesh, tcp: Pose, gap: float, margin: float) -> bool:
    """Whether the open fingers, `gap` apart across the tool point, surely cut into the
    mesh at the tool pose `tcp` (in the mesh's frame): the mesh spans more than gap + 2
    margin along the closing line, where the finger pads are.  A cube grasped at 45
    degrees is 113 mm across for a 100 mm hand; never true where the IK test could pass
    (the margin covers its tolerances)."""
    return grasp_width(mesh, tcp) > gap + 2.0 * margin
