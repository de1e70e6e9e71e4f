"""Collision geometry of the arm's links, read from the URDF.

The Panda's collision meshes are OBJ files. PyBullet collides with the convex
hull of each such mesh, so the FCL model uses the same hulls (computed here
with Qhull via scipy) to make both checkers see the same shapes. Each hull's
vertices are expressed in its link's URDF frame, with the URDF collision
origin already applied, so a link's FCL transform is just its link frame.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

from attachments.robot.pose import Pose
from attachments.robot.scene import resolve_urdf_mesh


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


def convex_hull(points: np.ndarray) -> ConvexHullMesh:
    hull = ConvexHull(points)
    used = np.unique(hull.simplices)
    remap = {old: new for new, old in enumerate(used)}
    triangles = np.array([[remap[i] for i in simplex] for simplex in hull.simplices], dtype=int)
    return ConvexHullMesh(vertices=points[used].copy(), triangles=triangles)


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
