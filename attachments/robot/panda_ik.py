"""Closed-form inverse kinematics of a Franka Panda arm, through frankik.

Why: PyBullet's damped least squares starts from one configuration and converges to
the IK branch nearest to it, or to nothing. Near the edge of the arm's reach (a tray at
arm's length, the top of a tower under a ceiling) the configurations that reach a pose
form a small part of the joint space, and a handful of random starts finds them by
luck: on the RA-L 2018 blocksworld, 8 of 14 IK queries that six restarts gave up on had
collision-free answers that 100 restarts found. The Panda's geometry has a closed-form
solution once the last joint's angle is fixed (He and Liu, ICCMA 2021; the `frankik`
package implements it): a sweep of that angle lists every branch that reaches the pose,
so a pose IK misses is one that the arm truly cannot take, up to the sweep's step.

`AnalyticArmIk.for_arm` checks on random configurations that the arm's URDF has the
Panda's kinematics (its TCP a fixed offset from the flange that frankik computes) and
returns None otherwise, so another arm keeps the numeric solver.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import frankik
import numpy as np

from attachments.robot.kinematics import pose_matrix
from attachments.robot.pose import Pose

Configuration = tuple[float, ...]

# Angles of the last joint tried, over its range: a branch whose interval of last-joint
# angles is narrower than the step (7.6 degrees) can be missed.
LAST_JOINT_SAMPLES = 48
# frankik's `fk` is the flange frame times the Franka hand's TCP offset; its `ik` takes
# the flange frame.
_HAND_OFFSET_INVERSE = np.linalg.inv(frankik.FrankaKinematics.FrankaHandTCPOffset)
# How far the URDF's kinematics may differ from frankik's model (metres, in matrix entries).
MODEL_TOLERANCE = 1e-6
MODEL_CHECKS = 6  # random configurations compared


def _frankik_flange(q: np.ndarray) -> np.ndarray:
    return frankik.fk(q) @ _HAND_OFFSET_INVERSE


@dataclass(frozen=True)
class AnalyticArmIk:
    """Every IK answer of one Panda arm for a TCP pose, nearest to a seed first."""

    world_to_base: np.ndarray  # 4x4: world frame -> the arm's base frame
    tcp_to_flange: np.ndarray  # 4x4: the flange's frame in the TCP's
    lower: np.ndarray  # the joint limits both the URDF and frankik's Panda allow
    upper: np.ndarray
    last_joint_angles: np.ndarray

    @classmethod
    def for_arm(cls, base: Pose, lower: Sequence[float], upper: Sequence[float],
                tcp_in_world: Callable[[Configuration], Pose],
                rng: np.random.Generator) -> AnalyticArmIk | None:
        """The solver for an arm on `base` whose TCP pose, as a function of the
        configuration, is `tcp_in_world`; None if that is not a Panda's flange times one
        fixed offset (checked on MODEL_CHECKS random configurations)."""
        world_to_base = np.linalg.inv(pose_matrix(base))
        if len(lower) != 7:
            return None
        low = np.maximum(np.asarray(lower, dtype=float), frankik.q_min_panda)
        high = np.minimum(np.asarray(upper, dtype=float), frankik.q_max_panda)
        if np.any(low >= high):
            return None
        offset: np.ndarray | None = None
        for _ in range(MODEL_CHECKS):
            q = rng.uniform(low, high)
            tcp = world_to_base @ pose_matrix(tcp_in_world(tuple(float(v) for v in q)))
            flange_to_tcp = np.linalg.inv(_frankik_flange(q)) @ tcp
            if offset is None:
                offset = flange_to_tcp
            elif np.abs(flange_to_tcp - offset).max() > MODEL_TOLERANCE:
                return None
        assert offset is not None
        angles = np.linspace(low[6], high[6], LAST_JOINT_SAMPLES)
        return cls(world_to_base, np.linalg.inv(offset), low, high, angles)

    def solutions(self, target: Pose, seed: Configuration) -> np.ndarray:
        """The configurations (n, 7) that put the TCP at `target` (world frame), within
        the joint limits, the one nearest to `seed` first; the seed's own last-joint angle
        is tried with the sweep, so a pose next to the seed's gets an answer next to it."""
        flange = self.world_to_base @ pose_matrix(target) @ self.tcp_to_flange
        start = np.asarray(seed, dtype=float)
        answers = [frankik.ik_full(flange, start, float(angle))
                   for angle in (float(np.clip(start[6], self.lower[6], self.upper[6])), *self.last_joint_angles)]
        found = np.concatenate(answers)
        found = found[~np.isnan(found).any(axis=1)]
        found = found[np.all((found >= self.lower) & (found <= self.upper), axis=1)]
        return found[np.argsort(np.linalg.norm(found - start, axis=1), kind="stable")]
