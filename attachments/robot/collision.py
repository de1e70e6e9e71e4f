"""Collision checking of one moving arm with python-fcl.

During one path-planning query only one arm moves (the paper plans for one
7-DOF arm at a time, with any held object following the hand). Everything
else - tables, obstacles, resting objects, the other arm and whatever it
holds - is fixed for the query. So `ArmCollisionContext` is built once per
(geometric state, hand): the fixed things go into an FCL broad-phase tree,
and each query only moves the arm's links (convex hulls of the URDF's
collision meshes) and the held cylinder, then asks FCL.

Checked pairs: every moving body against every fixed body; the arm's
non-adjacent link pairs that are apart at the home configuration
(self-collision); the held object against the arm's links other than the
hand and fingers that hold it.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import fcl

from attachments.robot.link_geometry import ConvexHullMesh, link_collision_geometry
from attachments.robot.pose import Pose
from attachments.robot.state import Configuration, GeometricState, HeldPlacement
from attachments.robot.world import ArmModel, RobotWorld

# PyBullet index of the base link, whose frame is the arm's base pose.
BASE_LINK = -1
# How many per-(state, hand) contexts a checker keeps for the convenience API.
CONTEXT_CACHE_SIZE = 64


def _fcl_transform(pose: Pose) -> fcl.Transform:
    x, y, z, w = pose.orientation
    return fcl.Transform((w, x, y, z), pose.position)


def _convex_geometry(hull: ConvexHullMesh) -> fcl.Convex:
    faces: list[int] = []
    for triangle in hull.triangles:
        faces.extend((3, int(triangle[0]), int(triangle[1]), int(triangle[2])))
    return fcl.Convex(hull.vertices, len(hull.triangles), faces)


@dataclass(frozen=True)
class LinkShape:
    """One convex piece of one arm link, shared by every context."""

    link_index: int  # PyBullet link index (BASE_LINK for the base)
    link_name: str
    hull: ConvexHullMesh  # vertices in the link frame
    geometry: fcl.Convex

    @property
    def bounding_radius(self) -> float:
        return self.hull.bounding_radius


def _first_contact_callback(o1: fcl.CollisionObject, o2: fcl.CollisionObject, data: fcl.CollisionData) -> bool:
    """Broad-phase callback: narrow-phase test, stop at the first contact."""
    if data.done:
        return True
    fcl.collide(o1, o2, data.request, data.result)
    if data.result.is_collision:
        data.done = True
    return data.done


class CollisionChecker:
    """FCL models of the arms, boxes and objects of one `RobotWorld`."""

    def __init__(self, world: RobotWorld) -> None:
        self.world = world
        scene = world.scene
        hulls = link_collision_geometry(scene.robot.urdf_path)
        # Every arm is the same URDF: build the link shapes once.
        first_arm = next(iter(world.arms.values()))
        root_link = _root_link_name(scene.robot.urdf_path)
        self.link_shapes: tuple[LinkShape, ...] = tuple(
            LinkShape(index, name, hull, _convex_geometry(hull))
            for index, name in [(BASE_LINK, root_link)] + list(enumerate(first_arm.link_names))
            if name in hulls
            for hull in hulls[name].hulls
        )
        self.box_geometries = {box.name: (fcl.Box(*box.size), Pose(box.center)) for box in scene.static_boxes}
        self.object_geometries = {obj.name: fcl.Cylinder(obj.radius, obj.height) for obj in scene.objects}
        self.object_half_heights = {obj.name: obj.height / 2.0 for obj in scene.objects}
        self.self_collision_pairs = self._self_collision_pairs()
        self.sphere_centres_and_radii = tuple(
            (shape.link_index, *shape.hull.bounding_sphere) for shape in self.link_shapes
        )
        self._contexts: OrderedDict[tuple[GeometricState, str], ArmCollisionContext] = OrderedDict()

    def _self_collision_pairs(self) -> tuple[tuple[int, int], ...]:
        """Pairs of link-shape indices to test against each other.

        Adjacent links (parent and child) always touch at the joint, and
        pairs touching at the home configuration are taken as designed to
        touch (as MoveIt's setup assistant does); every other pair is tested.
        """
        first_arm = next(iter(self.world.arms.values()))
        parent = _shaped_parents(first_arm, {shape.link_index for shape in self.link_shapes})
        frames = self.link_frames(first_arm.hand, first_arm.home, self.world.finger_open)
        objects = [fcl.CollisionObject(shape.geometry, _fcl_transform(frames[shape.link_index])) for shape in self.link_shapes]
        pairs = []
        for i, a in enumerate(self.link_shapes):
            for j in range(i + 1, len(self.link_shapes)):
                b = self.link_shapes[j]
                same_or_adjacent = (
                    a.link_index == b.link_index
                    or parent.get(a.link_index) == b.link_index
                    or parent.get(b.link_index) == a.link_index
                )
                if same_or_adjacent:
                    continue
                result = fcl.CollisionResult()
                fcl.collide(objects[i], objects[j], fcl.CollisionRequest(), result)
                if not result.is_collision:
                    pairs.append((i, j))
        return tuple(pairs)

    def link_frames(self, hand: str, q: Configuration, finger_opening: float) -> dict[int, Pose]:
        """Frames of every link with geometry, keyed by PyBullet link index."""
        frames = dict(enumerate(self.world.link_frames(hand, q, finger_opening)))
        frames[BASE_LINK] = self.world.arms[hand].base
        return frames

    def finger_opening(self, state: GeometricState, hand: str) -> float:
        held = state.held_object(hand)
        if held is None:
            return self.world.finger_open
        placement = state.placement(held)
        assert isinstance(placement, HeldPlacement)
        return placement.finger_opening

    def context(self, state: GeometricState, hand: str) -> ArmCollisionContext:
        """The (cached) context for moving `hand` with the rest of `state` fixed."""
        key = (state, hand)
        context = self._contexts.get(key)
        if context is None:
            context = ArmCollisionContext(self, state, hand)
            self._contexts[key] = context
            if len(self._contexts) > CONTEXT_CACHE_SIZE:
                self._contexts.popitem(last=False)
        else:
            self._contexts.move_to_end(key)
        return context

    def in_collision(self, state: GeometricState, hand: str, q: Configuration) -> bool:
        """Whether arm `hand` at q (rest of the world as in `state`) collides."""
        return self.context(state, hand).in_collision(q)

    def colliding_pairs(self, state: GeometricState, hand: str, q: Configuration) -> list[tuple[str, str]]:
        """Names of all colliding pairs, for debugging (slower)."""
        return self.context(state, hand).colliding_pairs(q)


class ArmCollisionContext:
    """Collision queries for one moving arm with everything else fixed."""

    def __init__(self, checker: CollisionChecker, state: GeometricState, hand: str) -> None:
        self.checker = checker
        self.state = state
        self.hand = hand
        world = checker.world
        self.finger_opening = checker.finger_opening(state, hand)
        # The moving bodies: this arm's link shapes, then the held object.
        self.link_objects = [fcl.CollisionObject(shape.geometry, fcl.Transform()) for shape in checker.link_shapes]
        self.link_names = [f"{hand}/{shape.link_name}" for shape in checker.link_shapes]
        held_name = state.held_object(hand)
        self.held: tuple[str, HeldPlacement, fcl.CollisionObject] | None = None
        if held_name is not None:
            placement = state.placement(held_name)
            assert isinstance(placement, HeldPlacement)
            self.held = (held_name, placement, fcl.CollisionObject(checker.object_geometries[held_name], fcl.Transform()))
        # The hand that holds the object (the TCP's parent link and everything
        # on it: palm and fingers) may touch it; the rest of the arm may not.
        arm = world.arms[hand]
        gripper = arm.parent_links[arm.tcp_link]
        self.held_against_links = [
            i
            for i, shape in enumerate(checker.link_shapes)
            if shape.link_index == BASE_LINK or not arm.descends_from(shape.link_index, gripper)
        ]
        moving = list(self.link_objects) + ([self.held[2]] if self.held else [])
        self.moving_manager = fcl.DynamicAABBTreeCollisionManager()
        self.moving_manager.registerObjects(moving)
        self.moving_manager.setup()
        # The fixed bodies.
        self.fixed_objects: list[fcl.CollisionObject] = []
        self.fixed_names: list[str] = []
        for name, (geometry, pose) in checker.box_geometries.items():
            self._add_fixed(name, geometry, pose)
        for name, placement in state.resting_objects():
            self._add_fixed(name, checker.object_geometries[name], self._object_centre(name, placement.to_pose()))
        for other in world.hands:
            if other != hand:
                self._add_other_arm(state, other)
        self.fixed_manager = fcl.DynamicAABBTreeCollisionManager()
        self.fixed_manager.registerObjects(self.fixed_objects)
        self.fixed_manager.setup()
        self._request = fcl.CollisionRequest()

    def _object_centre(self, name: str, base_pose: Pose) -> Pose:
        """FCL cylinders are centred on their origin; objects on their base."""
        return base_pose * Pose((0.0, 0.0, self.checker.object_half_heights[name]))

    def _add_fixed(self, name: str, geometry: fcl.CollisionGeometry, pose: Pose) -> None:
        self.fixed_objects.append(fcl.CollisionObject(geometry, _fcl_transform(pose)))
        self.fixed_names.append(name)

    def _add_other_arm(self, state: GeometricState, other: str) -> None:
        checker = self.checker
        frames = checker.link_frames(other, state.arm(other), checker.finger_opening(state, other))
        for shape in checker.link_shapes:
            self._add_fixed(f"{other}/{shape.link_name}", shape.geometry, frames[shape.link_index])
        held_name = state.held_object(other)
        if held_name is not None:
            placement = state.placement(held_name)
            assert isinstance(placement, HeldPlacement)
            tcp = checker.world.tcp_pose(other, state.arm(other))
            pose = self._object_centre(held_name, placement.object_pose(tcp))
            self._add_fixed(held_name, checker.object_geometries[held_name], pose)

    # -- queries --------------------------------------------------------------

    def place_moving(self, q: Configuration) -> dict[int, Pose]:
        """Move the arm's FCL bodies (and the held object) to configuration q."""
        frames = self.checker.link_frames(self.hand, q, self.finger_opening)
        for shape, obj in zip(self.checker.link_shapes, self.link_objects):
            obj.setTransform(_fcl_transform(frames[shape.link_index]))
        if self.held is not None:
            name, placement, obj = self.held
            tcp_link = self.checker.world.arms[self.hand].tcp_link
            obj.setTransform(_fcl_transform(self._object_centre(name, placement.object_pose(frames[tcp_link]))))
        self.moving_manager.update()
        return frames

    def in_collision(self, q: Configuration) -> bool:
        frames = self.place_moving(q)
        data = fcl.CollisionData(self._request, fcl.CollisionResult())
        self.fixed_manager.collide(self.moving_manager, data, _first_contact_callback)
        if data.result.is_collision:
            return True
        return self._self_collision(frames, stop_at_first=True) != []

    def is_valid(self, q: Configuration) -> bool:
        return not self.in_collision(q)

    def _self_collision(self, frames: dict[int, Pose], stop_at_first: bool) -> list[tuple[str, str]]:
        spheres = self.checker.sphere_centres_and_radii
        centres = [frames[link].transform_point(centre) for link, centre, _ in spheres]
        found: list[tuple[str, str]] = []
        for i, j in self.checker.self_collision_pairs:
            # Bounding spheres apart: the hulls are too (most pairs stop here).
            if math.dist(centres[i], centres[j]) > spheres[i][2] + spheres[j][2]:
                continue
            result = fcl.CollisionResult()
            fcl.collide(self.link_objects[i], self.link_objects[j], self._request, result)
            if result.is_collision:
                found.append((self.link_names[i], self.link_names[j]))
                if stop_at_first:
                    return found
        if self.held is not None:
            name, _, held_object = self.held
            for i in self.held_against_links:
                result = fcl.CollisionResult()
                fcl.collide(held_object, self.link_objects[i], self._request, result)
                if result.is_collision:
                    found.append((name, self.link_names[i]))
                    if stop_at_first:
                        return found
        return found

    def colliding_pairs(self, q: Configuration) -> list[tuple[str, str]]:
        frames = self.place_moving(q)
        moving = list(zip(self.link_names, self.link_objects))
        if self.held is not None:
            moving.append((self.held[0], self.held[2]))
        found = []
        for moving_name, moving_object in moving:
            for fixed_name, fixed_object in zip(self.fixed_names, self.fixed_objects):
                result = fcl.CollisionResult()
                fcl.collide(moving_object, fixed_object, self._request, result)
                if result.is_collision:
                    found.append((moving_name, fixed_name))
        return found + self._self_collision(frames, stop_at_first=False)


def _root_link_name(urdf_path: Path) -> str:
    """The URDF link that is no joint's child (PyBullet's base link)."""
    root = ElementTree.parse(urdf_path).getroot()
    children = {child.get("link") for child in root.iter("child")}
    for link in root.iter("link"):
        if link.get("name") not in children:
            return link.get("name", "")
    raise ValueError(f"{urdf_path}: no root link")


def _shaped_parents(arm: ArmModel, shaped: set[int]) -> dict[int, int]:
    """Each link's nearest ancestor that has collision geometry, skipping
    geometry-free fixed links (the Panda's link8 between link7 and hand)."""
    shaped_parent = {}
    for index in range(len(arm.link_names)):
        p = arm.parent_links[index]
        while p != BASE_LINK and p not in shaped:
            p = arm.parent_links[p]
        shaped_parent[index] = p
    return shaped_parent
