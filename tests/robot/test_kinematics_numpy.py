"""Numpy forward kinematics (attachments/robot/kinematics.py) against PyBullet.

PyBullet computes link frames in double precision but hands out the URDF
link frame (`getLinkStates(...)[4:6]`) through Bullet3's float `b3Transform`:
those two entries are float32-rounded (about 1e-7 m, 1e-6 in a rotation
entry). The centre-of-mass frame (`[0:2]`) and the local inertial offset
(`[2:4]`) come through as doubles, so COM * inertial^-1 is PyBullet's link
frame in double precision: the numpy frames must match it to 1e-9, and the
float32 entries to their rounding.
"""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from attachments.robot.collision import SAFETY_BAND
from attachments.robot.kinematics import ArmKinematics, pose_matrix, read_urdf_joints
from attachments.robot.pose import Pose
from attachments.robot.workcell import Workcell

from conftest import SCENES, SEED

CONFIGURATIONS = 300


@pytest.fixture(scope="module")
def tray_cell() -> Workcell:
    cell = Workcell.from_scene_file(SCENES / "p3_tray3.toml", seed=SEED)
    yield cell
    cell.close()


def pybullet_frames(cell: Workcell, hand: str, q: tuple[float, ...], opening: float) -> tuple[np.ndarray, np.ndarray]:
    """PyBullet's link frames (links, 4, 4): in double precision (from the
    COM frames) and as `getLinkStates` reports them (float32)."""
    world = cell.world
    arm = world.arms[hand]
    world.set_arm(hand, q, opening)
    states = pybullet.getLinkStates(
        arm.body, list(range(len(arm.link_names))), computeForwardKinematics=True, physicsClientId=world.client
    )
    exact = [pose_matrix(Pose(tuple(s[0]), tuple(s[1])) * Pose(tuple(s[2]), tuple(s[3])).inverse()) for s in states]
    reported = [pose_matrix(Pose(tuple(s[4]), tuple(s[5]))) for s in states]
    return np.array(exact), np.array(reported)


@pytest.mark.parametrize("hand", ["left", "right"])
def test_frames_agree_with_pybullet(tray_cell: Workcell, hand: str) -> None:
    world = tray_cell.world
    kinematics = tray_cell.checker.kinematics[hand]
    rng = np.random.default_rng(SEED)
    worst_exact = worst_reported = 0.0
    for _ in range(CONFIGURATIONS):
        q = world.random_configuration(hand, rng)
        opening = float(rng.uniform(0.0, world.finger_open))
        frames = kinematics.link_frames(q, opening)
        exact, reported = pybullet_frames(tray_cell, hand, q, opening)
        assert frames.shape == (len(world.arms[hand].link_names) + 1, 4, 4)
        worst_exact = max(worst_exact, float(np.max(np.abs(frames[:-1] - exact))))
        worst_reported = max(worst_reported, float(np.max(np.abs(frames[:-1] - reported))))
        np.testing.assert_array_equal(frames[-1], pose_matrix(world.arms[hand].base))
    print(f"\n{hand}: numpy vs PyBullet link frames: {worst_exact:.1e} (double), {worst_reported:.1e} (float32 getLinkStates)")
    assert worst_exact <= 1e-9  # metres and rotation-matrix entries (radians for small angles)
    assert worst_reported <= 5e-6
    assert worst_reported > 1e-9  # the float32 rounding is real: this is why the checker has a safety band


def test_tcp_frame_matches_tcp_pose(tray_cell: Workcell) -> None:
    """The TCP link's numpy frame is RobotWorld.tcp_pose (PyBullet)."""
    world = tray_cell.world
    rng = np.random.default_rng(SEED + 1)
    for hand in world.hands:
        arm = world.arms[hand]
        for _ in range(20):
            q = world.random_configuration(hand, rng)
            frame = tray_cell.checker.kinematics[hand].link_frames(q, world.finger_open)[arm.tcp_link]
            np.testing.assert_allclose(frame, pose_matrix(world.tcp_pose(hand, q)), atol=5e-6)


def test_batch_equals_one_by_one(tray_cell: Workcell) -> None:
    world = tray_cell.world
    kinematics = tray_cell.checker.kinematics["left"]
    rng = np.random.default_rng(SEED + 2)
    batch = np.array([world.random_configuration("left", rng) for _ in range(40)])
    frames = kinematics.link_frames(batch, 0.02)
    assert frames.shape == (40, len(world.arms["left"].link_names) + 1, 4, 4)
    for q, batch_frames in zip(batch, frames):
        np.testing.assert_allclose(batch_frames, kinematics.link_frames(tuple(q), 0.02), atol=1e-12)
    # The generic path (per-joint values) is the same computation.
    q = tuple(batch[0])
    np.testing.assert_allclose(
        kinematics.chain.link_frames(kinematics.joint_values(q, 0.02)), kinematics.link_frames(q, 0.02), atol=1e-12
    )


def test_float32_frames_move_hull_points_far_less_than_the_safety_band(tray_cell: Workcell) -> None:
    """The fast collision path sees the link hulls where the numpy frames put
    them, the reference where PyBullet's float32 frames do; its safety band
    must dwarf the difference for the two to agree (see collision.py)."""
    world, checker = tray_cell.world, tray_cell.checker
    rng = np.random.default_rng(SEED + 3)
    worst = 0.0
    for hand in world.hands:
        for _ in range(100):
            q = world.random_configuration(hand, rng)
            frames = checker.kinematics[hand].link_frames(q, world.finger_open)
            reference = checker.link_frames(hand, q, world.finger_open)
            for shape in checker.link_shapes:
                ours = shape.hull.vertices @ frames[shape.link_index, :3, :3].T + frames[shape.link_index, :3, 3]
                pose = reference[shape.link_index]
                theirs = shape.hull.vertices @ pose.rotation_matrix().T + np.array(pose.position)
                worst = max(worst, float(np.max(np.linalg.norm(ours - theirs, axis=1))))
    print(f"\nlargest hull-vertex shift, numpy vs PyBullet frames: {worst * 1e6:.2f} um (band {SAFETY_BAND * 1e6:.0f} um)")
    assert worst < SAFETY_BAND / 10


def test_urdf_joints_are_read(tray_cell: Workcell) -> None:
    joints = read_urdf_joints(tray_cell.scene.robot.urdf_path)
    assert joints["panda_link2"].kind == "revolute" and joints["panda_link2"].parent == "panda_link1"
    assert joints["panda_leftfinger"].kind == "prismatic"
    np.testing.assert_allclose(joints["panda_rightfinger"].axis, (0.0, -1.0, 0.0))
    assert joints["panda_link8"].kind == "fixed" and not joints["panda_link8"].axis.any()
    np.testing.assert_allclose(joints["panda_link1"].origin[:3, 3], (0.0, 0.0, 0.333))


def test_missing_joint_is_an_error(tray_cell: Workcell) -> None:
    arm = tray_cell.world.arms["left"]
    with pytest.raises(ValueError, match="no parent joint"):
        ArmKinematics(tray_cell.scene.robot.urdf_path, ("panda_link0",) + arm.link_names, arm.base, arm.arm_joints, arm.finger_joints)
