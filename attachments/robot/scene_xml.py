"""Scenes of the RA-L 2018 TAMP benchmarks (Lagriffoul et al., "Platform-Independent
Benchmarks for Task and Motion Planning"), read from their XML into frozen dataclasses.

The benchmark describes each problem's world in one XML file, independent of any robot,
so that every planner can be run on the same geometry.  This module reads that file and
checks everything a later importer relies on, so that a bad file fails here, naming the
element, rather than deep inside a collision checker.  It knows nothing of the planner.

Format (lengths in metres; a "3x4" is 12 numbers, a rotation matrix and a translation
column written row by row: ``r11 r12 r13 tx  r21 r22 r23 ty  r31 r32 r33 tz``)::

    <problem>
      <objects>
        <obj>
          <name>disc2</name>
          <geom>cylinder2.obj</geom>        <!-- OBJ mesh in the object's frame -->
          <pose>3x4</pose>                  <!-- the object's frame in the world -->
          <moveable>true</moveable>         <!-- true or false -->
          <grasps>                          <!-- optional -->
            <gc type="side">                <!-- one continuous set of grasps -->
              <template>3x4</template>      <!-- gripper frame in the object's frame -->
              <axis>0 0 1</axis>            <!-- ... turned freely about this axis -->
            </gc>
          </grasps>
          <sop>                             <!-- stable placement; optional, repeatable -->
            <template>3x3</template>        <!-- a resting orientation of the object -->
            <axis>0 0 1</axis>              <!-- ... turned freely about this axis -->
            <distance>0.0</distance>
          </sop>
          <sssp>                            <!-- support region; optional, repeatable -->
            <xmin>..</xmin><xmax>..</xmax>  <!-- a box in the object's frame where    -->
            <ymin>..</ymin><ymax>..</ymax>  <!-- other objects' frames may rest (a    -->
            <zmin>..</zmin><zmax>..</zmax>  <!-- point, a rectangle or a box)         -->
          </sssp>
          <attachments>                     <!-- optional: what rests on it at first -->
            <name>disc1</name>
          </attachments>
        </obj>
      </objects>
      <robots>                              <!-- optional: the robot the authors used -->
        <robot>
          <name>pr2</name> <urdf>models/pr2.urdf</urdf> <basepose>3x4</basepose>
          <movebase>false</movebase> <torso>0.1</torso>
          <left_arm>7 joint values</left_arm> <right_arm>7 joint values</right_arm>
        </robot>
      </robots>
    </problem>

Poses are world poses: an attached object's pose is where it is in the world, not
relative to its support (`world_poses` moves whole stacks).  Rotations (pose, grasp and
placement templates) must be orthonormal with determinant +1 to within
ROTATION_TOLERANCE on every entry of R^T R - I: the shipped files print three decimals,
so a rotation such as 0.707 0.707 is accepted, while a scaled or skewed matrix or a
reflection is refused.  They are then stored as the nearest rotation (a unit quaternion).

Mesh files: a ``geom`` is looked for in the XML's folder, then in the folders beside the
XML (the subfolders of its folder), then in the folders beside the XML's folder (the
subfolders of its parent), which is where the benchmark's ``hanoi_meshes/`` sits for
``hanoi_xml/hanoi3.xml`` and ``clutter_meshes/`` for ``clutter.xml``.  The first level
that has it wins; two folders of one level that both have it are an error (which one is
meant cannot be told).  An absolute ``geom`` is used as it is.

Every error is a `SceneError` with the message ``<file>: <element path>: <reason>``, for
example ``hanoi3.xml: obj 'disc2' / sop / template: expected 9 numbers, got 8``: the
robot package reports a SceneError as an input error (exit 2), so the person who edits
the file is told which element to fix.  Element paths start below ``<problem>``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

import numpy as np
from scipy.spatial.transform import Rotation

from attachments.robot.pose import Pose, Quaternion, Vector3
from attachments.robot.scene import SceneError

# Largest |entry| of R^T R - I accepted as a rotation (see the module docstring).
ROTATION_TOLERANCE = 5e-3

_OBJECT_ELEMENTS = ("name", "geom", "pose", "moveable", "grasps", "sop", "sssp", "attachments")
_ROBOT_ELEMENTS = ("name", "urdf", "basepose", "movebase", "torso", "left_arm", "right_arm")
_BOX_BOUNDS = ("xmin", "xmax", "ymin", "ymax", "zmin", "zmax")


@dataclass(frozen=True)
class GraspTemplate:
    """One continuous set of grasps (a ``gc``): the gripper frame `tcp` in the object's
    frame, turned by any angle about `axis` (a unit vector in the object's frame).
    `kind` is the XML's ``type`` attribute ("side", "top")."""

    kind: str
    tcp: Pose
    axis: Vector3


@dataclass(frozen=True)
class PlacementTemplate:
    """One set of stable placements (a ``sop``): the object rests in orientation
    `rotation` (x, y, z, w) turned by any angle about `axis` (unit); `distance` as given."""

    rotation: Quaternion
    axis: Vector3
    distance: float


@dataclass(frozen=True)
class SupportRegion:
    """Where other objects' frames may rest on this one (an ``sssp``): the box from `low`
    to `high` in this object's frame.  Equal bounds make it a rectangle or a point."""

    low: Vector3
    high: Vector3

    @property
    def is_point(self) -> bool:
        return self.low == self.high

    def contains(self, point: Vector3, tolerance: float = 1e-9) -> bool:
        """Whether a point of this object's frame lies in the box (within `tolerance`)."""
        return all(lo - tolerance <= p <= hi + tolerance for p, lo, hi in zip(point, self.low, self.high))

    def world_bounds(self, pose: Pose) -> tuple[Vector3, Vector3]:
        """The axis-aligned world box around the region when its object is at `pose`."""
        corners = np.array([pose.transform_point((x, y, z)) for x in (self.low[0], self.high[0])
                            for y in (self.low[1], self.high[1]) for z in (self.low[2], self.high[2])])
        return _vector(corners.min(axis=0)), _vector(corners.max(axis=0))


@dataclass(frozen=True)
class BenchmarkObject:
    """One ``obj``.  `mesh_path` is the resolved OBJ file (see the module docstring),
    `mesh_name` the ``geom`` as written; `attachments` names the objects resting on it."""

    name: str
    mesh_name: str
    mesh_path: Path
    pose: Pose
    moveable: bool
    grasps: tuple[GraspTemplate, ...]
    placements: tuple[PlacementTemplate, ...]
    supports: tuple[SupportRegion, ...]
    attachments: tuple[str, ...]


@dataclass(frozen=True)
class SuggestedRobot:
    """The robot the benchmark's authors used (``robot``); the benchmark allows any.
    `urdf` is as written: the benchmark does not ship it.  Unset elements are None / ()."""

    name: str
    urdf: str
    base: Pose
    move_base: bool | None
    torso: float | None
    left_arm: tuple[float, ...]
    right_arm: tuple[float, ...]


@dataclass(frozen=True)
class BenchmarkScene:
    """A whole XML scene: its objects in file order and the suggested robot, if any."""

    name: str
    path: Path
    objects: tuple[BenchmarkObject, ...]
    robot: SuggestedRobot | None

    def object(self, name: str) -> BenchmarkObject:
        found = [obj for obj in self.objects if obj.name == name]
        if not found:
            raise KeyError(f"{self.path}: no object {name!r}")
        return found[0]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(obj.name for obj in self.objects)

    @property
    def moveable_objects(self) -> tuple[BenchmarkObject, ...]:
        return tuple(obj for obj in self.objects if obj.moveable)

    @property
    def fixed_objects(self) -> tuple[BenchmarkObject, ...]:
        return tuple(obj for obj in self.objects if not obj.moveable)


def _vector(values: np.ndarray | tuple[float, ...] | list[float]) -> Vector3:
    return (float(values[0]), float(values[1]), float(values[2]))


def _fail(file: str, path: str, reason: str) -> NoReturn:
    raise SceneError(f"{file}: {path}: {reason}")


class _Node:
    """An XML element with its file and its element path, so that every check can say
    where it failed (``obj 'disc2' / sop / template``)."""

    def __init__(self, file: str, path: str, element: ElementTree.Element) -> None:
        self.file = file
        self.path = path
        self.element = element

    def fail(self, reason: str) -> NoReturn:
        _fail(self.file, self.path, reason)

    def _child(self, element: ElementTree.Element, label: str) -> _Node:
        """Paths start below the root: ``objects``, ``robot 'pr2' / basepose``."""
        return _Node(self.file, label if self.path == "problem" else f"{self.path} / {label}", element)

    def only_children(self, allowed: tuple[str, ...]) -> None:
        """Refuse elements this reader does not know: silently dropping them would plan
        in a world other than the one the file describes."""
        for element in self.element:
            if element.tag not in allowed:
                self.fail(f"unknown element <{element.tag}> (known here: {', '.join(allowed)})")

    def children(self, tag: str) -> list[_Node]:
        """Every child `tag`, numbered ("sop #2") when there is more than one."""
        found = self.element.findall(tag)
        if len(found) == 1:
            return [self._child(found[0], tag)]
        return [self._child(element, f"{tag} #{number}") for number, element in enumerate(found, start=1)]

    def child(self, tag: str) -> _Node:
        node = self.optional_child(tag)
        if node is None:
            self.fail(f"missing <{tag}>")
        return node

    def optional_child(self, tag: str) -> _Node | None:
        found = self.children(tag)
        if len(found) > 1:
            self.fail(f"more than one <{tag}>")
        return found[0] if found else None

    def text(self) -> str:
        value = (self.element.text or "").strip()
        if not value:
            self.fail("empty (expected a value)")
        return value

    def numbers(self, count: int | None = None) -> tuple[float, ...]:
        """Exactly `count` finite numbers (with None: one or more)."""
        words = (self.element.text or "").split()
        wanted = "numbers" if count is None else f"{count} number" if count == 1 else f"{count} numbers"
        if (count is not None and len(words) != count) or not words:
            self.fail(f"expected {wanted}, got {len(words)}")
        try:
            values = tuple(float(word) for word in words)
        except ValueError:
            self.fail(f"expected {wanted}, got {' '.join(words)!r}")
        if not all(math.isfinite(value) for value in values):
            self.fail(f"numbers must be finite, got {' '.join(words)!r}")
        return values

    def number(self) -> float:
        return self.numbers(1)[0]

    def boolean(self) -> bool:
        value = self.text().lower()
        if value not in ("true", "false"):
            self.fail(f"expected true or false, got {value!r}")
        return value == "true"

    def rotation(self, values: tuple[float, ...]) -> Quaternion:
        """Rows of a 3x3 matrix as the nearest unit quaternion, if it is a rotation."""
        matrix = np.array(values, dtype=float).reshape(3, 3)
        error = float(np.max(np.abs(matrix.T @ matrix - np.eye(3))))
        if error > ROTATION_TOLERANCE:
            self.fail(f"not a rotation: R^T R differs from the identity by {error:.3g} "
                      f"(more than the tolerance {ROTATION_TOLERANCE:g})")
        if np.linalg.det(matrix) < 0.0:
            self.fail("not a rotation: the determinant is negative (a reflection)")
        x, y, z, w = Rotation.from_matrix(matrix).as_quat()
        return (float(x), float(y), float(z), float(w))

    def pose(self) -> Pose:
        """A 3x4 matrix, row by row, as a Pose."""
        values = self.numbers(12)
        rotation = self.rotation(values[0:3] + values[4:7] + values[8:11])
        return Pose((values[3], values[7], values[11]), rotation)

    def axis(self) -> Vector3:
        values = self.numbers(3)
        length = math.sqrt(sum(value * value for value in values))
        if length < 1e-9:
            self.fail("the axis must not be the zero vector")
        return _vector(tuple(value / length for value in values))


def load_benchmark_scene(path: str | Path) -> BenchmarkScene:
    """Read and check one benchmark XML scene; any problem is a `SceneError` naming the
    file, the element and the reason."""
    shown = str(path)
    file_path = Path(path)
    try:
        data = file_path.read_bytes()
    except FileNotFoundError:
        raise SceneError(f"{shown}: file not found") from None
    except IsADirectoryError:
        raise SceneError(f"{shown}: is a folder, not an XML file") from None
    except OSError as error:
        raise SceneError(f"{shown}: cannot read: {error.strerror}") from None
    try:
        root = ElementTree.fromstring(data)
    except ElementTree.ParseError as error:
        line, column = error.position
        raise SceneError(f"{shown}: line {line}, column {column + 1}: malformed XML: {error.msg}") from None
    problem = _Node(shown, root.tag, root)
    if root.tag != "problem":
        problem.fail("the root element must be <problem>")
    problem.only_children(("objects", "robots"))
    objects = _read_objects(problem.child("objects"), file_path.resolve())
    _check_attachments(objects, shown)
    robots = problem.optional_child("robots")
    return BenchmarkScene(name=file_path.stem, path=file_path, objects=objects,
                          robot=_read_robot(robots) if robots is not None else None)


def _read_objects(node: _Node, xml_path: Path) -> tuple[BenchmarkObject, ...]:
    node.only_children(("obj",))
    objects: list[BenchmarkObject] = []
    for number, element in enumerate(node.element.findall("obj"), start=1):
        name = _Node(node.file, f"obj #{number}", element).child("name").text()
        obj_node = _Node(node.file, f"obj {name!r}", element)
        if any(obj.name == name for obj in objects):
            obj_node.fail(f"the name {name!r} is used by an earlier object too")
        objects.append(_read_object(obj_node, name, xml_path))
    if not objects:
        node.fail("no <obj>")
    return tuple(objects)


def _read_object(node: _Node, name: str, xml_path: Path) -> BenchmarkObject:
    node.only_children(_OBJECT_ELEMENTS)
    geom = node.child("geom")
    grasps = node.optional_child("grasps")
    attachments = node.optional_child("attachments")
    return BenchmarkObject(
        name=name,
        mesh_name=geom.text(),
        mesh_path=_find_mesh(geom, xml_path),
        pose=node.child("pose").pose(),
        moveable=node.child("moveable").boolean(),
        grasps=_read_grasps(grasps) if grasps is not None else (),
        placements=tuple(_read_placement(sop) for sop in node.children("sop")),
        supports=tuple(_read_support(sssp) for sssp in node.children("sssp")),
        attachments=_read_attachments(attachments) if attachments is not None else (),
    )


def mesh_folders(xml_path: Path) -> list[list[Path]]:
    """Where a scene's meshes are looked for, level by level: the XML's folder; the
    folders beside the XML; the folders beside the XML's folder (module docstring)."""
    folder = xml_path.resolve().parent
    beside_folder = [entry for entry in _subfolders(folder.parent) if entry != folder]
    return [[folder], _subfolders(folder), beside_folder]


def _subfolders(folder: Path) -> list[Path]:
    """The folders in `folder`, by name (none if it cannot be listed)."""
    try:
        return sorted(entry for entry in folder.iterdir() if entry.is_dir())
    except OSError:
        return []


def _find_mesh(node: _Node, xml_path: Path) -> Path:
    name = node.text()
    if Path(name).is_absolute():
        if not Path(name).is_file():
            node.fail(f"mesh {name!r} not found")
        return Path(name)
    levels = mesh_folders(xml_path)
    for level in levels:
        found = [folder / name for folder in level if (folder / name).is_file()]
        if len(found) > 1:
            node.fail(f"mesh {name!r} is in more than one folder: {', '.join(str(f) for f in found)}")
        if found:
            return found[0]
    searched = ", ".join(str(folder) for level in levels for folder in level)
    node.fail(f"mesh {name!r} not found (looked in {searched})")


def _read_grasps(node: _Node) -> tuple[GraspTemplate, ...]:
    node.only_children(("gc",))
    grasps = []
    for gc in node.children("gc"):
        gc.only_children(("template", "axis"))
        kind = (gc.element.get("type") or "").strip()
        if not kind:
            gc.fail("missing the attribute type (say type=\"side\" or type=\"top\")")
        grasps.append(GraspTemplate(kind=kind, tcp=gc.child("template").pose(), axis=gc.child("axis").axis()))
    return tuple(grasps)


def _read_placement(node: _Node) -> PlacementTemplate:
    node.only_children(("template", "axis", "distance"))
    template = node.child("template")
    return PlacementTemplate(rotation=template.rotation(template.numbers(9)), axis=node.child("axis").axis(),
                             distance=node.child("distance").number())


def _read_support(node: _Node) -> SupportRegion:
    node.only_children(_BOX_BOUNDS)
    low, high = [], []
    for axis in "xyz":
        lo, hi = node.child(f"{axis}min").number(), node.child(f"{axis}max").number()
        if lo > hi:
            node.fail(f"{axis}min {lo:g} is greater than {axis}max {hi:g}")
        low.append(lo)
        high.append(hi)
    return SupportRegion(low=_vector(low), high=_vector(high))


def _read_attachments(node: _Node) -> tuple[str, ...]:
    node.only_children(("name",))
    return tuple(name.text() for name in node.children("name"))


def _check_attachments(objects: tuple[BenchmarkObject, ...], file: str) -> None:
    """Each attachment names a known object that rests on nothing else, and no object
    rests, through others, on itself: the support relation must be a forest."""
    names = {obj.name for obj in objects}
    support: dict[str, str] = {}
    for obj in objects:
        where = f"obj {obj.name!r} / attachments"
        for child in obj.attachments:
            if child not in names:
                _fail(file, where, f"names {child!r}, which is no object of this scene")
            if child == obj.name:
                _fail(file, where, f"{child!r} cannot rest on itself")
            if child in support:
                _fail(file, where, f"{child!r} already rests on {support[child]!r}")
            support[child] = obj.name
    for obj in objects:
        chain = [obj.name]
        while chain[-1] in support and support[chain[-1]] not in chain:
            chain.append(support[chain[-1]])
        if chain[-1] in support:
            loop = chain[chain.index(support[chain[-1]]):] + [support[chain[-1]]]
            _fail(file, f"obj {loop[1]!r} / attachments",
                  f"attachment cycle: {' rests on '.join(repr(name) for name in loop)}")


def _read_robot(node: _Node) -> SuggestedRobot | None:
    node.only_children(("robot",))
    robots = node.children("robot")
    if not robots:
        return None
    if len(robots) > 1:
        node.fail("more than one <robot> (this reader takes one)")
    robot = _Node(node.file, "robot", robots[0].element)
    robot = _Node(node.file, f"robot {robot.child('name').text()!r}", robot.element)
    robot.only_children(_ROBOT_ELEMENTS)
    move_base, torso = robot.optional_child("movebase"), robot.optional_child("torso")
    return SuggestedRobot(
        name=robot.child("name").text(),
        urdf=robot.child("urdf").text(),
        base=robot.child("basepose").pose(),
        move_base=move_base.boolean() if move_base is not None else None,
        torso=torso.number() if torso is not None else None,
        left_arm=_joint_values(robot.optional_child("left_arm")),
        right_arm=_joint_values(robot.optional_child("right_arm")),
    )


def _joint_values(node: _Node | None) -> tuple[float, ...]:
    return node.numbers() if node is not None else ()


def support_tree(scene: BenchmarkScene) -> dict[str, str | None]:
    """Each object's support, as the attachments say: the object whose ``attachments``
    name it, or None (it rests on nothing the file names).  `load_benchmark_scene` has
    checked that this is a forest."""
    support: dict[str, str | None] = {obj.name: None for obj in scene.objects}
    for obj in scene.objects:
        for child in obj.attachments:
            support[child] = obj.name
    return support


def resting_on(scene: BenchmarkScene, name: str) -> tuple[str, ...]:
    """Everything that rests on `name`, directly or on something that does, in scene
    order: what moves along when `name` moves."""
    support = support_tree(scene)
    found: list[str] = []
    for obj in scene.objects:
        below = support[obj.name]
        while below is not None and below != name:
            below = support[below]
        if below == name:
            found.append(obj.name)
    return tuple(found)


def pose_on_support(scene: BenchmarkScene, name: str) -> Pose | None:
    """The object's pose in its support's frame (None if it rests on nothing named):
    what an ``sssp`` region constrains, and what stays fixed while the support moves."""
    below = support_tree(scene)[name]
    if below is None:
        return None
    return scene.object(below).pose.inverse() * scene.object(name).pose


def world_poses(scene: BenchmarkScene, moved: Mapping[str, Pose] | None = None) -> dict[str, Pose]:
    """Every object's world pose after the objects in `moved` are put at the given world
    poses: what rests on a moved object (directly or not) keeps its pose relative to it.
    With nothing moved these are the file's poses."""
    moved = dict(moved or {})
    unknown = sorted(set(moved) - set(scene.names))
    if unknown:
        raise KeyError(f"{scene.path}: no object {unknown[0]!r}")
    support = support_tree(scene)
    poses: dict[str, Pose] = {}

    def place(name: str) -> Pose:
        if name not in poses:
            below = support[name]
            if name in moved:
                poses[name] = moved[name]
            elif below is None:
                poses[name] = scene.object(name).pose
            else:
                poses[name] = place(below) * pose_on_support(scene, name)
        return poses[name]

    for obj in scene.objects:
        place(obj.name)
    return poses
