"""The replayer's own PyBullet world: the scene built afresh, nothing shared with the planner.

One private PyBullet DIRECT client holds the arms loaded from the scene's URDF (PyBullet's
collision shapes of its meshes), every table and obstacle as a PyBullet box and every
movable object as a PyBullet cylinder. The simulated robot (`sim_robot.py`) puts them where
its own record says and reads forward kinematics from PyBullet; the contact judge
(`sim_contacts.py`) asks PyBullet what touches what. Only the scene file (`scene.py`) and
the pose arithmetic (`pose.py`) come from the planner's package: not its world, kinematics
or collision models.

Collision margins. Bullet pads its convex shapes by a collision margin, and PyBullet's
``getClosestPoints`` reports the distance between the padded shapes: in PyBullet 3.2.7 a
convex mesh (the hull of a URDF link's mesh, of a ``GEOM_MESH`` made from vertices, and
each convex part of a compound read from an OBJ file) stands 1 mm out of its surface, and
so does a concave triangle mesh against anything but a sphere, while boxes, cylinders and
spheres keep their margin inside their size (two 0.1 m cube meshes 0.1 m apart are
reported 0.098 apart; a box 0.099 from a cube mesh; two boxes 0.100). What
``getDynamicsInfo`` calls a body's collision margin is no guide (1 mm for a box that shows
none, 0 for a compound whose parts show 1 mm), so the world measures the padding instead:
`shape_margins` builds one probe of every kind of shape it holds in a scratch client,
reads the reported distance of each pair of probes whose true distance is known, and keeps
by how much it falls short (`SimWorld.margin`: what to add to a reported distance of two
links to get the true one). Every body link records the kinds of shape it was built from.
"""

from __future__ import annotations

import functools
import itertools
import math
import tempfile
from collections.abc import Callable, Mapping
from types import MappingProxyType
from dataclasses import dataclass
from pathlib import Path

from attachments.robot.pose import Pose
from attachments.robot.quiet import c_output_captured, load_urdf, pybullet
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

# The kinds of collision shape in a replay's world, by how they were made: PyBullet
# primitives, the three kinds `meshes` makes of an OBJ ("hull", "trimesh", "compound"), and
# a URDF link's shapes ("urdf " and the geometry's name).
BOX, CYLINDER = "box", "cylinder"
_URDF_GEOMETRIES = {pybullet.GEOM_BOX: "box", pybullet.GEOM_CYLINDER: "cylinder", pybullet.GEOM_SPHERE: "sphere",
                    pybullet.GEOM_CAPSULE: "capsule", pybullet.GEOM_MESH: "mesh"}


class SimWorld:
    """The PyBullet client of one replay; see the module docstring."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.client = pybullet.connect(pybullet.DIRECT)
        self._kinds: dict[tuple[int, int], frozenset[str]] = {}  # (body, link) -> kinds of its shapes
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
        for arm in self.arms.values():
            for link in arm.shaped:
                self._kinds[arm.body, link] = self._urdf_kinds(arm.body, link)
        self.margins = shape_margins(frozenset(itertools.chain.from_iterable(self._kinds.values())))
        # getClosestPoints' query distance that finds every pair whose true distance is below 0
        self.query_distance = max(0.0, *(-margin for margin in self.margins.values()))

    # -- lifetime -------------------------------------------------------------

    def close(self) -> None:
        if self.client >= 0 and pybullet.isConnected(physicsClientId=self.client):
            pybullet.disconnect(physicsClientId=self.client)
        self.client = -1

    # -- margins --------------------------------------------------------------

    def margin(self, body_a: int, link_a: int, body_b: int, link_b: int) -> float:
        """What to add to PyBullet's reported distance of two links to get their true
        distance (module docstring): the measured margins of their kinds of shape; of a link
        with several kinds, the smallest, so that a correction never hides a collision."""
        kinds_a, kinds_b = self._kinds.get((body_a, link_a), ()), self._kinds.get((body_b, link_b), ())
        return min((self.margins.get(_pair(a, b), 0.0) for a in kinds_a for b in kinds_b), default=0.0)

    def _urdf_kinds(self, body: int, link: int) -> frozenset[str]:
        shapes = pybullet.getCollisionShapeData(body, link, physicsClientId=self.client)
        return frozenset(f"urdf {_URDF_GEOMETRIES.get(shape[2], shape[2])}" for shape in shapes)

    def _made(self, body: int, kind: str) -> int:
        self._kinds[body, BASE] = frozenset({kind})
        return body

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
        return self._made(pybullet.createMultiBody(0.0, shape, basePosition=centre, physicsClientId=c), BOX)

    def _cylinder(self, radius: float, height: float) -> int:
        c = self.client
        shape = pybullet.createCollisionShape(pybullet.GEOM_CYLINDER, radius=radius, height=height,
                                              physicsClientId=c)
        return self._made(pybullet.createMultiBody(0.0, shape, physicsClientId=c), CYLINDER)

    def _object_body(self, obj: ObjectSpec) -> int:
        if obj.mesh_path is None:
            return self._cylinder(obj.radius, obj.height)
        from attachments.robot.meshes import pybullet_movable_kind, pybullet_movable_shape, scene_mesh  # FCL too

        mesh = scene_mesh(obj.mesh_path)
        shape = pybullet_movable_shape(mesh, self.client, REPLAY_VHACD_OPTIONS)
        return self._made(pybullet.createMultiBody(0.0, shape, physicsClientId=self.client),
                          pybullet_movable_kind(mesh))

    def _static_mesh(self, path: Path, pose: Pose) -> int:
        """A static mesh body (the exact triangles: PyBullet's concave trimesh)."""
        from attachments.robot.meshes import pybullet_static_kind, pybullet_static_shape, scene_mesh

        mesh = scene_mesh(path)
        shape = pybullet_static_shape(mesh, self.client)
        return self._made(pybullet.createMultiBody(0.0, shape, basePosition=pose.position,
                                                   baseOrientation=pose.orientation, physicsClientId=self.client),
                          pybullet_static_kind(mesh))

    # -- putting things where they are ----------------------------------------

    def set_arm(self, hand: str, q: Configuration, fingers: float | None = None) -> None:
        """Joint values of an arm, and of its fingers if given (per finger)."""
        arm = self.arms[hand]
        joints, values = list(arm.arm_joints), [[float(v)] for v in q]
        if fingers is not None:
            joints.extend(arm.finger_joints)
            values.extend([float(fingers)] for _ in arm.finger_joints)
        pybullet.resetJointStatesMultiDof(arm.body, joints, values, physicsClientId=self.client)

    def set_base(self, hand: str, base: Pose) -> None:
        """Where an arm's base link stands (a robot that drives between stations).  PyBullet
        places a body by its base's inertial frame, not by the link frame loadURDF takes."""
        body = self.arms[hand].body
        info = pybullet.getDynamicsInfo(body, BASE, physicsClientId=self.client)
        centre = base * Pose(tuple(info[3]), tuple(info[4]))
        pybullet.resetBasePositionAndOrientation(body, centre.position, centre.orientation,
                                                 physicsClientId=self.client)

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


# --- measuring the margins (module docstring) ------------------------------------------------------

# Probe gaps: each pair of probes is measured apart and interpenetrating.
_PROBE_GAPS = (0.01, -0.002)
_PROBE_HALF = 0.05  # every probe reaches 5 cm along x from its origin, on both sides


def _pair(a: str, b: str) -> tuple[str, str]:
    return (a, b) if a <= b else (b, a)


@functools.lru_cache(maxsize=8)
def shape_margins(kinds: frozenset[str]) -> Mapping[tuple[str, str], float]:
    """For each pair of the given kinds of shape (in sorted order), by how much PyBullet's
    ``getClosestPoints`` falls short of the true distance of two such shapes, as measured
    on probes in a scratch client: a 0.1 m cube of each kind (a cylinder or a sphere 0.1 m
    across, a capsule of radius 5 cm) whose faces stand a known gap apart along x. Of the
    shortfalls at a gap of 1 cm and at 2 mm of interpenetration the smaller is kept (they
    agree to a micrometre in PyBullet 3.2.7). Two concave triangle meshes are never
    queried (PyBullet does not collide them): 0."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        with tempfile.TemporaryDirectory(prefix="tamp-margins-") as folder:
            def probe(kind: str) -> int:
                return _PROBES[kind.split(" ", 1)[0]](Path(folder), kind, client)

            # two probes of each kind: one stays at the origin, the other stands beside it
            fixed = {kind: probe(kind) for kind in kinds}
            beside = {kind: probe(kind) for kind in kinds}
            margins = {}
            for a, b in itertools.combinations_with_replacement(sorted(kinds), 2):
                shortfalls = []
                for gap in _PROBE_GAPS if (a, b) != ("trimesh", "trimesh") else ():
                    for body in fixed.values():
                        pybullet.resetBasePositionAndOrientation(body, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0, 1.0),
                                                                 physicsClientId=client)
                    for body in beside.values():
                        pybullet.resetBasePositionAndOrientation(body, (0.0, 0.0, 10.0), (0.0, 0.0, 0.0, 1.0),
                                                                 physicsClientId=client)
                    pybullet.resetBasePositionAndOrientation(fixed[a], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0),
                                                             physicsClientId=client)
                    pybullet.resetBasePositionAndOrientation(beside[b], (2 * _PROBE_HALF + gap, 0.0, 0.0),
                                                             (0.0, 0.0, 0.0, 1.0), physicsClientId=client)
                    points = pybullet.getClosestPoints(fixed[a], beside[b], 1.0, physicsClientId=client)
                    if points:
                        shortfalls.append(gap - min(point[8] for point in points))
                margins[a, b] = min(shortfalls, default=0.0)
    finally:
        pybullet.disconnect(physicsClientId=client)
    return MappingProxyType(margins)


_CUBE = [(x, y, z) for x in (-_PROBE_HALF, _PROBE_HALF) for y in (-_PROBE_HALF, _PROBE_HALF)
         for z in (-_PROBE_HALF, _PROBE_HALF)]
_CUBE_TRIANGLES = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
                   (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]


def _cube_obj(folder: Path) -> Path:
    """The probe cube as an OBJ file, and a second cube as a second part 0.5 m above it
    (a compound's parts are its ``o`` groups)."""
    path = folder / "cube.obj"
    if not path.is_file():
        lines = []
        for part, lift in enumerate((0.0, 0.5)):
            lines.append(f"o part{part}")
            lines += [f"v {x!r} {y!r} {z + lift!r}" for x, y, z in _CUBE]
            lines += [f"f {a + 1 + 8 * part} {b + 1 + 8 * part} {c + 1 + 8 * part}" for a, b, c in _CUBE_TRIANGLES]
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _probe_shape(client: int, **options: object) -> int:
    with c_output_captured():
        shape = pybullet.createCollisionShape(physicsClientId=client, **options)
    return pybullet.createMultiBody(0.0, shape, physicsClientId=client)


def _urdf_probe(folder: Path, kind: str, client: int) -> int:
    geometry = {"urdf box": f'<box size="{2 * _PROBE_HALF} {2 * _PROBE_HALF} {2 * _PROBE_HALF}"/>',
                "urdf cylinder": f'<cylinder radius="{_PROBE_HALF}" length="{2 * _PROBE_HALF}"/>',
                "urdf sphere": f'<sphere radius="{_PROBE_HALF}"/>',
                "urdf capsule": f'<capsule radius="{_PROBE_HALF}" length="{2 * _PROBE_HALF}"/>',
                "urdf mesh": f'<mesh filename="{_single_cube_obj(folder)}"/>'}[kind]
    path = folder / f"{kind.replace(' ', '_')}.urdf"
    path.write_text(f'<robot name="probe"><link name="probe"><collision><geometry>{geometry}</geometry>'
                    '</collision></link></robot>\n', encoding="utf-8")
    return load_urdf(path, path, useFixedBase=True, physicsClientId=client)


def _single_cube_obj(folder: Path) -> Path:
    path = folder / "single.obj"
    if not path.is_file():
        lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in _CUBE]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in _CUBE_TRIANGLES]
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


_PROBES: dict[str, Callable[[Path, str, int], int]] = {
    BOX: lambda folder, kind, c: _probe_shape(c, shapeType=pybullet.GEOM_BOX, halfExtents=[_PROBE_HALF] * 3),
    CYLINDER: lambda folder, kind, c: _probe_shape(c, shapeType=pybullet.GEOM_CYLINDER, radius=_PROBE_HALF,
                                                   height=2 * _PROBE_HALF),
    "hull": lambda folder, kind, c: _probe_shape(c, shapeType=pybullet.GEOM_MESH, vertices=_CUBE),
    "trimesh": lambda folder, kind, c: _probe_shape(c, shapeType=pybullet.GEOM_MESH, vertices=_CUBE,
                                                    indices=[i for t in _CUBE_TRIANGLES for i in t],
                                                    flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH),
    "compound": lambda folder, kind, c: _probe_shape(c, shapeType=pybullet.GEOM_MESH,
                                                     fileName=str(_cube_obj(folder))),
    "urdf": _urdf_probe,
}
