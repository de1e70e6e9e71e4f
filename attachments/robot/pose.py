"""Rigid transforms as small immutable values.

Everything in this package that is a frame (a TCP pose, a grasp transform, an
object pose, a link frame) is a `Pose`: a position and a unit quaternion in
PyBullet's (x, y, z, w) order. Keeping one convention, and keeping the values
immutable, lets states and witnesses share poses freely and hash them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]  # (x, y, z, w)

IDENTITY_QUATERNION: Quaternion = (0.0, 0.0, 0.0, 1.0)


def quaternion_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """Hamilton product a*b (apply b first, then a), both in (x, y, z, w)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def quaternion_conjugate(q: Quaternion) -> Quaternion:
    return (-q[0], -q[1], -q[2], q[3])


def rotate_vector(q: Quaternion, v: Vector3) -> Vector3:
    """Rotate v by the unit quaternion q."""
    x, y, z, w = q
    vx, vy, vz = v
    # t = 2 * cross(q.xyz, v); v' = v + w * t + cross(q.xyz, t)
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def quaternion_from_axis_angle(axis: Vector3, angle: float) -> Quaternion:
    norm = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    s = math.sin(angle / 2.0) / norm
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2.0))


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> Quaternion:
    """URDF convention: R = Rz(yaw) * Ry(pitch) * Rx(roll)."""
    qx = quaternion_from_axis_angle((1.0, 0.0, 0.0), roll)
    qy = quaternion_from_axis_angle((0.0, 1.0, 0.0), pitch)
    qz = quaternion_from_axis_angle((0.0, 0.0, 1.0), yaw)
    return quaternion_multiply(qz, quaternion_multiply(qy, qx))


def quaternion_angle(a: Quaternion, b: Quaternion) -> float:
    """Rotation angle (radians, in [0, pi]) that takes orientation a to b."""
    dot = abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
    return 2.0 * math.acos(min(1.0, dot))


def quaternion_slerp(a: Quaternion, b: Quaternion, t: float) -> Quaternion:
    """Spherical interpolation along the shorter arc."""
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    if dot < 0.0:
        b = (-b[0], -b[1], -b[2], -b[3])
        dot = -dot
    if dot > 0.9995:
        q = tuple(ai + t * (bi - ai) for ai, bi in zip(a, b))
    else:
        theta = math.acos(dot)
        sa = math.sin((1.0 - t) * theta) / math.sin(theta)
        sb = math.sin(t * theta) / math.sin(theta)
        q = tuple(sa * ai + sb * bi for ai, bi in zip(a, b))
    norm = math.sqrt(sum(c * c for c in q))
    return (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm)


def yaw_of_quaternion(q: Quaternion) -> float:
    """Heading of the rotated x axis projected on the ground plane."""
    fx, fy, _ = rotate_vector(q, (1.0, 0.0, 0.0))
    return math.atan2(fy, fx)


@dataclass(frozen=True)
class Pose:
    """A frame: `position` in metres and `orientation` as (x, y, z, w)."""

    position: Vector3 = (0.0, 0.0, 0.0)
    orientation: Quaternion = IDENTITY_QUATERNION

    def __mul__(self, other: Pose) -> Pose:
        """Compose: (self * other) maps other's frame through self."""
        moved = rotate_vector(self.orientation, other.position)
        return Pose(
            (
                self.position[0] + moved[0],
                self.position[1] + moved[1],
                self.position[2] + moved[2],
            ),
            quaternion_multiply(self.orientation, other.orientation),
        )

    def inverse(self) -> Pose:
        conj = quaternion_conjugate(self.orientation)
        back = rotate_vector(conj, self.position)
        return Pose((-back[0], -back[1], -back[2]), conj)

    def transform_point(self, point: Vector3) -> Vector3:
        moved = rotate_vector(self.orientation, point)
        return (
            self.position[0] + moved[0],
            self.position[1] + moved[1],
            self.position[2] + moved[2],
        )

    def translated(self, dx: float, dy: float, dz: float) -> Pose:
        """Same orientation, shifted in the *world* frame."""
        x, y, z = self.position
        return Pose((x + dx, y + dy, z + dz), self.orientation)

    def rotation_matrix(self) -> np.ndarray:
        x, y, z, w = self.orientation
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )

    @staticmethod
    def from_xyz_yaw(x: float, y: float, z: float, yaw: float) -> Pose:
        return Pose((x, y, z), quaternion_from_axis_angle((0.0, 0.0, 1.0), yaw))

    @staticmethod
    def from_xyz_rpy(xyz: Vector3, rpy: Vector3) -> Pose:
        return Pose(tuple(float(c) for c in xyz), quaternion_from_rpy(*rpy))


@dataclass(frozen=True)
class SetDown:
    """How an arm left an object where it rests: its grasp, and the arm's configuration
    at the place pose (None until the place's IK has run).  That configuration reaches
    the pose, so a later pick of the object the same way starts its IK there: near the
    edge of the workspace (a low tray) few grasp angles reach, and IK started from the
    arm's home finds none of them."""

    hand: str
    grasp: str
    grasp_yaw: float
    configuration: tuple[float, ...] | None = None


@dataclass(frozen=True)
class UprightPose:
    """Pose of an object standing upright on a surface.

    Cups and cans only ever rest upright, so the base centre (x, y, z) and a
    heading `yaw` about the vertical axis say everything; z is the height of
    the object's bottom face.

    `set_down_by` is how an arm left it here (`SetDown`), None where the scene put it.  It
    is a hint for the next pick, not part of where the object is: poses compare and hash
    without it, so that states that differ only in it share their memoised answers (a
    witness found from either holds in both) and an effect's declared dependencies stay
    those of the pose.
    """

    x: float
    y: float
    z: float
    yaw: float = 0.0
    set_down_by: SetDown | None = field(default=None, compare=False)

    def to_pose(self) -> Pose:
        return Pose.from_xyz_yaw(self.x, self.y, self.z, self.yaw)


def position_distance(a: Pose, b: Pose) -> float:
    return math.dist(a.position, b.position)


def interpolate_pose(a: Pose, b: Pose, t: float) -> Pose:
    """Straight line in position, slerp in orientation."""
    position = tuple(pa + t * (pb - pa) for pa, pb in zip(a.position, b.position))
    return Pose(position, quaternion_slerp(a.orientation, b.orientation, t))
