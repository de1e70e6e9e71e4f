"""Collision checking for scenes with mesh bodies (imported benchmark scenes).

`CollisionChecker` models movable objects as upright cylinders and static bodies as
boxes.  Here mesh objects keep that cylinder (their bounding cylinder about z) for every
bound the fast path uses, which stays conservative, but the narrow phase tests the exact
shape: an FCL BVH of the triangles for a concave mesh (a Hanoi disc's cavity holds the
peg, a table's legs leave room between them) and the convex polytope for a convex one.
Static mesh bodies are fixed bodies bounded by their world AABB.

One difference from cylinders: a held mesh is not grown and shrunk by SAFETY_BAND (FCL
has no offset of a triangle mesh), so a held mesh within the band of contact is decided
by the fast path as it sees it, where a held cylinder would be left to the reference.
"""

from __future__ import annotations

import fcl
import numpy as np

from attachments.robot.collision import ArmCollisionContext, CollisionChecker, FixedBody, _fcl_transform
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


class MeshCollisionChecker(CollisionChecker):
    """A `CollisionChecker` whose mesh objects and static meshes have their exact shapes."""

    def __init__(self, world: RobotWorld) -> None:
        super().__init__(world)
        scene = world.scene
        self.mesh_objects = frozenset(obj.name for obj in scene.objects if obj.mesh_path is not None)
        for obj in scene.objects:
            if obj.mesh_path is not None:  # in the frame of the bounding cylinder's centre
                self.object_geometries[obj.name] = fcl_shape(scene_mesh(obj.mesh_path), (0.0, 0.0, -obj.height / 2.0))
        self.static_bodies = self.static_bodies + tuple(
            _static_mesh_body(spec.name, scene_mesh(spec.mesh_path), spec.pose) for spec in scene.fixed_meshes
        )

    def new_context(self, state: GeometricState, hand: str) -> ArmCollisionContext:
        return MeshArmCollisionContext(self, state, hand)


class MeshArmCollisionContext(ArmCollisionContext):
    """A context whose held mesh object is tested with its exact shape."""

    def _build_fast_path(self) -> None:
        super()._build_fast_path()
        if self.held is not None and self.held[0] in self.checker.mesh_objects:
            geometry = self.checker.object_geometries[self.held[0]]
            self._moving.geometries[-1] = (geometry, geometry)


def _static_mesh_body(name: str, mesh: TriangleMesh, pose: Pose) -> FixedBody:
    points = mesh.vertices @ pose.rotation_matrix().T + np.array(pose.position)
    low, high = points.min(axis=0), points.max(axis=0)
    obj = fcl.CollisionObject(fcl_shape(mesh), _fcl_transform(pose))
    return FixedBody(name, obj, (), box=((low + high) / 2.0, (high - low) / 2.0))
