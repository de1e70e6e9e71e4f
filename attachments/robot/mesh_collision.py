"""Collision checking for scenes with mesh bodies (imported benchmark scenes).

`CollisionChecker` models movable objects as upright cylinders and static bodies as
boxes.  Here mesh objects keep that cylinder (their bounding cylinder about z) for every
bound the fast path uses, which stays conservative, but the narrow phase tests the exact
shape: an FCL BVH of the triangles for a concave mesh (a Hanoi disc's cavity holds the
peg, a table's legs leave room between them) and the convex polytope for a convex one.
Static mesh bodies are fixed bodies bounded by their world AABB.

One difference from cylinders: a held mesh is not grown and shrunk by SAFETY_BAND (FCL
has no offset of a triangle mesh); the fast path tests it grown by HELD_MESH_MARGIN
(`grown`), a margin for the replay's decomposed shapes, so it is more cautious than the
reference, which tests the exact mesh.  Best effort: the held object's sphere cover is its
bounding cylinder's, which the grown mesh may leave by up to the margin at the rims;
there a pair is not tested, and the exact mesh, inside the cover, is clear anyway.
"""

from __future__ import annotations

import fcl
import numpy as np

from attachments.robot.collision import ArmCollisionContext, CollisionChecker, FixedBody, fcl_transform
from attachments.robot.meshes import TriangleMesh, fcl_convex_hull, fcl_mesh, is_nearly_convex, scene_mesh
from attachments.robot.pose import Pose
from attachments.robot.state import GeometricState
from attachments.robot.world import RobotWorld


def fcl_shape(mesh: TriangleMesh, offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> fcl.CollisionGeometry:
    """The exact shape moved by `offset`: the convex polytope if the mesh is nearly
    convex, else the BVH of its triangles."""
    vertices = mesh.vertices + np.array(offset)
    vertices.setflags(write=False)
    moved = TriangleMesh(vertices, mesh.triangles, mesh.source)
    return fcl_convex_hull(moved) if is_nearly_convex(mesh) else fcl_mesh(moved)


# Metres a held mesh grows in the fast path: the replay decomposes movable meshes into
# convex parts that stand out of the surface by up to about a millimetre, and its judge
# counts 1 mm of interpenetration as a collision, so a carried disc that grazes another in
# the exact geometry may collide there.  Less than RESTING_CLEARANCE: a disc just lifted
# off its support must stay clear of it.
HELD_MESH_MARGIN = 0.0015


def grown(mesh: TriangleMesh, margin: float) -> TriangleMesh:
    """The mesh with every vertex moved `margin` out along its normal (the area-weighted
    mean of its triangles' normals): about the surface offset by `margin` (by 0.7 margin
    at a right-angled edge)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    normals = np.zeros_like(mesh.vertices)
    face = np.cross(b - a, c - a)
    for k in range(3):
        np.add.at(normals, mesh.triangles[:, k], face)
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    vertices = mesh.vertices + margin * normals / np.where(lengths > 0.0, lengths, 1.0)
    vertices.setflags(write=False)
    return TriangleMesh(vertices, mesh.triangles, mesh.source)


class MeshCollisionChecker(CollisionChecker):
    """A `CollisionChecker` whose mesh objects and static meshes have their exact shapes."""

    def __init__(self, world: RobotWorld) -> None:
        super().__init__(world)
        scene = world.scene
        self.mesh_objects = frozenset(obj.name for obj in scene.objects if obj.mesh_path is not None)
        self.held_geometries: dict[str, fcl.CollisionGeometry] = {}
        for obj in scene.objects:
            if obj.mesh_path is not None:  # in the frame of the bounding cylinder's centre
                mesh, centre = scene_mesh(obj.mesh_path), (0.0, 0.0, -obj.height / 2.0)
                self.object_geometries[obj.name] = fcl_shape(mesh, centre)
                self.held_geometries[obj.name] = fcl_shape(grown(mesh, HELD_MESH_MARGIN), centre)
        self.static_bodies = self.static_bodies + tuple(
            _static_mesh_body(spec.name, scene_mesh(spec.mesh_path), spec.pose) for spec in scene.fixed_meshes
        )

    def new_context(self, state: GeometricState, hand: str) -> ArmCollisionContext:
        return MeshArmCollisionContext(self, state, hand)


class MeshArmCollisionContext(ArmCollisionContext):
    """A context whose held mesh object is tested grown by HELD_MESH_MARGIN."""

    def _build_fast_path(self) -> None:
        super()._build_fast_path()
        if self.held is not None and self.held[0] in self.checker.mesh_objects:
            geometry = self.checker.held_geometries[self.held[0]]
            self._moving.geometries[-1] = (geometry, geometry)


def _static_mesh_body(name: str, mesh: TriangleMesh, pose: Pose) -> FixedBody:
    points = mesh.vertices @ pose.rotation_matrix().T + np.array(pose.position)
    low, high = points.min(axis=0), points.max(axis=0)
    obj = fcl.CollisionObject(fcl_shape(mesh), fcl_transform(pose))
    return FixedBody(name, obj, (), box=((low + high) / 2.0, (high - low) / 2.0))
