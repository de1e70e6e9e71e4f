"""A cheap test of where a mesh object is to be set down against the resting meshes, before any IK.

The footprint test (`placement.overlapping_object`) compares bounding cylinders, which says
nothing certain about meshes (a disc on a disc's handle), so it leaves them out.  A put whose
spot overlaps a resting mesh then failed only at its IK: every answer was rejected because the
carried object cut into its neighbour.  That costs IK at every sample, and the failure blames
the arm, whose configuration depends on everything before, so geometric backtracking tried
again every earlier choice.  Yet the spot is known before any IK: if the object placed there
cuts into a resting object even when moved by ``SHIFT`` in any of the six axis directions,
every placement that IK can reach (within its tolerances) cuts into it too, and only the
object in the way can help.  The screen then names that object; otherwise it says nothing,
so it changes no outcome, only the price and the explanation of a failure.

It screens the pick-and-put moves (`support_moves.check_move`, the RA-L Hanoi's), before the
pick: on Hanoi with 5 discs, whose two largest discs overlap on neighbouring pegs, this is what
lets the search find out that no plan exists (in 32 s, where it searched on for 900 s).  A put
of an object already held (blocksworld's stack and put-down) is not screened: there the new
explanation sent the depth-first search to move the block in the way first (`tamp.search.dfs`),
and blocksworld F's plan grew from 22 steps to 60, H's from 32 to 82.
"""

from __future__ import annotations

import math

import fcl

from attachments.robot.collision import fcl_transform
from attachments.robot.mesh_collision import fcl_shape
from attachments.robot.meshes import scene_mesh
from attachments.robot.pose import Pose, UprightPose
from attachments.robot.scene import Scene
from attachments.robot.state import GeometricState
from attachments.robot.world import IK_ORIENTATION_TOLERANCE, IK_POSITION_TOLERANCE

# How far the placement IK reaches may be from the ideal spot: its position tolerance, and its
# orientation tolerance over an object's radius (0.1 m at most on the benchmark tables).
SHIFT = IK_POSITION_TOLERANCE + IK_ORIENTATION_TOLERANCE * 0.1
_SHIFTS = ((0.0, 0.0, 0.0), (SHIFT, 0.0, 0.0), (-SHIFT, 0.0, 0.0), (0.0, SHIFT, 0.0), (0.0, -SHIFT, 0.0),
           (0.0, 0.0, SHIFT), (0.0, 0.0, -SHIFT))


class OverlapScreen:
    """Movable meshes at poses, tested against each other with FCL."""

    def __init__(self, scene: Scene) -> None:
        self._scene = scene
        self._geometries: dict[str, fcl.CollisionGeometry] = {}  # built on first use
        self._request = fcl.CollisionRequest()

    def overlapping_object(self, state: GeometricState, obj: str, target: UprightPose) -> str | None:
        """A resting mesh object (not `obj`) that mesh object `obj` at `target` surely cuts
        into, if any; None for an object that is not a mesh."""
        spec = self._scene.object(obj)
        if spec.mesh_path is None:
            return None
        moved: fcl.CollisionObject | None = None
        for name, pose in state.resting_objects():
            other = self._scene.object(name)
            if name == obj or other.mesh_path is None:
                continue
            if math.hypot(pose.x - target.x, pose.y - target.y) > spec.radius + other.radius \
                    or pose.z > target.z + spec.height or target.z > pose.z + other.height:
                continue  # the bounding cylinders are apart
            if moved is None:
                moved = fcl.CollisionObject(self._geometry(obj), fcl.Transform())
            resting = fcl.CollisionObject(self._geometry(name), fcl_transform(pose.to_pose()))
            if all(self._cuts(moved, target, shift, resting) for shift in _SHIFTS):
                return name
        return None

    def _cuts(self, moved: fcl.CollisionObject, target: UprightPose, shift: tuple[float, float, float],
              resting: fcl.CollisionObject) -> bool:
        moved.setTransform(fcl_transform(Pose(shift) * target.to_pose()))
        result = fcl.CollisionResult()
        fcl.collide(moved, resting, self._request, result)
        return result.is_collision

    def _geometry(self, name: str) -> fcl.CollisionGeometry:
        found = self._geometries.get(name)
        if found is None:
            path = self._scene.object(name).mesh_path
            assert path is not None
            found = self._geometries[name] = fcl_shape(scene_mesh(path))
        return found

