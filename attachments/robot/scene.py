"""Scene files: the robot, the static world, the movable objects, the regions
and the grasp sets, read from TOML into frozen dataclasses.

A scene is the part of a planning problem that never changes during search:
the shapes and where the fixed things are. Where the movable objects are at
any moment belongs to the geometric state (`state.py`); the scene only gives
their initial poses. Errors name the file and the entry so that a person
editing a scene by hand can find the mistake (`SceneError`).

Format (all lengths in metres, angles in radians; see scenes/demo1.toml)::

    name = "demo1"

    [robot]
    urdf = "franka_panda/panda.urdf"   # absolute, relative to the scene
                                       # file, or inside pybullet_data
    tcp_link = "panda_grasptarget"     # link whose frame is the TCP
    finger_open = 0.04                 # finger joint value when open

    [robot.arms.left]                  # one table per arm, named by hand
    base_position = [0.0, 0.3, 0.75]
    base_rpy = [0.0, 0.0, 0.0]
    home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]

    [tables.table]                     # boxes objects may stand on
    center = [0.6, 0.0, 0.35]
    size = [0.8, 1.5, 0.7]

    [obstacles.torso]                  # other static boxes (same fields)

    [objects.cup1]
    kind = "cup"                       # selects the grasp set
    radius = 0.035
    height = 0.10
    position = [0.62, -0.05]           # x, y of the base centre
    yaw = 0.0                          # optional
    on = "table"                       # table/obstacle whose top it is on

    [regions.red-left]                 # axis-aligned rectangle on a surface
    x = [0.35, 0.60]
    y = [0.40, 0.65]
    z = 0.70                           # height of the supporting surface

    [grasps.cup.top]                   # grasp "top" for objects of kind cup
    tcp_offset = [0.0, 0.0, 0.075]     # TCP in the object frame (base centre)
    approach_distance = 0.10           # approach pose this far above
    finger_width = 0.07                # gap between the fingers when closed

Every number must be finite (TOML allows ``nan`` and ``inf``; PyBullet crashes on them) and
in a sane range: coordinates, offsets and heights within +-COORDINATE_LIMIT metres, sizes,
radii and distances positive and at most SIZE_LIMIT metres, angles and joint values
within +-ANGLE_LIMIT radians. Names (the keys of the tables above) are plain names:
letters, digits, '-' and '_' (a quoted TOML key such as ``[tables."side.table"]`` is
refused, not cut at the dot).
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NoReturn

import pybullet_data

from attachments.robot.pose import Pose, Quaternion, UprightPose, Vector3

ARM_DOF = 7

# Sane ranges of the numbers in a scene (see the module docstring).
COORDINATE_LIMIT = 100.0  # metres
SIZE_LIMIT = 100.0  # metres
ANGLE_LIMIT = 2.0 * math.pi  # radians
FINGER_LIMIT = 0.5  # metres of finger travel
_PLAIN_NAME = re.compile(r"[A-Za-z0-9_-]+")
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")

# Objects rest this far above their support. A held object that touched the
# table at lift-off would count as colliding with it; 2 mm of air avoids that
# without a special case in the collision checker.
RESTING_CLEARANCE = 0.002


class SceneError(ValueError):
    """A scene file cannot be used; the message names the file and entry."""


@dataclass(frozen=True)
class ArmSpec:
    """One arm: which hand it is, where its base is, its home configuration."""

    hand: str
    base: Pose
    home: tuple[float, ...]


@dataclass(frozen=True)
class RobotSpec:
    urdf_path: Path
    tcp_link: str
    finger_open: float
    arms: tuple[ArmSpec, ...]
    # Metres each fingertip sits beyond its joint's zero (`wide_hand`): a finger joint
    # value q leaves a gap of 2 * (q + finger_offset).
    finger_offset: float = 0.0

    @property
    def hands(self) -> tuple[str, ...]:
        return tuple(arm.hand for arm in self.arms)

    def arm(self, hand: str) -> ArmSpec:
        for arm in self.arms:
            if arm.hand == hand:
                return arm
        raise KeyError(f"no arm for hand {hand!r}; hands are {self.hands}")


@dataclass(frozen=True)
class BoxSpec:
    """An axis-aligned static box (a table or an obstacle)."""

    name: str
    center: Vector3
    size: Vector3

    @property
    def top_z(self) -> float:
        return self.center[2] + self.size[2] / 2.0

    @property
    def half_extents(self) -> Vector3:
        return (self.size[0] / 2.0, self.size[1] / 2.0, self.size[2] / 2.0)


@dataclass(frozen=True)
class ObjectSpec:
    """A movable upright cylinder (a cup or a can), or a movable mesh (`mesh_path` set: an
    OBJ in the object's frame, origin on the axis at the bottom); for a mesh `radius` and
    `height` are its bounding cylinder about the z axis, which the cheap bounds use."""

    name: str
    kind: str
    radius: float
    height: float
    initial_pose: UprightPose
    mesh_path: Path | None = None


@dataclass(frozen=True)
class MeshBodySpec:
    """A static body given as an OBJ mesh (in its own frame) at a world pose."""

    name: str
    mesh_path: Path
    pose: Pose


@dataclass(frozen=True)
class SupportSpec:
    """Where objects may rest on a body: the rectangle (or, with equal bounds, the point)
    x_range x y_range at height z in the frame of `owner`, a movable object or a static
    mesh body, so that it moves with a movable owner."""

    owner: str
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    z: float

    @property
    def is_point(self) -> bool:
        return self.x_range[0] == self.x_range[1] and self.y_range[0] == self.y_range[1]

    def holds(self, point: Vector3, tolerance: float, across: float = 1e-6) -> bool:
        """Whether an object whose frame is at `point` (in the owner's frame) rests on the
        region: within `across` of it in x and y, within `tolerance` of its plane."""
        x, y, z = point
        return (self.x_range[0] - across <= x <= self.x_range[1] + across
                and self.y_range[0] - across <= y <= self.y_range[1] + across
                and abs(z - self.z) <= tolerance)


@dataclass(frozen=True)
class StationSpec:
    """One place the robot's base may stand: the arms' bases and homes there, and the
    fixed bodies whose supports it works on from there."""

    name: str
    arms: tuple[ArmSpec, ...]
    serves: tuple[str, ...]

    @property
    def centre(self) -> tuple[float, float]:
        """The middle of the arms' bases: the point the base drives through."""
        xs = [arm.base.position[0] for arm in self.arms]
        ys = [arm.base.position[1] for arm in self.arms]
        return (sum(xs) / len(xs), sum(ys) / len(ys))


@dataclass(frozen=True)
class RegionSpec:
    """An axis-aligned rectangle on a horizontal surface at height z."""

    name: str
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    z: float

    def contains_disc(self, x: float, y: float, radius: float) -> bool:
        """Whether a footprint of this radius centred at (x, y) lies inside."""
        eps = 1e-9
        return (
            self.x_range[0] + radius - eps <= x <= self.x_range[1] - radius + eps
            and self.y_range[0] + radius - eps <= y <= self.y_range[1] - radius + eps
        )


@dataclass(frozen=True)
class GraspSpec:
    """A stored grasp for objects of one kind; its yaw is sampled later.

    `tcp_offset` is the TCP position in the object frame (origin at the base
    centre, z up); the TCP z axis points down, so the hand comes from above, unless
    `tcp_rotation` gives the TCP's orientation in the object frame (at yaw 0).
    """

    name: str
    kind: str
    tcp_offset: Vector3
    approach_distance: float
    finger_width: float
    tcp_rotation: Quaternion | None = None


@dataclass(frozen=True)
class Scene:
    name: str
    path: Path
    robot: RobotSpec
    tables: tuple[BoxSpec, ...]
    obstacles: tuple[BoxSpec, ...]
    objects: tuple[ObjectSpec, ...]
    regions: tuple[RegionSpec, ...]
    grasps: tuple[GraspSpec, ...]
    # Imported benchmark scenes only (`benchmark_import`): static meshes and the
    # support regions of objects.
    fixed_meshes: tuple[MeshBodySpec, ...] = ()
    supports: tuple[SupportSpec, ...] = ()
    # Where the robot's base may stand (`benchmark_import` rule (ix)): () for a base that
    # never moves; else station 0 is where it starts, and `robot.arms` are station 0's.
    stations: tuple[StationSpec, ...] = ()
    # (fixed object, the fixed object it lies on), from the file's attachments: supports
    # on supports (problem 4's target pads lie on tables).
    fixed_stacking: tuple[tuple[str, str], ...] = ()

    def lies_on(self, upper: str, lower: str) -> bool:
        """Whether fixed object `upper` lies on `lower`, directly or on something that does."""
        below = dict(self.fixed_stacking)
        current = below.get(upper)
        while current is not None:
            if current == lower:
                return True
            current = below.get(current)
        return False

    def at_station(self, index: int) -> Scene:
        """The scene with the arms where station `index` puts them (itself without stations)."""
        if not self.stations:
            return self
        return replace(self, robot=replace(self.robot, arms=self.stations[index].arms))

    @property
    def static_boxes(self) -> tuple[BoxSpec, ...]:
        return self.tables + self.obstacles

    def object(self, name: str) -> ObjectSpec:
        for spec in self.objects:
            if spec.name == name:
                return spec
        raise KeyError(f"{self.path}: no object {name!r}")

    def region(self, name: str) -> RegionSpec:
        for spec in self.regions:
            if spec.name == name:
                return spec
        raise KeyError(f"{self.path}: no region {name!r}")

    def grasp(self, kind: str, name: str) -> GraspSpec:
        for spec in self.grasps:
            if spec.kind == kind and spec.name == name:
                return spec
        raise KeyError(f"{self.path}: no grasp {name!r} for kind {kind!r}")

    def grasps_for(self, kind: str) -> tuple[GraspSpec, ...]:
        return tuple(spec for spec in self.grasps if spec.kind == kind)

    def supports_of(self, owner: str) -> tuple[SupportSpec, ...]:
        return tuple(spec for spec in self.supports if spec.owner == owner)

    def fixed_mesh(self, name: str) -> MeshBodySpec:
        for spec in self.fixed_meshes:
            if spec.name == name:
                return spec
        raise KeyError(f"{self.path}: no fixed mesh {name!r}")


def _toml_key(key: str) -> str:
    """A key as TOML writes it in a table name: bare if it can be, else quoted."""
    return key if _BARE_KEY.fullmatch(key) else '"' + key.replace("\\", "\\\\").replace('"', '\\"') + '"'


class _Entry:
    """A TOML table plus the file and dotted entry name it came from; `key` is its own
    key, whole (a quoted key may hold dots)."""

    def __init__(self, path: str, entry: str, data: Any, key: str = "") -> None:
        self.path = path
        self.entry = entry
        self.key = key
        if not isinstance(data, dict):
            self.fail(f"expected a table, got {type(data).__name__}")
        self.data: dict[str, Any] = data

    def fail(self, problem: str) -> NoReturn:
        raise SceneError(f"{self.path}: {self.entry}: {problem}")

    def child(self, key: str, required: bool = True) -> _Entry | None:
        if key not in self.data:
            if required:
                self.fail(f"missing table '{key}'")
            return None
        shown = _toml_key(key)
        return _Entry(self.path, f"{self.entry}.{shown}" if self.entry else shown, self.data[key], key)

    def children(self, key: str) -> list[_Entry]:
        """The sub-tables of table `key` (none if it is absent)."""
        table = self.child(key, required=False)
        if table is None:
            return []
        return table.children_tables()

    def children_tables(self) -> list[_Entry]:
        return [self.child(name) for name in self.data]

    @property
    def name(self) -> str:
        """The table's key as a name: the whole key, which must be a plain name."""
        if not _PLAIN_NAME.fullmatch(self.key):
            self.fail(f"the name {self.key!r} is not a plain name (use letters, digits, '-' and '_' only)")
        return self.key

    def _raw(self, key: str) -> Any:
        if key not in self.data:
            self.fail(f"missing field '{key}'")
        return self.data[key]

    def number(self, key: str, default: float | None = None, positive: bool = False,
               limit: float = COORDINATE_LIMIT, unit: str = "m") -> float:
        """A finite number within +-limit (within (0, limit] if `positive`)."""
        if default is not None and key not in self.data:
            return default
        value = self._raw(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"field '{key}' must be a number, got {value!r}")
        self._check_range(key, value, positive, limit, unit)
        return float(value)

    def vector(self, key: str, length: int, default: tuple[float, ...] | None = None,
               limit: float = COORDINATE_LIMIT, unit: str = "m") -> tuple[float, ...]:
        """A list of `length` finite numbers, each within +-limit."""
        if default is not None and key not in self.data:
            return default
        value = self._raw(key)
        if (
            not isinstance(value, list)
            or len(value) != length
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            self.fail(f"field '{key}' must be a list of {length} numbers, got {value!r}")
        for item in value:
            self._check_range(key, item, False, limit, unit, whole=value)
        return tuple(float(v) for v in value)

    def sizes(self, key: str, length: int, limit: float = SIZE_LIMIT) -> tuple[float, ...]:
        """A list of `length` positive finite numbers, each at most `limit` metres."""
        value = self.vector(key, length, limit=math.inf)
        for item in value:
            self._check_range(key, item, True, limit, "m", whole=list(value))
        return value

    def _check_range(self, key: str, value: float, positive: bool, limit: float, unit: str,
                     whole: list | None = None) -> None:
        shown = value if whole is None else whole
        if not math.isfinite(value):
            self.fail(f"field '{key}' must be finite, got {shown!r}")
        if positive and not 0.0 < value <= limit:
            self.fail(f"field '{key}' must be positive and at most {limit:g} {unit}, got {shown!r}")
        if not positive and abs(value) > limit:
            self.fail(f"field '{key}' must lie within +-{limit:g} {unit}, got {shown!r}")

    def interval(self, key: str) -> tuple[float, float]:
        low, high = self.vector(key, 2)
        if not low < high:
            self.fail(f"field '{key}' must be [low, high] with low < high, got {[low, high]}")
        return (low, high)

    def string(self, key: str, default: str | None = None) -> str:
        if default is not None and key not in self.data:
            return default
        value = self._raw(key)
        if not isinstance(value, str) or not value:
            self.fail(f"field '{key}' must be a non-empty string, got {value!r}")
        return value


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; raise `SceneError` naming file+entry."""
    shown = str(path)
    file_path = Path(path)
    try:
        text = file_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(f"{shown}: file not found") from None
    except OSError as error:
        raise SceneError(f"{shown}: cannot read: {error.strerror}") from None
    except UnicodeDecodeError:
        raise SceneError(f"{shown}: not a UTF-8 text file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SceneError(f"{shown}: malformed TOML: {error}") from None
    root = _Entry(shown, "", data)
    return _read_scene(root, file_path)


def load_scene_file(path: str | Path) -> Scene:
    """A TOML scene, or by its suffix ``.xml`` an RA-L 2018 benchmark scene translated
    by `benchmark_import`."""
    if Path(path).suffix.lower() == ".xml":
        from attachments.robot.benchmark_import import load_benchmark_as_scene

        return load_benchmark_as_scene(path)
    return load_scene(path)


def _read_scene(root: _Entry, file_path: Path) -> Scene:
    name = root.string("name", default=file_path.stem)
    robot = _read_robot(root.child("robot"), file_path)
    tables = tuple(_read_box(entry) for entry in root.children("tables"))
    obstacles = tuple(_read_box(entry) for entry in root.children("obstacles"))
    if not tables:
        root.fail("missing table 'tables' (at least one table is needed)")
    _check_unique_names(root, [box.name for box in tables + obstacles], "tables/obstacles")
    surfaces = {box.name: box for box in tables + obstacles}
    grasps = tuple(_read_grasp(grasp_entry, kind) for kind, grasp_entry in _grasp_entries(root))
    for (_, grasp_entry), grasp in zip(_grasp_entries(root), grasps):
        if grasp.finger_width > 2 * (robot.finger_open + robot.finger_offset) + 1e-9:
            grasp_entry.fail(
                f"finger_width {grasp.finger_width} is wider than the open hand ({2 * robot.finger_open})"
            )
    objects = tuple(_read_object(entry, surfaces, grasps) for entry in root.children("objects"))
    _check_unique_names(root, [obj.name for obj in objects], "objects")
    regions = tuple(_read_region(entry, surfaces) for entry in root.children("regions"))
    return Scene(
        name=name,
        path=file_path,
        robot=robot,
        tables=tables,
        obstacles=obstacles,
        objects=objects,
        regions=regions,
        grasps=grasps,
    )


def _grasp_entries(root: _Entry) -> list[tuple[str, _Entry]]:
    """The [grasps.<kind>.<name>] tables with their kind, in file order."""
    return [(kind.name, grasp) for kind in root.children("grasps") for grasp in kind.children_tables()]


def _surface_under(
    surfaces: dict[str, BoxSpec], x_range: tuple[float, float], y_range: tuple[float, float], z: float
) -> BoxSpec | None:
    """A table or obstacle whose top is at height z and covers the rectangle."""
    for box in surfaces.values():
        (cx, cy, _), (hx, hy, _) = box.center, box.half_extents
        if (
            abs(box.top_z - z) <= 1e-3
            and cx - hx - 1e-6 <= x_range[0]
            and x_range[1] <= cx + hx + 1e-6
            and cy - hy - 1e-6 <= y_range[0]
            and y_range[1] <= cy + hy + 1e-6
        ):
            return box
    return None


def _check_unique_names(root: _Entry, names: list[str], what: str) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            root.fail(f"name {name!r} is used twice among {what}")
        seen.add(name)


def _read_robot(entry: _Entry, file_path: Path) -> RobotSpec:
    urdf_name = entry.string("urdf")
    urdf_path = _resolve_urdf(entry, urdf_name, file_path)
    _check_urdf_meshes(entry, urdf_path)
    tcp_link = entry.string("tcp_link", default="panda_grasptarget")
    finger_open = entry.number("finger_open", default=0.04, positive=True, limit=FINGER_LIMIT)
    arms = []
    for arm_entry in entry.children("arms"):
        base = Pose.from_xyz_rpy(
            arm_entry.vector("base_position", 3),
            arm_entry.vector("base_rpy", 3, default=(0.0, 0.0, 0.0), limit=ANGLE_LIMIT, unit="rad"),
        )
        home = arm_entry.vector("home", ARM_DOF, limit=ANGLE_LIMIT, unit="rad")
        arms.append(ArmSpec(hand=arm_entry.name, base=base, home=home))
    if not arms:
        entry.fail("missing table 'arms' (at least one arm is needed)")
    return RobotSpec(urdf_path=urdf_path, tcp_link=tcp_link, finger_open=finger_open, arms=tuple(arms))


def _resolve_urdf(entry: _Entry, urdf_name: str, file_path: Path) -> Path:
    candidates = [Path(urdf_name)] if Path(urdf_name).is_absolute() else [
        file_path.parent / urdf_name,
        Path(pybullet_data.getDataPath()) / urdf_name,
    ]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    entry.fail(f"URDF '{urdf_name}' not found (looked in: {', '.join(str(c) for c in candidates)})")


_MESH_FILENAME = re.compile(r'<mesh\s+filename="([^"]+)"')


def _check_urdf_meshes(entry: _Entry, urdf_path: Path) -> None:
    """Every mesh the URDF names must exist, or loading fails much later."""
    text = urdf_path.read_text(encoding="utf-8")
    for filename in _MESH_FILENAME.findall(text):
        mesh_path = resolve_urdf_mesh(urdf_path, filename)
        if not mesh_path.is_file():
            entry.fail(f"URDF {urdf_path.name}: mesh '{filename}' not found at {mesh_path}")


def resolve_urdf_mesh(urdf_path: Path, filename: str) -> Path:
    """Map a URDF mesh filename (plain or package://) to a file path.

    pybullet_data's URDFs use `package://meshes/...` relative to the URDF's
    own folder, which is how PyBullet resolves them too.
    """
    if filename.startswith("package://"):
        filename = filename[len("package://"):]
    mesh_path = Path(filename)
    return mesh_path if mesh_path.is_absolute() else urdf_path.parent / mesh_path


def _read_box(entry: _Entry) -> BoxSpec:
    center = entry.vector("center", 3)
    size = entry.sizes("size", 3)
    return BoxSpec(name=entry.name, center=center, size=size)


def _read_object(entry: _Entry, surfaces: dict[str, BoxSpec], grasps: tuple[GraspSpec, ...]) -> ObjectSpec:
    kind = entry.string("kind")
    radius = entry.number("radius", positive=True, limit=SIZE_LIMIT)
    height = entry.number("height", positive=True, limit=SIZE_LIMIT)
    x, y = entry.vector("position", 2)
    yaw = entry.number("yaw", default=0.0, limit=ANGLE_LIMIT, unit="rad")
    surface_name = entry.string("on")
    if surface_name not in surfaces:
        entry.fail(f"field 'on' names {surface_name!r}, which is no table or obstacle")
    if not any(grasp.kind == kind for grasp in grasps):
        entry.fail(f"no grasp set for kind {kind!r} (add a [grasps.{kind}.<name>] table)")
    surface = surfaces[surface_name]
    if _surface_under({surface.name: surface}, (x - radius, x + radius), (y - radius, y + radius), surface.top_z) is None:
        entry.fail(f"footprint at ({x}, {y}) with radius {radius} is not on top of {surface_name!r}")
    z = surface.top_z + RESTING_CLEARANCE
    return ObjectSpec(
        name=entry.name, kind=kind, radius=radius, height=height, initial_pose=UprightPose(x, y, z, yaw)
    )


def _read_region(entry: _Entry, surfaces: dict[str, BoxSpec]) -> RegionSpec:
    region = RegionSpec(name=entry.name, x_range=entry.interval("x"), y_range=entry.interval("y"), z=entry.number("z"))
    if _surface_under(surfaces, region.x_range, region.y_range, region.z) is None:
        entry.fail(
            f"no table or obstacle top at z = {region.z} covers x = {list(region.x_range)}, y = {list(region.y_range)}"
        )
    return region


def _read_grasp(entry: _Entry, kind: str) -> GraspSpec:
    return GraspSpec(
        name=entry.name,
        kind=kind,
        tcp_offset=entry.vector("tcp_offset", 3),
        approach_distance=entry.number("approach_distance", positive=True, limit=SIZE_LIMIT),
        finger_width=entry.number("finger_width", positive=True, limit=SIZE_LIMIT),
    )
