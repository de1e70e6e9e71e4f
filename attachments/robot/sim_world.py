"""The replayer's own PyBullet world: the scene built afresh, nothing shared with the planner.

One private PyBullet DIRECT client holds the arms loaded from the scene's URDF (PyBullet's
collision shapes of its meshes), every table and obstacle as a PyBullet box and every
movable object as a PyBullet cylinder. The simulated robot (`sim_robot.py`) puts them where
its own record says and reads forward kinematics from PyBullet; the contact judge
(`sim_contacts.py`) asks PyBullet what touches what. Only the scene file (`scene.py`) and
the pose arithmetic (`pose.py`) come from the planner's package: not its world, kinematics
or collision models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from attachments.robot.pose import Pose
from attachments.robot.quiet import load_urdf, pybullet
from attachments.robot.scene import ARM_DOF, ObjectSpec, Scene

Configuration = tuple[float, ...]
BASE = -1  # PyBullet's index of a body's base link


@dataclass(frozen=True)
class SimArm:
    """One arm in the client: its joints and links as the URDF defines them."""

    hand: str
    body: int
    arm_joints: tuple[int, ...]  # the first ARM_DOF revolute joints, in URDF order
    finger_joints: tuple[int, ...]  # the prismatic joints
    tcp_link: int
    link_names: tuple[str, ...]  # index = PyBullet link index; the base link comes first in `names`
    base_name: str
    parents: tuple[int, ...]  # parent link of each link (BASE for the base)
    lower: Configuration
    upper: Configuration
    shaped: tuple[int, ...]  # links with a collision shape (BASE included if it has one)

    def name(self, link: int) -> str:
        return f"{self.hand}/{self.base_name if link == BASE else self.link_names[link]}"

    def descends_from(self, link: int, ancestor: int) -> bool:
        while link != BASE:
            if link == ancestor:
                return True
            link = self.parents[link]
        return ancestor == BASE


# V-HACD settings of the replay's movable meshes: the judge allows 1 mm of interpenetration,
# and a Hanoi disc's decomposition must leave its cavity open to within that around the
# peg and the handle below (100 000 voxels fill it by 18 mm, a million by 1.0 mm, four
# million by 0.2 mm in 34 s, kept on disk like the planner's).
REPLAY_VHACD_OPTIONS = {"resolution": 4_000_000}


class SimWorld:
    """The PyBullet client of one replay; see the module docstring."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.client = pybullet.connect(pybullet.DIRECT)
        try:
            self.arms: dict[str, SimArm] = {spec.hand: self._load_arm(spec.hand, spec.base) for spec in scene.robot.arms}
            self.box_bodies: dict[str, int] = {box.name: self._box(box.half_extents, box.center)
                                               for box in scene.static_boxes}
            self.box_bodies.update({spec.name: self._static_mesh(spec.mesh_path, spec.pose)
                                    for spec in scene.fixed_meshes})
            self.object_bodies: dict[str, int] = {obj.name: self._object_body(obj) for obj in scene.objects}
        except BaseException:
            self.close()
            raise
        self.names_of_bodies = {body: name for name, body in {**self.box_bodies, **self.object_bodies}.items()}

    # -- lifetime -------------------------------------------------------------

    def close(self) -> None:
        if self.client >= 0 and pybullet.isConnected(physicsClientId=self.client):
            pybullet.disconnect(physicsClientId=self.client)
        self.client = -1

    # -- building -------------------------------------------------------------

    def _load_arm(self, hand: str, base: Pose) -> SimArm:
        c = self.client
        urdf = self.scene.robot.urdf_path
        body = load_urdf(self.scene.path, urdf, basePosition=base.position, baseOrientation=base.orientation,
                         useFixedBase=True, physicsClientId=c)
        arm_joints, finger_joints, names, parents, lower, upper = [], [], [], [], [], []
        tcp_link = -2
        for j in range(pybullet.getNumJoints(body, physicsClientId=c)):
            info = pybullet.getJointInfo(body, j, physicsClientId=c)
            names.append(info[12].decode())
            parents.append(int(info[16]))
            if names[-1] == self.scene.robot.tcp_link:
                tcp_link = j
            if info[2] == pybullet.JOINT_REVOLUTE and len(arm_joints) < ARM_DOF:
                arm_joints.append(j)
                lower.append(float(info[8]))
                upper.append(float(info[9]))
            elif info[2] == pybullet.JOINT_PRISMATIC:
                finger_joints.append(j)
        if len(arm_joints) != ARM_DOF or tcp_link < 0:
            raise ValueError(f"{self.scene.path}: robot: URDF {urdf.name} needs {ARM_DOF} revolute joints and a "
                             f"link {self.scene.robot.tcp_link!r}")
        shaped = tuple(link for link in [BASE, *range(len(names))]
                       if pybullet.getCollisionShapeData(body, link, physicsClientId=c))
        base_name = pybullet.getBodyInfo(body, physicsClientId=c)[0].decode()
        return SimArm(hand, body, tuple(arm_joints), tuple(finger_joints), tcp_link, tuple(names), base_name,
                      tuple(parents), tuple(lower), tuple(upper), shaped)

    def _box(self, half_extents: tuple[float, float, float], centre: tuple[float, float, float]) -> int:
        c = self.client
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half_extents, physicsClientId=c)
        return pybullet.createMultiBody(0.0, shape, basePosition=centre, physicsClientId=c)

    def _cylinder(self, radius: float, height: float) -> int:
        c = self.client
        shape = pybullet.createCollisionShape(pybullet.GEOM_CYLINDER, radius=radius, height=height,
                                              physicsClientId=c)
        return pybullet.createMultiBody(0.0, shape, physicsClientId=c)

    def _object_body(self, obj: ObjectSpec) -> int:
        if obj.mesh_path is None:
            return self._cylinder(obj.radius, obj.height)
        from attachments.robot.meshes import pybullet_movable_shape, scene_mesh  # FCL too: only for mesh scenes

        shape = pybullet_movable_shape(scene_mesh(obj.mesh_path), self.client, REPLAY_VHACD_OPTIONS)
        return pybullet.createMultiBody(0.0, shape, physicsClientId=self.client)

    def _static_mesh(self, path: Path, pose: Pose) -> int:
        """A static mesh body (the exact triangles: PyBullet's concave trimesh)."""
        from attachments.robot.meshes import pybullet_static_shape, scene_mesh

        shape = pybullet_static_shape(scene_mesh(path), self.client)
        return pybullet.createMultiBody(0.0, shape, basePosition=pose.position, baseOrientation=pose.orientation,
                                        physicsClientId=self.client)

    # -- putting things where they are ----------------------------------------

    def set_arm(self, hand: str, q: Configuration, fingers: float | None = None) -> None:
        """Joint values of an arm, and of its fingers if given (per finger)."""
        arm = self.arms[hand]
        joints, values = list(arm.arm_joints), [[float(v)] for v in q]
        if fingers is not None:
            joints.extend(arm.finger_joints)
            values.extend([float(fingers)] for _ in arm.finger_joints)
        pybullet.resetJointStatesMultiDof(arm.body, joints, values, physicsClientId=self.client)

    def set_object_pose(self, name: str, pose: Pose) -> None:
        """Move an object's cylinder; `pose` is its base-centre frame (PyBullet's is the middle)."""
        spec = self.scene.object(name)
        centre = pose if spec.mesh_path is not None else pose * Pose((0.0, 0.0, spec.height / 2.0))
        pybullet.resetBasePositionAndOrientation(self.object_bodies[name], centre.position, centre.orientation,
                                                 physicsClientId=self.client)

    # -- reading --------------------------------------------------------------

    def joint_limits(self, hand: str) -> tuple[Configuration, Configuration]:
        return self.arms[hand].lower, self.arms[hand].upper

    def tcp_pose(self, hand: str, q: Configuration) -> Pose:
        """Forward kinematics by PyBullet (the arm is left at q)."""
        self.set_arm(hand, q)
        arm = self.arms[hand]
        state = pybullet.getLinkState(arm.body, arm.tcp_link, computeForwardKinematics=True,
                                      physicsClientId=self.client)
        return Pose(tuple(state[4]), tuple(state[5]))

    def lever_arms(self, hand: str, home: Configuration, held_reach: float = 0.0) -> tuple[float, ...]:
        """Per arm joint, an upper bound on how far from its axis a point it moves can be.

        A point of link L lies within L's radius (frame origin to the farthest corner of its
        collision AABB) of L's frame origin, which lies within the summed distances of the
        frame origins along the chain from the joint out to L (revolute joints keep those
        distances; the fingers' travel is added to theirs); a held object lies within
        `held_reach` of the TCP. Turning a joint by d radians moves such a point by at most
        its bound times d.
        """
        arm, c = self.arms[hand], self.client
        self.set_arm(hand, home, self.scene.robot.finger_open)
        count = len(arm.link_names)
        states = pybullet.getLinkStates(arm.body, list(range(count)), computeForwardKinematics=True,
                                        physicsClientId=c)
        origin = [tuple(state[4]) for state in states]
        offset = []
        for link in range(count):
            parent = arm.parents[link]
            start = pybullet.getBasePositionAndOrientation(arm.body, physicsClientId=c)[0] if parent == BASE \
                else origin[parent]
            travel = self.scene.robot.finger_open if link in arm.finger_joints else 0.0
            offset.append(math.dist(start, origin[link]) + travel)
        radius = {}
        for link in arm.shaped:
            if link == BASE:
                continue
            low, high = pybullet.getAABB(arm.body, link, physicsClientId=c)
            corners = [(x, y, z) for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])]
            radius[link] = max(math.dist(origin[link], corner) for corner in corners)

        def chain(joint: int, link: int) -> float:
            total = 0.0
            while link != joint:
                total += offset[link]
                link = arm.parents[link]
            return total

        bounds = []
        for joint in arm.arm_joints:
            reach = max((chain(joint, link) + r for link, r in radius.items() if arm.descends_from(link, joint)),
                        default=0.0)
            if held_reach > 0.0:
                reach = max(reach, chain(joint, arm.tcp_link) + held_reach)
            bounds.append(reach)
        return tuple(bounds)
