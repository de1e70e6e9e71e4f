"""Forward kinematics of one arm in numpy, read from its URDF.

The collision checker needs every link frame of the moving arm for every
configuration it tests. Asking PyBullet costs a round trip per check (reset
the joints, then `getLinkStates`), most of the time of a check; the same
frames are a handful of 4x4 products. This module reads the URDF's joint
chain once and computes the frames of all links for one configuration or a
batch of them (numpy broadcasting; a segment's interpolated configurations
in one call).

Conventions are PyBullet's, so that the frames are interchangeable with
`getLinkStates(...)[4:6]` (the URDF link frames; PyBullet hands those out
rounded to float32, its double-precision centre-of-mass frames agree with
these to 1e-15): link i is PyBullet link i
(the child of joint i in PyBullet's order), the base frame is where
`loadURDF` put the root link, revolute joints rotate about their axis and
prismatic joints slide along it, both in the joint frame that the joint's
`<origin>` places in its parent link's frame.

Frames are homogeneous 4x4 matrices in an array of shape
(..., links + 1, 4, 4): one slot per link and a last one for the base, so
that index -1, PyBullet's index of the base link, is the base.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, Sequence

import numpy as np

from attachments.robot.pose import Pose

REVOLUTE_KINDS = ("revolute", "continuous")
PRISMATIC_KINDS = ("prismatic",)
FIXED_KINDS = ("fixed",)


@dataclass(frozen=True)
class UrdfJoint:
    """One `<joint>` of a URDF: what PyBullet builds the link's motion from."""

    name: str
    kind: str  # revolute, continuous, prismatic or fixed
    parent: str  # parent link name
    child: str  # child link name
    origin: np.ndarray  # 4x4: the joint frame in the parent link's frame
    axis: np.ndarray  # unit 3-vector in the joint frame (zero for fixed joints)


def pose_matrix(pose: Pose) -> np.ndarray:
    """The 4x4 homogeneous matrix of a `Pose`."""
    matrix = np.eye(4)
    matrix[:3, :3] = pose.rotation_matrix()
    matrix[:3, 3] = pose.position
    return matrix


def read_urdf_joints(urdf_path: Path) -> dict[str, UrdfJoint]:
    """Every joint of a URDF, keyed by its child link's name (a link has at
    most one parent joint, so this is how a link finds its joint)."""
    root = ElementTree.parse(urdf_path).getroot()
    joints: dict[str, UrdfJoint] = {}
    for element in root.iter("joint"):
        kind = element.get("type", "")
        parent = element.find("parent")
        child = element.find("child")
        if parent is None or child is None:
            raise ValueError(f"{urdf_path}: joint {element.get('name')!r} needs a parent and a child link")
        origin_element = element.find("origin")
        xyz = (0.0, 0.0, 0.0)
        rpy = (0.0, 0.0, 0.0)
        if origin_element is not None:
            xyz = tuple(float(v) for v in origin_element.get("xyz", "0 0 0").split())
            rpy = tuple(float(v) for v in origin_element.get("rpy", "0 0 0").split())
        axis_element = element.find("axis")
        axis = np.array([1.0, 0.0, 0.0])  # the URDF default
        if axis_element is not None:
            axis = np.array([float(v) for v in axis_element.get("xyz", "1 0 0").split()])
        if kind in FIXED_KINDS:
            axis = np.zeros(3)
        elif kind in REVOLUTE_KINDS + PRISMATIC_KINDS:
            norm = float(np.linalg.norm(axis))
            if norm == 0.0:
                raise ValueError(f"{urdf_path}: joint {element.get('name')!r} has a zero axis")
            axis = axis / norm
        else:
            raise ValueError(f"{urdf_path}: joint {element.get('name')!r}: unsupported type {kind!r}")
        joints[child.get("link", "")] = UrdfJoint(
            name=element.get("name", ""),
            kind=kind,
            parent=parent.get("link", ""),
            child=child.get("link", ""),
            origin=pose_matrix(Pose.from_xyz_rpy(xyz, rpy)),
            axis=axis,
        )
    return joints


def _cross_matrix(axis: np.ndarray) -> np.ndarray:
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class KinematicChain:
    """The link frames of one URDF body as a function of its joint values.

    Each link's transform in its parent's frame is origin @ motion(v). With
    Rodrigues' formula the motion of a revolute joint is
    I + sin(v) K + (1 - cos(v)) K^2 (K the cross-product matrix of the
    axis), that of a prismatic joint a translation by v * axis. So a link's
    local transform is linear in (1, sin v, cos v, v): the chain keeps four
    4x4 coefficient matrices per link (`basis`), one small product gives
    every local transform at once, and one product per link along the tree
    gives the world frames.
    """

    def __init__(self, urdf_path: Path, link_names: Sequence[str], base: Pose) -> None:
        joints = read_urdf_joints(urdf_path)
        index = {name: i for i, name in enumerate(link_names)}
        count = len(link_names)
        parents: list[int] = []
        basis = np.zeros((count, 4, 4, 4))
        revolute = np.zeros(count, dtype=bool)
        prismatic = np.zeros(count, dtype=bool)
        for i, name in enumerate(link_names):
            joint = joints.get(name)
            if joint is None:
                raise ValueError(f"{urdf_path}: link {name!r} has no parent joint")
            parent = -1 if joint.parent not in index else index[joint.parent]
            if parent >= i:
                raise ValueError(f"{urdf_path}: link {name!r} comes before its parent {joint.parent!r}")
            parents.append(parent)
            k = np.zeros((4, 4))
            k[:3, :3] = _cross_matrix(joint.axis)
            slide = np.zeros((4, 4))
            slide[:3, 3] = joint.axis
            basis[i, 0] = joint.origin
            if joint.kind in REVOLUTE_KINDS:
                revolute[i] = True
                basis[i, 0] += joint.origin @ k @ k
                basis[i, 1] = joint.origin @ k
                basis[i, 2] = -joint.origin @ k @ k
            elif joint.kind in PRISMATIC_KINDS:
                prismatic[i] = True
                basis[i, 3] = joint.origin @ slide
        self.link_names = tuple(link_names)
        self.parents = tuple(parents)
        self.revolute = revolute
        self.prismatic = prismatic
        self.base = pose_matrix(base)
        # (link, coefficient, 16): local = (1, sin v, cos v, v) @ basis, per link.
        self.basis = basis.reshape(count, 4, 16)
        # Scratch space of `frames_from_local` (the base slot is set once and
        # never written again), with the views of each step made once.
        self._scratch_frames = np.empty((count + 1, 4, 4))
        self._scratch_frames[-1] = self.base
        self.scratch_local = np.empty(16 * count)
        local = self.scratch_local.reshape(count, 4, 4)
        self._scratch_steps = [
            (self._scratch_frames[parent], local[i], self._scratch_frames[i]) for i, parent in enumerate(parents)
        ]

    @property
    def link_count(self) -> int:
        return len(self.link_names)

    def link_frames(self, values: np.ndarray) -> np.ndarray:
        """World frames for joint values of shape (..., links): one value per
        PyBullet joint (ignored for fixed joints). Returns (..., links + 1,
        4, 4), the last slot holding the base frame."""
        values = np.asarray(values, dtype=float)
        batch = values.shape[:-1]
        angles = np.where(self.revolute, values, 0.0)
        coefficients = np.empty(batch + (self.link_count, 1, 4))
        coefficients[..., 0, 0] = 1.0
        np.sin(angles, out=coefficients[..., 0, 1])
        np.cos(angles, out=coefficients[..., 0, 2])
        np.multiply(values, self.prismatic, out=coefficients[..., 0, 3])
        local = np.matmul(coefficients, self.basis)
        if not batch:
            self.scratch_local[:] = local.reshape(-1)
            return self.frames_from_local()
        return self.frames_from_locals(local.reshape(batch + (self.link_count, 4, 4)))

    def frames_from_locals(self, local: np.ndarray) -> np.ndarray:
        """World frames (..., links + 1, 4, 4) from the local transforms
        (..., links, 4, 4) of a batch of configurations: one product per
        link over the whole batch."""
        batch = local.shape[:-3]
        # Link-major layout: each link's frames are one contiguous block.
        frames = np.empty((self.link_count + 1,) + batch + (4, 4))
        frames[-1] = self.base
        for i, parent in enumerate(self.parents):
            np.matmul(frames[parent], local[..., i, :, :], out=frames[i])
        return np.moveaxis(frames, 0, -3)

    def frames_from_local(self) -> np.ndarray:
        """The link frames (links + 1, 4, 4) of one configuration whose
        local transforms the caller has written into `scratch_local`
        (16 per link, row-major): one `dot` per link into scratch buffers,
        then a copy. This runs for every collision check, where the fixed
        cost of a numpy call (about a microsecond) is what counts."""
        for parent_frame, local, frame in self._scratch_steps:
            parent_frame.dot(local, out=frame)
        return self._scratch_frames.copy()


@dataclass(frozen=True)
class _BatchPlan:
    """`ArmKinematics.link_frames` of a batch at one finger opening: the
    arm-joint links by products along the chain, the others as constant
    offsets from their nearest arm-joint ancestor."""

    basis: np.ndarray  # (2 dof + 1, 16 * dof): (sin q, cos q, 1) -> the arm-joint links' local transforms
    arm_links: tuple[tuple[int, int], ...]  # (link, parent) in chain order
    tails: np.ndarray  # the other links
    anchors: np.ndarray  # each one's nearest arm-joint ancestor (-1: the base)
    transforms: np.ndarray  # (tails, 1, 4, 4): its frame in the anchor's frame
    tail_block: tuple[int, int, int] | None  # (anchor, first, last + 1) if all share one anchor and are consecutive


class ArmLike(Protocol):
    """What `ArmKinematics.for_arm` reads of a `world.ArmModel`."""

    link_names: tuple[str, ...]
    base: Pose
    arm_joints: tuple[int, ...]
    finger_joints: tuple[int, ...]


class ArmKinematics:
    """Forward kinematics of one arm of the `RobotWorld`: its arm joints
    take a configuration, every finger joint the same opening (as
    `RobotWorld.set_arm` does), any other joint stays at zero."""

    def __init__(
        self,
        urdf_path: Path,
        link_names: Sequence[str],
        base: Pose,
        arm_joints: Sequence[int],
        finger_joints: Sequence[int],
    ) -> None:
        self.chain = KinematicChain(urdf_path, link_names, base)
        self.arm_joints = np.array(arm_joints, dtype=int)
        self.finger_joints = np.array(finger_joints, dtype=int)
        # 1 at the finger joints, 0 elsewhere.
        self._finger_pattern = np.zeros(self.chain.link_count)
        self._finger_pattern[self.finger_joints] = 1.0
        # With revolute arm joints, (sin q, cos q, 1) @ a matrix per finger
        # opening gives every local transform of a configuration, and one
        # matrix product those of a whole batch (see `_single_basis`).
        self._revolute_arm = bool(np.all(self.chain.revolute[self.arm_joints]))
        self._vector = np.ones(2 * len(self.arm_joints) + 1)
        self._single_bases: dict[float, np.ndarray] = {}
        self._batch_plans: dict[float, _BatchPlan | None] = {}

    @staticmethod
    def for_arm(urdf_path: Path, arm: ArmLike) -> ArmKinematics:
        return ArmKinematics(urdf_path, arm.link_names, arm.base, arm.arm_joints, arm.finger_joints)

    def joint_values(self, q: np.ndarray | Sequence[float], finger_opening: float) -> np.ndarray:
        """Per-joint values (..., links) for arm configurations (..., dof)."""
        q = np.asarray(q, dtype=float)
        values = np.empty(q.shape[:-1] + (self.chain.link_count,))
        values[...] = self._finger_pattern * finger_opening
        values[..., self.arm_joints] = q
        return values

    def link_frames(self, q: np.ndarray | Sequence[float], finger_opening: float) -> np.ndarray:
        """Frames (..., links + 1, 4, 4) of every link (base last, at -1)
        for one configuration (dof,) or a batch (n, dof)."""
        q = np.asarray(q, dtype=float)
        if not self._revolute_arm:
            return self.chain.link_frames(self.joint_values(q, finger_opening))
        dof = q.shape[-1]
        if q.ndim == 1:
            vector = self._vector
            np.sin(q, out=vector[:dof])
            np.cos(q, out=vector[dof : 2 * dof])
            np.dot(vector, self._single_basis(finger_opening), out=self.chain.scratch_local)
            return self.chain.frames_from_local()
        # A batch: the same product for every row at once (one matrix
        # product gives all local transforms), then one product per link.
        batch = q.shape[:-1]
        vectors = np.empty(batch + (2 * dof + 1,))
        np.sin(q, out=vectors[..., :dof])
        np.cos(q, out=vectors[..., dof : 2 * dof])
        vectors[..., -1] = 1.0
        plan = self._batch_plan(finger_opening)
        if plan is None:
            local = np.dot(vectors, self._single_basis(finger_opening)).reshape(batch + (self.chain.link_count, 4, 4))
            return self.chain.frames_from_locals(local)
        # Only the arm-joint links need a product each; every other link is
        # its nearest arm-joint ancestor's frame times a constant.
        local = np.dot(vectors, plan.basis).reshape(batch + (len(self.arm_joints), 4, 4))
        frames = np.empty((self.chain.link_count + 1,) + batch + (4, 4))
        frames[-1] = self.chain.base
        for k, (link, parent) in enumerate(plan.arm_links):
            np.matmul(frames[parent], local[..., k, :, :], out=frames[link])
        if plan.tail_block is not None:  # one anchor, consecutive links (the Panda's hand)
            anchor, first, last = plan.tail_block
            np.matmul(frames[anchor], plan.transforms, out=frames[first:last])
        else:
            frames[plan.tails] = np.matmul(frames[plan.anchors], plan.transforms)
        return np.moveaxis(frames, 0, -3)

    def _batch_plan(self, finger_opening: float) -> _BatchPlan | None:
        """How `link_frames` computes a batch with the fingers at
        `finger_opening` (kept per opening); None if an arm-joint link hangs
        from a link that no arm joint moves (then every link gets its own
        product)."""
        if finger_opening not in self._batch_plans:
            if len(self._batch_plans) >= 16:
                self._batch_plans.clear()
            self._batch_plans[finger_opening] = self._make_batch_plan(finger_opening)
        return self._batch_plans[finger_opening]

    def _make_batch_plan(self, finger_opening: float) -> _BatchPlan | None:
        chain, arm = self.chain, [int(link) for link in self.arm_joints]
        basis = self._single_basis(finger_opening).reshape(-1, chain.link_count, 16)
        constant = basis[-1].reshape(chain.link_count, 4, 4)  # the local transforms of the other links
        anchors: dict[int, int] = {}
        transforms: dict[int, np.ndarray] = {}
        for link, parent in enumerate(chain.parents):
            if link in arm:
                if parent != -1 and parent not in arm:
                    return None
            elif parent == -1 or parent in arm:
                anchors[link], transforms[link] = parent, constant[link]
            else:
                anchors[link], transforms[link] = anchors[parent], transforms[parent] @ constant[link]
        tails = sorted(anchors)
        same_anchor = len({anchors[link] for link in tails}) == 1
        consecutive = tails == list(range(tails[0], tails[0] + len(tails))) if tails else False
        return _BatchPlan(
            basis=basis[:, arm].reshape(basis.shape[0], -1),
            arm_links=tuple((link, chain.parents[link]) for link in arm),
            tails=np.array(tails, dtype=int),
            anchors=np.array([anchors[link] for link in tails], dtype=int),
            transforms=np.array([transforms[link] for link in tails]).reshape(-1, 1, 4, 4),
            tail_block=(anchors[tails[0]], tails[0], tails[-1] + 1) if same_anchor and consecutive else None,
        )

    def _single_basis(self, finger_opening: float) -> np.ndarray:
        """The (2 dof + 1, 16 links) matrix taking (sin q, cos q, 1) to all
        local transforms, row-major, with the fingers at `finger_opening`:
        the arm joints' sine and cosine rows, and a constant row holding
        every other joint at its value. Kept per opening (a collision
        context uses one)."""
        basis = self._single_bases.get(finger_opening)
        if basis is None:
            chain, dof, count = self.chain, len(self.arm_joints), self.chain.link_count
            values = self._finger_pattern * finger_opening
            constant = np.stack([np.ones(count), np.sin(values * chain.revolute), np.cos(values * chain.revolute), values * chain.prismatic], axis=1)
            constant[self.arm_joints] = (1.0, 0.0, 0.0, 0.0)
            basis = np.zeros((2 * dof + 1, count, 16))
            for k, link in enumerate(self.arm_joints):
                basis[k, link] = chain.basis[link, 1]
                basis[dof + k, link] = chain.basis[link, 2]
            basis[-1] = np.einsum("lc,lcj->lj", constant, chain.basis)
            basis = basis.reshape(2 * dof + 1, 16 * count)
            if len(self._single_bases) >= 16:
                self._single_bases.clear()
            self._single_bases[finger_opening] = basis
        return basis
