"""Collision geometry of the arm's links, read from the URDF.

The Panda's collision meshes are OBJ files. PyBullet collides with the convex
hull of each such mesh, so the FCL model uses the same hulls (computed here
with Qhull via scipy) to make both checkers see the same shapes. Each hull's
vertices are expressed in its link's URDF frame, with the URDF collision
origin already applied, so a link's FCL transform is just its link frame.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from attachments.robot.pose import Pose
from attachments.robot.scene import SceneError, resolve_urdf_mesh


@dataclass(frozen=True)
class ConvexHullMesh:
    """A convex polytope: vertices (n x 3) and triangles (m x 3 indices)."""

    vertices: np.ndarray
    triangles: np.ndarray

    @functools.cached_property
    def bounding_radius(self) -> float:
        """Radius of a sphere about the link origin that holds the hull."""
        return float(np.max(np.linalg.norm(self.vertices, axis=1)))

    @functools.cached_property
    def bounding_sphere(self) -> tuple[tuple[float, float, float], float]:
        """A tight sphere (centre in the link frame, radius) around the hull,
        centred on its bounding box: a cheap first test between links."""
        centre = (self.vertices.min(axis=0) + self.vertices.max(axis=0)) / 2.0
        radius = float(np.max(np.linalg.norm(self.vertices - centre, axis=1)))
        return (float(centre[0]), float(centre[1]), float(centre[2])), radius

    @functools.cached_property
    def interior_point(self) -> np.ndarray:
        """The mean of the vertices: strictly inside a full-dimensional hull."""
        return self.vertices.mean(axis=0)

    @functools.cached_property
    def face_distance(self) -> float:
        """Smallest distance from `interior_point` to the plane of a face."""
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        normals = np.cross(b - a, c - a)
        lengths = np.linalg.norm(normals, axis=1)
        keep = lengths > 0.0
        offsets = np.abs(np.einsum("ij,ij->i", normals[keep], a[keep] - self.interior_point)) / lengths[keep]
        return float(offsets.min())

    def offset(self, distance: float) -> ConvexHullMesh:
        """The hull scaled about `interior_point` so that every face plane
        moves by at least |distance|: outward for a positive distance (the
        result holds every point within that distance of the hull), inward
        for a negative one (the result lies inside the hull by at least that
        much). A collision test with the grown hull that finds nothing proves
        a clearance; one with the shrunk hull that finds contact proves a
        penetration."""
        factor = 1.0 + distance / self.face_distance
        if not 0.5 <= factor <= 2.0:
            raise ValueError(f"offset {distance} is too large for a hull {self.face_distance:.4f} m thick")
        centre = self.interior_point
        return ConvexHullMesh(vertices=centre + (self.vertices - centre) * factor, triangles=self.triangles)


    def sphere_cover(self, pieces: int) -> tuple[tuple[np.ndarray, float], ...]:
        """Spheres (centre, radius) whose union holds the whole solid hull.

        The hull is cut into `pieces` slabs across its longest principal
        axis; each slab's part is the convex hull of the vertices inside it
        and of the points where hull edges cross its two planes, so a sphere
        around those points holds that part. For a long link a few such
        spheres hug the shape far better than one, which keeps bounding
        tests from passing pairs that are plainly apart.
        """
        centred = self.vertices - self.vertices.mean(axis=0)
        axis = np.linalg.svd(centred, full_matrices=False)[2][0]
        heights = self.vertices @ axis
        cuts = np.linspace(heights.min(), heights.max(), pieces + 1)
        ends = np.sort(np.vstack([self.triangles[:, [0, 1]], self.triangles[:, [1, 2]], self.triangles[:, [0, 2]]]), axis=1)
        codes = np.unique(ends[:, 0] * len(self.vertices) + ends[:, 1])
        edges = np.stack([codes // len(self.vertices), codes % len(self.vertices)], axis=1)
        start, end = self.vertices[edges[:, 0]], self.vertices[edges[:, 1]]
        h0, h1 = heights[edges[:, 0]], heights[edges[:, 1]]
        spheres = []
        for k in range(pieces):
            low, high = cuts[k], cuts[k + 1]
            points = [self.vertices[(heights >= low) & (heights <= high)]]
            for plane in (low, high):
                crossing = (h0 - plane) * (h1 - plane) < 0.0
                t = (plane - h0[crossing]) / (h1[crossing] - h0[crossing])
                points.append(start[crossing] + t[:, None] * (end[crossing] - start[crossing]))
            piece = np.vstack(points)
            centre = (piece.min(axis=0) + piece.max(axis=0)) / 2.0
            spheres.append((centre, float(np.max(np.linalg.norm(piece - centre, axis=1)))))
        return tuple(spheres)


@dataclass(frozen=True)
class LinkCollisionGeometry:
    link_name: str
    hulls: tuple[ConvexHullMesh, ...]


def read_obj_vertices(path: Path) -> np.ndarray:
    """The `v x y z` lines of a Wavefront OBJ file (faces are not needed:
    the hull is recomputed from the points)."""
    points = []
    with path.open(encoding="utf-8", errors="replace") as stream:
        for line in stream:
            if line.startswith("v "):
                fields = line.split()
                points.append((float(fields[1]), float(fields[2]), float(fields[3])))
    if len(points) < 4:
        raise ValueError(f"{path}: an OBJ collision mesh needs at least 4 vertices, found {len(points)}")
    return np.array(points)


CACHE_VARIABLE = "TAMP_CACHE_DIR"  # where computed hulls are kept (default: the user's cache folder)


def convex_hull(points: np.ndarray) -> ConvexHullMesh:
    """The convex hull of the points (Qhull via scipy), kept on disk by the points' digest.

    Importing scipy.spatial and running Qhull costs about half a second at every start;
    Qhull's answer for the same points is always the same, so it is computed once per mesh
    and machine.  An unusable cache folder only means computing it again.
    """
    points = np.ascontiguousarray(points, dtype=float)
    cached = _hull_cache_file(points)
    if cached is not None:
        try:
            with np.load(cached) as stored:
                return ConvexHullMesh(vertices=stored["vertices"], triangles=stored["triangles"])
        except (OSError, ValueError, KeyError):
            pass
    from scipy.spatial import ConvexHull  # only when the hull is not known yet

    hull = ConvexHull(points)
    used = np.unique(hull.simplices)
    remap = {old: new for new, old in enumerate(used)}
    triangles = np.array([[remap[i] for i in simplex] for simplex in hull.simplices], dtype=int)
    mesh = ConvexHullMesh(vertices=points[used].copy(), triangles=triangles)
    if cached is not None:
        try:
            cached.parent.mkdir(parents=True, exist_ok=True)
            partial = cached.with_suffix(f".{os.getpid()}.tmp.npz")
            np.savez(partial, vertices=mesh.vertices, triangles=mesh.triangles)
            os.replace(partial, cached)
        except OSError:
            pass
    return mesh


def writable_cache_folder(name: str, what: str) -> Path:
    """``name`` in the cache folder of the arm's hulls ($TAMP_CACHE_DIR, else
    $XDG_CACHE_HOME, else ~/.cache/tamp-planner); if that cannot be written, a folder in the
    system's temporary folder, so that an unusable cache costs time, not the run.  `what`
    names the contents for the error when neither can be written."""
    root = os.environ.get(CACHE_VARIABLE) or os.environ.get("XDG_CACHE_HOME")
    cache = Path(root) if root else Path.home() / ".cache" / "tamp-planner"
    for folder in (cache / name, Path(tempfile.gettempdir()) / f"tamp-planner-{name}-{os.getuid()}"):
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(folder, os.W_OK):
            return folder
    raise SceneError(f"no writable folder for {what} (set {CACHE_VARIABLE})")


def _hull_cache_file(points: np.ndarray) -> Path | None:
    root = os.environ.get(CACHE_VARIABLE) or os.environ.get("XDG_CACHE_HOME")
    folder = Path(root) if root else Path.home() / ".cache"
    if not root:
        folder = folder / "tamp-planner"
    digest = hashlib.sha256(repr(points.shape).encode() + points.tobytes()).hexdigest()[:32]
    return folder / "hulls" / f"{digest}.npz"


def _origin(element: ElementTree.Element | None) -> Pose:
    if element is None:
        return Pose()
    xyz = tuple(float(v) for v in element.get("xyz", "0 0 0").split())
    rpy = tuple(float(v) for v in element.get("rpy", "0 0 0").split())
    return Pose.from_xyz_rpy(xyz, rpy)


@functools.lru_cache(maxsize=8)
def link_collision_geometry(urdf_path: Path) -> dict[str, LinkCollisionGeometry]:
    """Convex collision hulls for each link of a URDF that has mesh
    collision elements (memoised: the files do not change while we run)."""
    root = ElementTree.parse(urdf_path).getroot()
    geometry: dict[str, LinkCollisionGeometry] = {}
    for link in root.iter("link"):
        hulls = []
        for collision in link.iter("collision"):
            mesh = collision.find("geometry/mesh")
            if mesh is None:
                continue
            scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
            points = read_obj_vertices(resolve_urdf_mesh(urdf_path, mesh.get("filename", ""))) * scale
            origin = _origin(collision.find("origin"))
            in_link = points @ origin.rotation_matrix().T + np.array(origin.position)
            hulls.append(convex_hull(in_link))
        if hulls:
            geometry[link.get("name", "")] = LinkCollisionGeometry(link.get("name", ""), tuple(hulls))
    return geometry
