"""Triangle meshes read from Wavefront OBJ files, and the collision shapes made from them.

The benchmark scenes (`scene_xml`) give every object as an OBJ mesh, and many are not
convex: a Hanoi disc has a cavity underneath for the peg, a table is a top on four legs,
the clutter arena is four walls.  The convex hull of such a mesh would fill the cavity
or the space between the legs, and a planner using it would find no room where the
benchmark means there to be some.  So this module keeps the exact triangles and says
which shape to use where:

* python-fcl: `fcl_mesh` is the exact surface (a BVH of the triangles), `fcl_convex_hull`
  the hull, exact for convex parts and much faster.  FCL tests surfaces: a BVH model
  collides with what crosses its triangles, not with a body wholly inside it.
* PyBullet: `pybullet_static_shape` (a concave triangle mesh for bodies that never move,
  PyBullet's GEOM_FORCE_CONCAVE_TRIMESH) and `pybullet_movable_shape` (a movable body
  must be convex or a compound of convex parts: the hull if the mesh is nearly convex,
  else V-HACD's convex decomposition, kept on disk because it takes seconds).

OBJ reading: ``v`` lines (x y z, optionally w or r g b after them) and ``f`` lines with
``v``, ``v/vt``, ``v/vt/vn`` or ``v//vn`` entries, 1-based or negative (counted back
from the last vertex read); a polygon is cut into a fan of triangles.  Material, texture,
normal, group and smoothing lines are ignored; anything else (free-form curves, say) is an
error, as is a malformed line: a `SceneError` ``<file>:<line>: <reason>``.
"""

from __future__ import annotations

import functools
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import fcl
import numpy as np

from attachments.robot.link_geometry import ConvexHullMesh, convex_hull, writable_cache_folder
from attachments.robot.pose import Vector3
from attachments.robot.quiet import c_output_captured, pybullet
from attachments.robot.scene import SceneError

# A mesh is "nearly convex" when it fills at least this share of its convex hull.
NEARLY_CONVEX = 0.98

# OBJ statements that say nothing about the shape (materials, texture and normal data,
# names, groups, smoothing).
_IGNORED_STATEMENTS = frozenset({"mtllib", "usemtl", "vt", "vn", "vp", "o", "g", "s"})

# V-HACD settings: 100 000 voxels decompose a Hanoi disc into about a dozen parts that
# leave its cavity open in two seconds; PyBullet's default, a million, takes nine.
VHACD_OPTIONS = {"resolution": 100_000}


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """Vertices (N x 3, float64) and triangles (M x 3 vertex indices, int64), both
    read-only; `source` names the file for messages.  Compared by identity."""

    vertices: np.ndarray
    triangles: np.ndarray
    source: str = ""

    @property
    def bounds(self) -> tuple[Vector3, Vector3]:
        """The axis-aligned bounding box: lowest and highest corner."""
        low, high = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return (float(low[0]), float(low[1]), float(low[2])), (float(high[0]), float(high[1]), float(high[2]))

    @functools.cached_property
    def volume(self) -> float:
        """The enclosed volume (divergence theorem).  Meaningful for a closed surface
        whose triangles all wind the same way, as exported meshes do."""
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)

    @functools.cached_property
    def hull(self) -> ConvexHullMesh:
        """The convex hull of the vertices (Qhull, cached on disk like the arm's hulls)."""
        from scipy.spatial import QhullError

        try:
            return convex_hull(self.vertices)
        except QhullError:
            raise SceneError(f"{self.source}: the mesh is flat or degenerate: it has no convex hull") from None


def read_obj(path: str | Path) -> TriangleMesh:
    """Read an OBJ file (module docstring); a malformed one is a `SceneError` naming the
    file, the line and the reason."""
    shown = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise SceneError(f"{shown}: file not found") from None
    except OSError as error:
        raise SceneError(f"{shown}: cannot read: {error.strerror}") from None
    vertices: list[tuple[float, float, float]] = []
    triangles: list[tuple[int, int, int]] = []
    lines: list[int] = []  # the line of each triangle, for a face that names a vertex the file lacks
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split("#", 1)[0].split()
        if not words or words[0] in _IGNORED_STATEMENTS:
            continue
        where = f"{shown}:{number}"
        if words[0] == "v":
            vertices.append(_vertex(where, words[1:]))
        elif words[0] == "f":
            corners = [_corner(where, word, len(vertices)) for word in words[1:]]
            if len(corners) < 3:
                raise SceneError(f"{where}: a face needs at least 3 vertices, got {len(corners)}")
            triangles.extend((corners[0], corners[k], corners[k + 1]) for k in range(1, len(corners) - 1))
            lines.extend([number] * (len(corners) - 2))
        else:
            raise SceneError(f"{where}: unsupported OBJ statement {words[0]!r} (only v and f make a mesh)")
    return _checked_mesh(shown, vertices, triangles, lines)


@functools.lru_cache(maxsize=64)
def scene_mesh(path: Path) -> TriangleMesh:
    """An OBJ of a scene, read once per process (the planner and the replay share it)."""
    return read_obj(path)


# How far a solid of revolution's vertices may stray from their height's circle, and
# how deep its facets may cut into it (the sagitta of its widest gap between vertices):
# the RA-L Hanoi discs are 12-gons, whose sides lie up to 2.7 mm inside their circle.
REVOLUTION_TOLERANCE = 0.003


def is_solid_of_revolution(mesh: TriangleMesh, tolerance: float = REVOLUTION_TOLERANCE) -> bool:
    """Whether turning the mesh about its frame's z axis leaves it where it was, to within
    `tolerance`: at every height its vertices lie on circles about the axis (or on the
    axis; a disc's cavity for its peg is a second circle), each ring's vertices spaced
    finely enough that the facets between them stay within `tolerance` of it.

    A Hanoi disc is such a solid, so its heading about its peg changes nothing, and states
    that differ only in it are the same state to the search (`RobotState.search_key`).
    Only the vertices are looked at, which is enough for the prisms and lathe shapes that
    scenes use: faces joining vertices of different circles would be a strange mesh.
    """
    vertices = np.asarray(mesh.vertices, dtype=float)
    if len(vertices) == 0:
        return False
    radii = np.hypot(vertices[:, 0], vertices[:, 1])
    angles = np.arctan2(vertices[:, 1], vertices[:, 0])
    levels = np.round(vertices[:, 2] / tolerance).astype(np.int64)
    for level in np.unique(levels):
        at = np.flatnonzero(levels == level)
        at = at[radii[at] > tolerance]  # vertices on the axis turn onto themselves
        if len(at) == 0:
            continue
        at = at[np.argsort(radii[at])]
        # Rings: runs of radii with no step larger than the tolerance between neighbours.
        starts = np.flatnonzero(np.diff(radii[at]) > tolerance) + 1
        for ring in np.split(at, starts):
            radius = radii[ring]
            if radius.max() - radius.min() > tolerance:
                return False
            turned = np.sort(angles[ring])
            gaps = np.diff(np.concatenate([turned, turned[:1] + 2 * np.pi]))
            if radius.max() * (1 - np.cos(gaps.max() / 2)) > tolerance:
                return False
    return True


def _vertex(where: str, fields: list[str]) -> tuple[float, float, float]:
    if len(fields) not in (3, 4, 6):
        raise SceneError(f"{where}: a vertex needs x y z (then optionally w, or r g b), got {len(fields)} numbers")
    try:
        x, y, z = (float(field) for field in fields[:3])
    except ValueError:
        raise SceneError(f"{where}: a vertex needs numbers, got {' '.join(fields)!r}") from None
    if not all(np.isfinite((x, y, z))):
        raise SceneError(f"{where}: vertex coordinates must be finite, got {' '.join(fields[:3])!r}")
    return (x, y, z)


def _corner(where: str, word: str, defined: int) -> int:
    """The 0-based vertex index of a face entry ``v``, ``v/vt``, ``v/vt/vn`` or ``v//vn``;
    a negative index counts back from the `defined` vertices read so far."""
    try:
        index = int(word.split("/", 1)[0])
    except ValueError:
        raise SceneError(f"{where}: bad face vertex {word!r} (expected v, v/vt, v/vt/vn or v//vn)") from None
    if index == 0:
        raise SceneError(f"{where}: face vertex index 0 (OBJ counts from 1)")
    if index < 0:
        if -index > defined:
            raise SceneError(f"{where}: face vertex {index} reaches before the first vertex ({defined} read so far)")
        return defined + index
    return index - 1


def _checked_mesh(shown: str, vertices: list[tuple[float, float, float]], triangles: list[tuple[int, int, int]],
                  lines: list[int]) -> TriangleMesh:
    """The mesh, once every face is known to name vertices the file has (an OBJ face may
    name a vertex defined after it, so this waits for the end of the file)."""
    if not triangles:
        raise SceneError(f"{shown}: no faces (a mesh needs f lines)")
    faces = np.array(triangles, dtype=np.int64)
    beyond = np.flatnonzero(faces.max(axis=1) >= len(vertices))
    if len(beyond):
        first = int(beyond[0])
        raise SceneError(f"{shown}:{lines[first]}: a face names vertex {int(faces[first].max()) + 1}, "
                         f"but the file has {len(vertices)}")
    points = np.array(vertices, dtype=np.float64)
    points.setflags(write=False)
    faces.setflags(write=False)
    return TriangleMesh(vertices=points, triangles=faces, source=shown)


def convexity(mesh: TriangleMesh) -> float:
    """The share of its convex hull the mesh fills: 1 for a convex mesh, 0.37 for the
    smallest Hanoi disc, 0.02 for the clutter arena's walls."""
    return mesh.volume / _hull_volume(mesh.hull)


def is_nearly_convex(mesh: TriangleMesh, share: float = NEARLY_CONVEX) -> bool:
    """Whether the hull may stand for the mesh: the mesh fills at least `share` of it."""
    return convexity(mesh) >= share


def _hull_volume(hull: ConvexHullMesh) -> float:
    """Volume of a convex hull as tetrahedra from an interior point to every face (the
    hull's triangles need not wind consistently)."""
    a, b, c = (hull.vertices[hull.triangles[:, k]] - hull.interior_point for k in range(3))
    return float(np.abs(np.einsum("ij,ij->i", a, np.cross(b, c))).sum()) / 6.0


# --- python-fcl --------------------------------------------------------------------------------

def fcl_mesh(mesh: TriangleMesh) -> fcl.BVHModel:
    """The exact triangle surface as an FCL BVH model."""
    model = fcl.BVHModel()
    model.beginModel(len(mesh.triangles), len(mesh.vertices))
    model.addSubModel(mesh.vertices, mesh.triangles)
    model.endModel()
    return model


def fcl_convex_hull(mesh: TriangleMesh) -> fcl.Convex:
    """The mesh's convex hull as an FCL convex polytope."""
    hull = mesh.hull
    faces = np.hstack([np.full((len(hull.triangles), 1), 3), hull.triangles]).ravel()
    return fcl.Convex(hull.vertices, len(hull.triangles), faces)


# --- PyBullet ----------------------------------------------------------------------------------

# What kind of PyBullet shape each function below makes (the replay's contact judge measures
# each kind's collision margin, `sim_world.shape_margins`): a convex hull of given vertices,
# a concave triangle mesh, or a compound of convex parts read from an OBJ file.
PYBULLET_HULL, PYBULLET_TRIMESH, PYBULLET_COMPOUND = "hull", "trimesh", "compound"


def pybullet_static_kind(mesh: TriangleMesh) -> str:
    """The kind of shape `pybullet_static_shape` makes of `mesh`."""
    return PYBULLET_HULL if is_nearly_convex(mesh) else PYBULLET_TRIMESH


def pybullet_movable_kind(mesh: TriangleMesh) -> str:
    """The kind of shape `pybullet_movable_shape` makes of `mesh`."""
    return PYBULLET_HULL if is_nearly_convex(mesh) else PYBULLET_COMPOUND


def pybullet_static_shape(mesh: TriangleMesh, client: int) -> int:
    """A collision shape for a body that never moves (mass 0): the exact triangles, or
    the hull when that is the same thing and cheaper."""
    if pybullet_static_kind(mesh) == PYBULLET_HULL:
        return _create_shape(mesh, client, vertices=mesh.vertices.tolist())
    return _create_shape(mesh, client, vertices=mesh.vertices.tolist(), indices=mesh.triangles.ravel().tolist(),
                         flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH)


def pybullet_movable_shape(mesh: TriangleMesh, client: int, options: dict[str, int] | None = None) -> int:
    """A collision shape for a body that moves: PyBullet collides moving bodies only as
    convex shapes, so the hull when the mesh is nearly convex, else a compound of the
    convex parts of its V-HACD decomposition (`options`: V-HACD settings, default
    VHACD_OPTIONS)."""
    if pybullet_movable_kind(mesh) == PYBULLET_HULL:
        return _create_shape(mesh, client, vertices=mesh.vertices.tolist())
    return _create_shape(mesh, client, fileName=str(convex_decomposition(mesh, options)))


def _create_shape(mesh: TriangleMesh, client: int, **options: object) -> int:
    failure = "it returned no shape"
    with c_output_captured() as captured:
        try:
            shape = pybullet.createCollisionShape(pybullet.GEOM_MESH, physicsClientId=client, **options)
        except pybullet.error as error:
            shape, failure = -1, str(error)
    if shape < 0:
        raise SceneError(f"{mesh.source}: PyBullet cannot make a collision shape: "
                         f"{' '.join(captured.text.split())[:300] or failure}")
    return shape


def convex_decomposition(mesh: TriangleMesh, options: dict[str, int] | None = None) -> Path:
    """An OBJ file of convex parts whose union approximates the mesh (V-HACD via
    ``pybullet.vhacd``), one ``o`` group per part, as PyBullet reads a compound.

    It takes seconds and always gives the same parts for the same triangles and
    settings, so it is kept in the cache folder (TAMP_CACHE_DIR, as for the arm's
    hulls) under a digest of both.  V-HACD prints its progress from C; that is kept
    off the terminal.
    """
    options = VHACD_OPTIONS if options is None else options
    folder = _decomposition_folder()
    digest = hashlib.sha256(repr((mesh.vertices.shape, mesh.triangles.shape, sorted(options.items())))
                            .encode() + mesh.vertices.tobytes() + mesh.triangles.tobytes()).hexdigest()[:32]
    target = folder / f"{digest}.obj"
    if target.is_file():
        return target
    partial = f"{digest}.{os.getpid()}"  # this process's files until the result is in place
    source, output, log = (folder / f"{partial}.{ending}" for ending in ("in.obj", "out.obj", "log"))
    write_obj(mesh, source)
    with c_output_captured():
        pybullet.vhacd(str(source), str(output), str(log), **options)
    source.unlink(missing_ok=True)
    log.unlink(missing_ok=True)
    if not output.is_file() or output.stat().st_size == 0:
        raise SceneError(f"{mesh.source}: V-HACD could not decompose the mesh")
    os.replace(output, target)
    return target


def write_obj(mesh: TriangleMesh, path: Path) -> None:
    """The mesh as a plain OBJ file (v and f lines, full float precision)."""
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in mesh.vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.triangles.tolist()]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _decomposition_folder() -> Path:
    """Where decompositions are kept: ``vhacd`` in the cache folder (`writable_cache_folder`)."""
    return writable_cache_folder("vhacd", "convex decompositions")
