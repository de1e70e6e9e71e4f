"""Collision checking of one moving arm with python-fcl.

During one path-planning query only one arm moves (the paper plans for one
7-DOF arm at a time, with any held object following the hand). Everything
else - tables, obstacles, resting objects, the other arm and whatever it
holds - is fixed for the query. So `ArmCollisionContext` is built once per
(geometric state, hand) and each query only moves the arm's links (convex
hulls of the URDF's collision meshes) and the held cylinder.

Checked pairs: every moving body against every fixed body; the arm's
non-adjacent link pairs that are apart at the home configuration
(self-collision); the held object against the arm's links other than the
hand and fingers that hold it.

Two computations decide the same question:

* The reference (`in_collision_reference`): link frames from PyBullet, all
  bodies in FCL broad-phase trees, narrow phase on the pairs whose FCL boxes
  overlap. This is how every check was done before the fast path existed,
  and it defines the answer.
* The fast path (`in_collision`, `collisions_along` for many at once): link
  frames from numpy forward kinematics (`kinematics.py`), a numpy bounding
  test of every pair (sphere covers of the moving bodies against the boxes
  and sphere covers of the fixed ones and against each other), and FCL only
  on the few pairs whose bounds meet, with FCL objects built once and moved
  in place. Self-collision pairs that provably never meet are left out
  (`CollisionChecker.apart_pairs`).

PyBullet hands out link frames rounded to float32 (about 1e-7 m, 1e-6 in a
rotation entry; `b3GetLinkState` composes them in float), so the two see
each shape shifted by up to a fraction of a micrometre and could disagree
on a pair that just touches. The fast path therefore decides only when the
answer holds for every shift within SAFETY_BAND: it tests each candidate
pair with the moving shapes grown by the band (no contact: apart by more
than the band) and, on contact, shrunk by it (contact: penetrating by more
than the band). A configuration with a pair inside the band (2 of 264,383
checks of a P3 run, about 1 in 700 random configurations) is left to the
reference, so both give the same answer for every configuration.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ElementTree
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import fcl
import numpy as np

from attachments.robot.kinematics import ArmKinematics, pose_matrix
from attachments.robot.link_geometry import ConvexHullMesh, link_collision_geometry
from attachments.robot.pose import Pose
from attachments.robot.state import Configuration, GeometricState, HeldPlacement
from attachments.robot.world import ArmModel, RobotWorld

# PyBullet index of the base link, whose frame is the arm's base pose.
BASE_LINK = -1
# How many per-(state, hand) contexts a checker keeps for the convenience API.
CONTEXT_CACHE_SIZE = 64
# Metres. The fast path decides a pair only if its verdict holds with the
# moving shapes grown and shrunk by this much: far more than the float32
# rounding of PyBullet's link frames (under 0.2 micrometres at any hull
# vertex, measured by tests/robot/test_kinematics_numpy.py) and than FCL's
# GJK tolerance (1e-6), far less than any clearance the planner relies on.
SAFETY_BAND = 5e-5
# Added to bounding radii so that round-off never drops a candidate pair.
BOUND_PAD = 1e-6
# Segment checks (`collisions_along`): the first configurations one by one
# (bisection order puts the likeliest collisions first), then the rest in
# batches of at most BATCH_SIZE; a batch pays off from about 8 rows on.
FIRST_ONE_BY_ONE = 3
BATCH_SIZE = 64
SMALLEST_BATCH = 8
# Bounding spheres per link shape at most (see `_tightest_cover`).
MAX_COVER_SPHERES = 3
# Metres: self-collision pairs provably farther apart than this for every
# configuration are left out of the fast path (`CollisionChecker.apart_pairs`).
APART_CLEARANCE = 1e-3 + 2 * SAFETY_BAND
# Samples per full turn of a joint when bounding a pair's distance: a
# coarse pass, then a fine one if needed.
APART_SAMPLES = (36, 360)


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
    grown: fcl.Convex  # the hull grown by SAFETY_BAND (fast path)
    shrunk: fcl.Convex  # the hull shrunk by SAFETY_BAND (fast path)
    grown_cover: tuple[tuple[np.ndarray, float], ...]  # spheres holding `grown`, link frame
    cover: tuple[tuple[np.ndarray, float], ...]  # spheres holding the hull, link frame

    @property
    def bounding_radius(self) -> float:
        return self.hull.bounding_radius

    @functools.cached_property
    def cover_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """`cover` as centres (k, 3) and radii (k,)."""
        return np.array([centre for centre, _ in self.cover]), np.array([radius for _, radius in self.cover])

    @staticmethod
    def build(link_index: int, link_name: str, hull: ConvexHullMesh) -> LinkShape:
        grown = hull.offset(SAFETY_BAND)
        return LinkShape(
            link_index,
            link_name,
            hull,
            _convex_geometry(hull),
            _convex_geometry(grown),
            _convex_geometry(hull.offset(-SAFETY_BAND)),
            _tightest_cover(grown),
            _tightest_cover(hull),
        )


def _tightest_cover(hull: ConvexHullMesh) -> tuple[tuple[np.ndarray, float], ...]:
    """The sphere cover (1 to MAX_COVER_SPHERES spheres) of least volume: a
    long link gets several small spheres, a round one a single sphere."""
    covers = [hull.sphere_cover(pieces) for pieces in range(1, MAX_COVER_SPHERES + 1)]
    return min(covers, key=lambda cover: sum(radius**3 for _, radius in cover))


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
            LinkShape.build(index, name, hull)
            for index, name in [(BASE_LINK, root_link)] + list(enumerate(first_arm.link_names))
            if name in hulls
            for hull in hulls[name].hulls
        )
        self.kinematics: dict[str, ArmKinematics] = {
            hand: ArmKinematics.for_arm(scene.robot.urdf_path, arm) for hand, arm in world.arms.items()
        }
        self.box_geometries = {box.name: (fcl.Box(*box.size), Pose(box.center)) for box in scene.static_boxes}
        self.object_geometries = {obj.name: fcl.Cylinder(obj.radius, obj.height) for obj in scene.objects}
        self.object_half_heights = {obj.name: obj.height / 2.0 for obj in scene.objects}
        self.object_radii = {obj.name: obj.radius for obj in scene.objects}
        self.self_collision_pairs = self._self_collision_pairs()
        self.sphere_centres_and_radii = tuple(
            (shape.link_index, *shape.hull.bounding_sphere) for shape in self.link_shapes
        )
        self._contexts: OrderedDict[tuple[GeometricState, str], ArmCollisionContext] = OrderedDict()
        self._apart_pairs: dict[float, frozenset[tuple[int, int]]] = {}

    def apart_pairs(self, finger_opening: float) -> frozenset[tuple[int, int]]:
        """The self-collision pairs that can never meet with the fingers at
        `finger_opening`, whatever the arm joints (kept per opening).

        Only the joints between two links move them relative to each other
        (the same for every arm: one URDF). With no arm joint between them
        (a finger and the hand's parent) their distance is one number; with
        one revolute joint between them (the wrist link and the hand) it is
        a function of that joint's angle on a full turn, sampled every 10 or
        every degree (APART_SAMPLES): between samples neither link can move
        closer by more than half a step times the moving side's reach from
        the joint. A pair whose lower bound exceeds APART_CLEARANCE is never
        in contact for the reference check and never a candidate of the fast
        path, so leaving it out of the fast path changes no verdict; it saves
        a narrow-phase test on every check for the wrist pair whose bounding
        spheres always overlap.
        """
        apart = self._apart_pairs.get(finger_opening)
        if apart is None:
            arm = next(iter(self.world.arms.values()))
            kinematics = self.kinematics[arm.hand]
            apart = frozenset(
                (i, j)
                for i, j in self.self_collision_pairs
                if _lower_distance_bound(arm, kinematics, self.link_shapes[i], self.link_shapes[j], finger_opening)
                > APART_CLEARANCE
            )
            self._apart_pairs[finger_opening] = apart
        return apart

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
        """Frames of every link with geometry, keyed by PyBullet link index
        (from PyBullet: what the reference computation uses)."""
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


@dataclass(frozen=True)
class FixedBody:
    """A body that stays put during a query, with what a collision with it
    involves: `entities` are the movable things named by
    `colliding_entities` (none for tables and obstacles)."""

    name: str
    obj: fcl.CollisionObject
    entities: tuple[str, ...]
    # World bounds whose union holds the shape: either one axis-aligned box
    # (centre, half extents) or spheres (centres (k, 3), radii (k,)).
    box: tuple[np.ndarray, np.ndarray] | None = None
    spheres: tuple[np.ndarray, np.ndarray] | None = None


class _MovingBodies:
    """The fast path's FCL objects for the moving bodies (the arm's link
    shapes, then the held object), grown and shrunk by SAFETY_BAND, built
    once and moved in place, each only when a candidate pair needs it."""

    GROWN, SHRUNK = 0, 1

    def __init__(self, geometries: list[tuple[fcl.CollisionGeometry, fcl.CollisionGeometry]], links: list[int], held: np.ndarray | None) -> None:
        self.objects = [tuple(fcl.CollisionObject(g, fcl.Transform()) for g in pair) for pair in geometries]
        self.links = links
        self.held = held  # the held object's centre frame in the TCP frame (last body)
        self.placed: set[tuple[int, int]] = set()

    def start(self) -> None:
        """Forget where the bodies were: a new configuration is checked."""
        self.placed.clear()

    def get(self, body: int, kind: int, frames: np.ndarray) -> fcl.CollisionObject:
        """The body's FCL object of that kind, placed for `frames` (all link
        frames of the configuration being checked)."""
        obj = self.objects[body][kind]
        if (body, kind) not in self.placed:
            frame = frames[self.links[body]]
            if self.held is not None and body == len(self.objects) - 1:
                frame = frame.dot(self.held)
            obj.setRotation(frame[:3, :3])
            obj.setTranslation(frame[:3, 3])
            self.placed.add((body, kind))
        return obj


class ArmCollisionContext:
    """Collision queries for one moving arm with everything else fixed."""

    def __init__(self, checker: CollisionChecker, state: GeometricState, hand: str) -> None:
        self.checker = checker
        self.state = state
        self.hand = hand
        world = checker.world
        self.finger_opening = checker.finger_opening(state, hand)
        self.kinematics = checker.kinematics[hand]
        # The moving bodies of the reference computation: this arm's link
        # shapes, then the held object.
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
        # The fixed bodies.
        self.fixed: list[FixedBody] = []
        for box in world.scene.static_boxes:
            geometry, pose = checker.box_geometries[box.name]
            bounds = (np.array(pose.position), np.array(box.size) / 2.0)
            self.fixed.append(FixedBody(box.name, fcl.CollisionObject(geometry, _fcl_transform(pose)), (), box=bounds))
        for name, placement in state.resting_objects():
            self._add_object(name, self._object_centre(name, placement.to_pose()), (name,))
        for other in world.hands:
            if other != hand:
                self._add_other_arm(state, other)
        self.fixed_objects = [body.obj for body in self.fixed]
        self.fixed_names = [body.name for body in self.fixed]
        self._build_fast_path()
        self._reference_managers: tuple[fcl.DynamicAABBTreeCollisionManager, fcl.DynamicAABBTreeCollisionManager] | None = None
        self._request = fcl.CollisionRequest()
        self._result = fcl.CollisionResult()

    def _object_centre(self, name: str, base_pose: Pose) -> Pose:
        """FCL cylinders are centred on their origin; objects on their base."""
        return base_pose * Pose((0.0, 0.0, self.checker.object_half_heights[name]))

    def _add_object(self, name: str, centre: Pose, entities: tuple[str, ...]) -> None:
        """A cylinder (centre frame `centre`) as a fixed body, bounded by the
        exact AABB of a cylinder of any orientation."""
        axis = centre.rotation_matrix()[:, 2]
        radius, half_height = self.checker.object_radii[name], self.checker.object_half_heights[name]
        half = np.abs(axis) * half_height + radius * np.sqrt(np.maximum(0.0, 1.0 - axis * axis))
        obj = fcl.CollisionObject(self.checker.object_geometries[name], _fcl_transform(centre))
        self.fixed.append(FixedBody(name, obj, entities, box=(np.array(centre.position), half)))

    def _add_other_arm(self, state: GeometricState, other: str) -> None:
        checker = self.checker
        frames = checker.link_frames(other, state.arm(other), checker.finger_opening(state, other))
        for shape in checker.link_shapes:
            frame = frames[shape.link_index]
            centres, radii = shape.cover_arrays
            spheres = (centres @ frame.rotation_matrix().T + np.array(frame.position), radii)
            obj = fcl.CollisionObject(shape.geometry, _fcl_transform(frame))
            self.fixed.append(FixedBody(f"{other}/{shape.link_name}", obj, (other,), spheres=spheres))
        held_name = state.held_object(other)
        if held_name is not None:
            placement = state.placement(held_name)
            assert isinstance(placement, HeldPlacement)
            tcp = checker.world.tcp_pose(other, state.arm(other))
            self._add_object(held_name, self._object_centre(held_name, placement.object_pose(tcp)), (other, held_name))

    # -- the fast path: numpy bounds first, FCL on the pairs that may meet ----

    def _build_fast_path(self) -> None:
        """The bounding-test tables and the moving FCL objects.

        Each moving body is covered by spheres (of its grown shape; centres
        in its link frame), each fixed body by bounds (boxes and spheres).
        Two tables list what to test: every moving sphere against every
        fixed box (rows x boxes), and against every fixed sphere and every
        moving sphere (rows x (spheres + rows); entries of moving pairs that
        are not checked never pass). Each entry has the squared distance
        below which the two may meet (`_limits`) and a code naming the pair
        of bodies (`_codes`): body * width + target, target being the fixed
        body's index or len(fixed) + the other moving body's.
        """
        checker = self.checker
        shapes = checker.link_shapes
        links = [shape.link_index for shape in shapes]
        covers = [shape.grown_cover for shape in shapes]
        geometries = [(shape.grown, shape.shrunk) for shape in shapes]
        held_in_tcp = None
        if self.held is not None:
            name, placement, _ = self.held
            # The held cylinder's centre frame in the TCP frame.
            held_in_tcp = pose_matrix(placement.tcp_in_object.inverse() * Pose((0.0, 0.0, checker.object_half_heights[name])))
            radius, half_height = checker.object_radii[name], checker.object_half_heights[name]
            links.append(checker.world.arms[self.hand].tcp_link)
            covers.append(((held_in_tcp[:3, 3].copy(), math.hypot(radius + SAFETY_BAND, half_height + SAFETY_BAND)),))
            geometries.append(
                (
                    fcl.Cylinder(radius + SAFETY_BAND, 2.0 * (half_height + SAFETY_BAND)),
                    fcl.Cylinder(radius - SAFETY_BAND, 2.0 * (half_height - SAFETY_BAND)),
                )
            )
        self._moving = _MovingBodies(geometries, links, held_in_tcp)
        body_count, fixed_count = len(covers), len(self.fixed)
        self._width = fixed_count + body_count
        self._fixed_count = fixed_count
        # The moving spheres.
        row_body = np.array([body for body, cover in enumerate(covers) for _ in cover], dtype=int)
        row_radius = np.array([radius for cover in covers for _, radius in cover]) + BOUND_PAD
        rows = len(row_body)
        # The sphere centres (3, rows) are entries of one product: all link
        # frames stacked (4 * (links + 1), 4) times the centres in their
        # link frames (4, rows); `_pick` (flat indices) selects them.
        self._row_centres = np.ones((4, rows))
        self._row_centres[:3] = np.array([centre for cover in covers for centre, _ in cover]).T
        slots = np.array([links[body] for body in row_body], dtype=int) % (self.kinematics.chain.link_count + 1)
        # Moving spheres x fixed boxes, laid out (3, boxes, rows) so that
        # each numpy call runs over one contiguous block: squared distance
        # from each sphere centre to each box.
        boxes = [(f, body.box) for f, body in enumerate(self.fixed) if body.box is not None]
        box_target = np.array([f for f, _ in boxes], dtype=int)
        box_centre = np.array([box[0] for _, box in boxes]).reshape(-1, 3).T
        box_half = np.array([box[1] for _, box in boxes]).reshape(-1, 3).T
        self._box_centres = box_centre[:, :, None].copy()  # (3, boxes, 1)
        self._box_half = np.ascontiguousarray(np.broadcast_to(box_half[:, :, None], (3, len(boxes), rows)))
        box_limits = np.broadcast_to((row_radius**2)[None, :], (len(boxes), rows))
        box_codes = box_target[:, None] + row_body[None, :] * self._width
        # Moving spheres x (fixed spheres, then the moving spheres
        # themselves): all squared distances from one product,
        # |c - p|^2 = (c, 1, |c|^2) . (-2p, |p|^2, 1). Moving pairs that are
        # not checked get limit -1.
        with_spheres = [(f, body.spheres) for f, body in enumerate(self.fixed) if body.spheres is not None]
        sphere_target = np.array([f for f, spheres in with_spheres for _ in spheres[1]], dtype=int)
        sphere_centre = np.concatenate([spheres[0] for _, spheres in with_spheres] + [np.zeros((0, 3))])
        sphere_radius = np.concatenate([spheres[1] for _, spheres in with_spheres] + [np.zeros(0)])
        # Column vectors, one per row of `_columns`: the fixed spheres', then
        # the moving spheres' (written for each configuration).
        fixed_spheres = len(sphere_target)
        self._columns = np.zeros((fixed_spheres + rows, 5))
        self._columns[:fixed_spheres, :3] = -2.0 * sphere_centre
        self._columns[:fixed_spheres, 3] = np.sum(sphere_centre**2, axis=1)
        self._columns[:fixed_spheres, 4] = 1.0
        self._moving_columns = self._columns[fixed_spheres:]
        self._as_column = np.zeros((5, 5))  # (c, 1, |c|^2) -> (-2c, |c|^2, 1)
        self._as_column[[0, 1, 2], [0, 1, 2]] = -2.0
        self._as_column[4, 3] = 1.0
        self._as_column[3, 4] = 1.0
        checked = np.zeros((body_count, body_count), dtype=bool)
        apart = checker.apart_pairs(self.finger_opening)
        for i, j in checker.self_collision_pairs:
            checked[i, j] = (i, j) not in apart
        if self.held is not None:
            checked[self.held_against_links, body_count - 1] = True
        moving_checked = checked[row_body[:, None], row_body[None, :]]
        sphere_limits = np.concatenate(
            [
                (row_radius[:, None] + sphere_radius[None, :]) ** 2,
                np.where(moving_checked, (row_radius[:, None] + row_radius[None, :]) ** 2, -1.0),
            ],
            axis=1,
        )
        sphere_codes = np.concatenate(
            [row_body[:, None] * self._width + sphere_target[None, :], row_body[:, None] * self._width + fixed_count + row_body[None, :]],
            axis=1,
        )
        # Both tables end to end: squared distances are written into one
        # buffer and compared with one call.
        self._limits = np.concatenate([box_limits.ravel(), sphere_limits.ravel()])
        self._codes = np.concatenate([box_codes.ravel(), sphere_codes.ravel()])
        self._distances = np.empty(len(self._limits))
        self._box_distance = self._distances[: box_codes.size].reshape(box_codes.shape)
        self._sphere_distance = self._distances[box_codes.size :].reshape(sphere_codes.shape)
        self._rows = np.ones((5, rows))  # (c, 1, |c|^2) per moving sphere
        self._pick = (4 * slots[None, :] + np.arange(3)[:, None]) * rows + np.arange(rows)[None, :]
        self._ones = np.ones(3)

    def _candidates(self, frames: np.ndarray) -> list[int]:
        """Codes of the body pairs whose bounds meet, for the link frames
        (links + 1, 4, 4) of one configuration (with repeats). About fifteen
        numpy calls on small arrays into preallocated buffers: the fixed
        cost per call is what counts here."""
        rows = self._rows
        centres = rows[:3]
        frames.reshape(-1, 4).dot(self._row_centres).take(self._pick, out=centres)
        squares = centres * centres
        self._ones.dot(squares, out=rows[4])
        gap = centres[:, None, :] - self._box_centres  # (3, boxes, rows)
        np.abs(gap, out=gap)
        gap -= self._box_half
        np.maximum(gap, 0.0, out=gap)
        np.square(gap, out=gap)
        np.add(gap[0], gap[1], out=self._box_distance)
        self._box_distance += gap[2]
        np.dot(rows.T, self._as_column.T, out=self._moving_columns)
        np.dot(rows.T, self._columns.T, out=self._sphere_distance)
        return self._codes[self._distances <= self._limits].tolist()

    def _batch_candidates(self, frames: np.ndarray) -> list[list[int]]:
        """`_candidates` for each configuration of a batch of link frames
        (n, links + 1, 4, 4): the same tests with a batch axis."""
        count = len(frames)
        rows = np.ones((count, 5, self._rows.shape[1]))
        centres = rows[:, :3]
        stacked = np.matmul(frames.reshape(count, -1, 4), self._row_centres).reshape(count, -1)
        stacked.take(self._pick, axis=1, out=centres)
        np.matmul(self._ones, centres * centres, out=rows[:, 4])
        gap = centres[:, :, None, :] - self._box_centres  # (n, 3, boxes, rows)
        np.abs(gap, out=gap)
        gap -= self._box_half
        np.maximum(gap, 0.0, out=gap)
        np.square(gap, out=gap)
        distances = np.empty((count, len(self._limits)))
        boxes = distances[:, : self._box_distance.size].reshape((count,) + self._box_distance.shape)
        np.add(gap[:, 0], gap[:, 1], out=boxes)
        boxes += gap[:, 2]
        by_row = rows.transpose(0, 2, 1)  # (n, rows, 5)
        columns = np.empty((count,) + self._columns.shape)
        columns[:] = self._columns
        np.matmul(by_row, self._as_column.T, out=columns[:, -self._moving_columns.shape[0] :])
        spheres = distances[:, self._box_distance.size :].reshape((count,) + self._sphere_distance.shape)
        np.matmul(by_row, columns.transpose(0, 2, 1), out=spheres)
        near_rows, near_columns = np.nonzero(distances <= self._limits)
        codes = self._codes[near_columns].tolist()
        bounds = np.searchsorted(near_rows, np.arange(count + 1)).tolist()
        return [codes[bounds[k] : bounds[k + 1]] for k in range(count)]

    def _collide(self, a: fcl.CollisionObject, b: fcl.CollisionObject) -> bool:
        """One narrow-phase test, reusing one request and result."""
        result = self._result
        fcl.collide(a, b, self._request, result)
        if result.is_collision:
            result.is_collision = False
            result.contacts.clear()
            return True
        return False

    def _decide(self, frames: np.ndarray, codes: list[int]) -> bool | None:
        """True/False where certain (see the module docstring), None when a
        candidate pair lies within SAFETY_BAND of contact. Moving bodies
        meet grown against grown and shrunk against shrunk, fixed bodies
        as they are: either way the verdict holds for shifts of the shapes
        up to the band."""
        moving = self._moving
        moving.start()
        grown, shrunk = moving.GROWN, moving.SHRUNK
        unsure = False
        for code in set(codes):
            body, target = divmod(code, self._width)
            if target < self._fixed_count:
                other = other_shrunk = self.fixed[target].obj
            else:
                other = moving.get(target - self._fixed_count, grown, frames)
                other_shrunk = None
            if self._collide(moving.get(body, grown, frames), other):
                if other_shrunk is None:
                    other_shrunk = moving.get(target - self._fixed_count, shrunk, frames)
                if self._collide(moving.get(body, shrunk, frames), other_shrunk):
                    return True
                unsure = True
        return None if unsure else False

    def in_collision(self, q: Configuration) -> bool:
        """Whether the arm at q collides: the reference's answer, computed
        without PyBullet unless a pair is within SAFETY_BAND of contact."""
        frames = self.kinematics.link_frames(q, self.finger_opening)
        verdict = self._decide(frames, self._candidates(frames))
        if verdict is None:
            return self.in_collision_reference(q)
        return verdict

    def collisions_along(self, configurations: np.ndarray) -> Iterator[bool]:
        """`in_collision` of each row of an (n, dof) array, in order, lazily:
        the first FIRST_ONE_BY_ONE rows one by one, the others with forward
        kinematics and bounds on batches of rows and the narrow phase row by
        row, so that a caller that stops at the first collision pays little
        for the rows after it."""
        total = len(configurations)
        start = 0
        while start < total:
            size = min(BATCH_SIZE, total - start)
            if start < FIRST_ONE_BY_ONE or size < SMALLEST_BATCH:
                yield self.in_collision(configurations[start])
                start += 1
                continue
            batch = configurations[start : start + size]
            frames = self.kinematics.link_frames(batch, self.finger_opening)
            for row, codes in enumerate(self._batch_candidates(frames)):
                verdict = self._decide(frames[row], codes)
                if verdict is None:
                    verdict = self.in_collision_reference(tuple(batch[row].tolist()))
                yield verdict
            start += size

    def is_valid(self, q: Configuration) -> bool:
        return not self.in_collision(q)

    # -- the reference: PyBullet link frames, FCL broad phase ------------------

    def place_moving(self, q: Configuration) -> dict[int, Pose]:
        """Move the reference's FCL bodies (and the held object) to
        configuration q, with PyBullet's link frames."""
        frames = self.checker.link_frames(self.hand, q, self.finger_opening)
        for shape, obj in zip(self.checker.link_shapes, self.link_objects):
            obj.setTransform(_fcl_transform(frames[shape.link_index]))
        if self.held is not None:
            name, placement, obj = self.held
            tcp_link = self.checker.world.arms[self.hand].tcp_link
            obj.setTransform(_fcl_transform(self._object_centre(name, placement.object_pose(frames[tcp_link]))))
        return frames

    def _managers(self) -> tuple[fcl.DynamicAABBTreeCollisionManager, fcl.DynamicAABBTreeCollisionManager]:
        """The reference's broad-phase trees (moving, fixed), built on first use."""
        if self._reference_managers is None:
            moving = fcl.DynamicAABBTreeCollisionManager()
            moving.registerObjects(list(self.link_objects) + ([self.held[2]] if self.held else []))
            moving.setup()
            fixed = fcl.DynamicAABBTreeCollisionManager()
            fixed.registerObjects(self.fixed_objects)
            fixed.setup()
            self._reference_managers = (moving, fixed)
        return self._reference_managers

    def in_collision_reference(self, q: Configuration) -> bool:
        """The check as it was before the fast path: PyBullet forward
        kinematics, FCL broad phase, first contact wins."""
        frames = self.place_moving(q)
        moving_manager, fixed_manager = self._managers()
        moving_manager.update()
        data = fcl.CollisionData(fcl.CollisionRequest(), fcl.CollisionResult())
        fixed_manager.collide(moving_manager, data, _first_contact_callback)
        if data.result.is_collision:
            return True
        return self._self_collision(frames, stop_at_first=True) != []

    def _self_collision(self, frames: dict[int, Pose], stop_at_first: bool) -> list[tuple[str, str]]:
        spheres = self.checker.sphere_centres_and_radii
        centres = [frames[link].transform_point(centre) for link, centre, _ in spheres]
        request = fcl.CollisionRequest()
        found: list[tuple[str, str]] = []
        for i, j in self.checker.self_collision_pairs:
            # Bounding spheres apart: the hulls are too (most pairs stop here).
            if math.dist(centres[i], centres[j]) > spheres[i][2] + spheres[j][2]:
                continue
            result = fcl.CollisionResult()
            fcl.collide(self.link_objects[i], self.link_objects[j], request, result)
            if result.is_collision:
                found.append((self.link_names[i], self.link_names[j]))
                if stop_at_first:
                    return found
        if self.held is not None:
            name, _, held_object = self.held
            for i in self.held_against_links:
                result = fcl.CollisionResult()
                fcl.collide(held_object, self.link_objects[i], request, result)
                if result.is_collision:
                    found.append((name, self.link_names[i]))
                    if stop_at_first:
                        return found
        return found

    def colliding_pairs(self, q: Configuration) -> list[tuple[str, str]]:
        """Names of every colliding pair (moving, other) at q, by testing
        every checked pair with the reference's placement (slow)."""
        frames = self.place_moving(q)
        moving = list(zip(self.link_names, self.link_objects))
        if self.held is not None:
            moving.append((self.held[0], self.held[2]))
        request = fcl.CollisionRequest()
        found = []
        for moving_name, moving_object in moving:
            for body in self.fixed:
                result = fcl.CollisionResult()
                fcl.collide(moving_object, body.obj, request, result)
                if result.is_collision:
                    found.append((moving_name, body.name))
        return found + self._self_collision(frames, stop_at_first=False)

    def colliding_entities(self, q: Configuration) -> frozenset[str]:
        """The movable entities involved in a collision at q (slow; for
        explaining a failed check): this arm's hand for any collision, its
        held object if that is hit, the other arm's hand if its links or
        its held object are hit (and that object), and the resting movable
        objects hit. Tables and obstacles are not entities. Empty when q is
        collision-free."""
        if not self.in_collision(q):
            return frozenset()
        entities = {self.hand}
        held_name = self.held[0] if self.held is not None else None
        fixed_entities = {body.name: body.entities for body in self.fixed}
        for moving_name, other_name in self.colliding_pairs(q):
            for name in (moving_name, other_name):
                if name == held_name:
                    entities.add(name)
            entities.update(fixed_entities.get(other_name, ()))
        return frozenset(entities)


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


def _lower_distance_bound(arm: ArmModel, kinematics: ArmKinematics, a: LinkShape, b: LinkShape, finger_opening: float) -> float:
    """A lower bound on the distance between two link shapes over all arm
    configurations, or -inf when more than one arm joint lies between them
    or none is found (see `CollisionChecker.apart_pairs`). A turn is first
    sampled coarsely, then finely if the coarse bound is not enough."""
    joints = [j for j in _joints_between(arm, a.link_index, b.link_index) if j in arm.arm_joints]
    if len(joints) > 1:
        return -math.inf
    objects = [fcl.CollisionObject(shape.geometry, fcl.Transform()) for shape in (a, b)]
    home = np.array(arm.home)
    if not joints:
        return _smallest_distance(objects, (a, b), kinematics.link_frames(home[None, :], finger_opening))
    joint = joints[0]
    # The side beyond the joint turns about its axis through the joint
    # link's origin: no point of it moves faster than its distance from it.
    frames = kinematics.link_frames(home, finger_opening)
    moving = a if arm.descends_from(a.link_index, joint) else b
    frame = frames[moving.link_index]
    points = moving.hull.vertices @ frame[:3, :3].T + frame[:3, 3]
    reach = float(np.max(np.linalg.norm(points - frames[joint][:3, 3], axis=1)))
    bound = -math.inf
    for samples in APART_SAMPLES:
        configurations = np.repeat(home[None, :], samples, axis=0)
        configurations[:, arm.arm_joints.index(joint)] = np.linspace(-math.pi, math.pi, samples, endpoint=False)
        smallest = _smallest_distance(objects, (a, b), kinematics.link_frames(configurations, finger_opening))
        bound = smallest - reach * math.pi / samples  # half a step of the turn
        if bound > APART_CLEARANCE or smallest <= APART_CLEARANCE:
            break
    return bound


def _smallest_distance(objects: list[fcl.CollisionObject], shapes: tuple[LinkShape, LinkShape], frames: np.ndarray) -> float:
    """The smallest FCL distance between two link shapes over a batch of
    link frames (n, links + 1, 4, 4); -inf if they touch."""
    smallest = math.inf
    for configuration in frames:
        for obj, shape in zip(objects, shapes):
            obj.setRotation(configuration[shape.link_index][:3, :3])
            obj.setTranslation(configuration[shape.link_index][:3, 3])
        distance = fcl.distance(objects[0], objects[1], fcl.DistanceRequest(), fcl.DistanceResult())
        if distance <= 0.0:
            return -math.inf
        smallest = min(smallest, distance)
    return smallest


def _joints_between(arm: ArmModel, a: int, b: int) -> list[int]:
    """The joints (PyBullet indices, = their child links) on the tree path
    between links a and b."""

    def chain(link: int) -> list[int]:
        links = []
        while link != BASE_LINK:
            links.append(link)
            link = arm.parent_links[link]
        return links

    up_a, up_b = chain(a), chain(b)
    return [link for link in up_a if link not in up_b] + [link for link in up_b if link not in up_a]
