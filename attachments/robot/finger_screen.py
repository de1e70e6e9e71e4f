"""A cheap, exact-enough test of the gripper against neighbouring objects, before any IK.

On a crowded tray most samples that survive the footprint test fail later because a finger
hits the next can: every IK answer at that pose is rejected, or the opened fingers hit it on
the way back up.  Those failures cost IK and line interpolation and blame the arm, whose
configuration depends on everything before.  Yet the gripper is rigid with respect to the
tool frame (for a given finger opening), so where its links are at the *ideal* tool pose is
known without IK.  If a gripper link there cuts into a resting object by more than
``SCREEN_MARGIN``, every configuration that IK can accept (within its position and
orientation tolerances) collides too: the sample fails whatever happens, and only the object
in the way (or the grasp) can help.  The test never rejects a sample that the full test
would accept, so it changes no outcome, only the price and the explanation of a failure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import fcl

from attachments.robot.collision import CollisionChecker, fcl_transform
from attachments.robot.pose import Pose, UprightPose
from attachments.robot.state import GeometricState
from attachments.robot.world import IK_ORIENTATION_TOLERANCE, IK_POSITION_TOLERANCE

# How deep a gripper link must cut into an object at the ideal pose to count: IK may miss the
# pose by IK_POSITION_TOLERANCE and turn the hand by IK_ORIENTATION_TOLERANCE (the gripper
# reaches about 0.15 m from the tool point), so its links may be this much off.
SCREEN_MARGIN = IK_POSITION_TOLERANCE + IK_ORIENTATION_TOLERANCE * 0.15 + 0.001
# Resting objects at their poses whose FCL objects a screen keeps (then it starts afresh).
TARGET_CACHE_SIZE = 1024


@dataclass(frozen=True)
class _GripperPart:
    geometry: fcl.CollisionGeometry
    in_tcp: Pose  # the link frame in the tool frame
    reach: float  # distance from the tool point that the part's hull can reach


class FingerScreen:
    """Gripper links at an ideal tool pose, tested against resting objects with FCL."""

    def __init__(self, checker: CollisionChecker) -> None:
        self.checker = checker
        self._parts: dict[tuple[str, float], tuple[_GripperPart, ...]] = {}
        self._part_objects: dict[tuple[str, float], list[fcl.CollisionObject]] = {}
        self._targets: dict[tuple[str, UprightPose], tuple[Pose, fcl.CollisionObject]] = {}
        self._request = fcl.CollisionRequest()
        scene = checker.world.scene
        self._shrunk = {obj.name: (fcl.Cylinder(obj.radius - SCREEN_MARGIN, obj.height - 2 * SCREEN_MARGIN),
                                   obj.radius, obj.height) for obj in scene.objects
                        if obj.radius > SCREEN_MARGIN and obj.height > 2 * SCREEN_MARGIN
                        and obj.mesh_path is None}  # a mesh's bounding cylinder would not be conservative

    def parts(self, hand: str, opening: float) -> tuple[_GripperPart, ...]:
        """The gripper's link shapes in the tool frame at a finger opening (computed once)."""
        key = (hand, opening)
        found = self._parts.get(key)
        if found is None:
            world = self.checker.world
            arm = world.arms[hand]
            gripper = arm.parent_links[arm.tcp_link]
            frames = self.checker.link_frames(hand, arm.home, opening)
            tcp_inverse = frames[arm.tcp_link].inverse()
            parts = []
            for shape in self.checker.link_shapes:
                if shape.link_index < 0 or not arm.descends_from(shape.link_index, gripper):
                    continue
                in_tcp = tcp_inverse * frames[shape.link_index]
                reach = math.dist((0.0, 0.0, 0.0), in_tcp.position) + shape.bounding_radius
                parts.append(_GripperPart(shape.geometry, in_tcp, reach))
            found = tuple(parts)
            self._parts[key] = found
            self._part_objects[key] = [fcl.CollisionObject(part.geometry, fcl.Transform()) for part in found]
        return found

    def blocking_object(self, state: GeometricState, hand: str, tcp: Pose, opening: float,
                        ignore: str) -> str | None:
        """A resting object (not ``ignore``) that the gripper at ``tcp`` surely cuts into, if any.

        The FCL objects of the gripper parts (per hand and opening) and of each resting object
        at its pose are made once and kept: the screen runs for every place sample."""
        parts = self.parts(hand, opening)
        reach = max((part.reach for part in parts), default=0.0)
        placed = False
        for name, pose in state.resting_objects():
            shrunk = self._shrunk.get(name)
            if name == ignore or shrunk is None:
                continue
            _, radius, height = shrunk
            centre, target = self._target(name, pose)
            if math.dist(centre.position, tcp.position) > reach + math.hypot(radius, height / 2.0):
                continue
            links = self._part_objects[(hand, opening)]
            if not placed:
                for link, part in zip(links, parts):
                    link.setTransform(fcl_transform(tcp * part.in_tcp))
                placed = True
            for link in links:
                result = fcl.CollisionResult()
                fcl.collide(link, target, self._request, result)
                if result.is_collision:
                    return name
        return None

    def _target(self, name: str, pose: UprightPose) -> tuple[Pose, fcl.CollisionObject]:
        """The shrunk cylinder of object ``name`` resting at ``pose``: its centre frame and
        FCL object (kept)."""
        key = (name, pose)
        found = self._targets.get(key)
        if found is None:
            geometry, _, height = self._shrunk[name]
            centre = pose.to_pose() * Pose((0.0, 0.0, height / 2.0))
            if len(self._targets) >= TARGET_CACHE_SIZE:
                self._targets.clear()
            found = self._targets[key] = (centre, fcl.CollisionObject(geometry, fcl_transform(centre)))
        return found

