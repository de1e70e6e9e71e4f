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
* The fast path (`in_collision`, `segment_collision` for the configurations
  of a joint-space segment): link frames from numpy forward kinematics
  (`kinematics.py`), a numpy bounding test of every pair (sphere covers of
  the moving bodies against the boxes and sphere covers of the fixed ones
  and against each other), and FCL only on the few pairs whose bounds meet,
  with FCL objects built once and moved in place. Self-collision pairs that
  provably never meet are left out (`CollisionChecker.apart_pairs`).

A segment's configurations are checked in bisection order (midpoint first),
but not one by one: how far each bound can move between two configurations
is bounded by lever arms times the joint differences, so the bounds at an
interval's midpoint that are apart by more than that, and the candidate
pairs certainly farther apart than that (`_separation`: FCL's nearest
points give a separating plane, whose gap is a lower bound even where FCL's
own distance overshoots), are apart all over the interval. Level by level
only the pairs and intervals still in question are tested, the narrow phase
runs in the order, and the first collision in that order, the
configurations counted and the verdict are those of a one-by-one test.

What does not change within a run is built once and kept: the tables and
obstacles, the other arm's bodies per configuration, resting objects per
pose, the table layouts shared by contexts alike, the self-collision pairs
that never meet; and each context keeps its answers for configurations and
segments, which planners ask about again.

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
from typing import Callable, Hashable, Iterable

import fcl
import numpy as np

from attachments.robot.kinematics import ArmKinematics, pose_matrix
from attachments.robot.link_geometry import ConvexHullMesh, link_collision_geometry
from attachments.robot.pose import Pose, UprightPose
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
# Segment checks (`ArmCollisionContext.segment_collision`): once no more
# than this many (configuration, entry) pairs are left in question, they are
# tested at once instead of level by level.
FLAT_WORK = 2000
# Beyond this many entries a segment check measures the whole bounding table
# of a configuration (a few matrix products) rather than entry by entry.
FULL_TABLE_ENTRIES = 200
# Segment checks measure candidate pairs' distances (to rule them out at
# nearby configurations) only where more configurations than this are left.
MEASURE_ROWS = 8
# Metres: a candidate pair measured farther apart than this is apart for
# certain (far beyond FCL's distance tolerance), see `_decide`.
CLEARANCE = 1e-4
# Bisection levels one pass of a segment check tests before it rules out
# intervals and entries for the next.
PASS_LEVELS = 2
# Resting objects at their poses a checker keeps as fixed bodies (then it
# starts afresh).
RESTING_CACHE_SIZE = 4096
# Bounding-table layouts a checker keeps (then it starts afresh).
LAYOUT_CACHE_SIZE = 64
# Segment answers and configuration verdicts a context keeps (then it
# starts afresh).
SEGMENT_CACHE_SIZE = 512
VERDICT_CACHE_SIZE = 512
# Bounding spheres per link shape at most (see `_tightest_cover`).
MAX_COVER_SPHERES = 3
# Metres: self-collision pairs provably farther apart than this for every
# configuration are left out of the fast path (`CollisionChecker.apart_pairs`).
APART_CLEARANCE = 1e-3 + 2 * SAFETY_BAND
# Samples per full turn of a joint when bounding a pair's distance: a coarse
# pass, then finer ones where needed (each resolution divides the next).
APART_SAMPLES = (9, 36, 72, 360)


def fcl_transform(pose: Pose) -> fcl.Transform:
    x, y, z, w = pose.orientation
    return fcl.Transform((w, x, y, z), pose.position)


def _convex_geometry(hull: ConvexHullMesh) -> fcl.Convex:
    """FCL's convex polytope: faces as (3, i, j, k) per triangle, flat."""
    faces = np.column_stack([np.full(len(hull.triangles), 3), hull.triangles]).ravel()
    return fcl.Convex(hull.vertices, len(hull.triangles), faces)


@dataclass(frozen=True)
class Solid:
    """A convex solid placed by a 4x4 frame, for support values: a hull
    (vertices in the frame), a box (half extents) or a cylinder about the
    frame's z axis (radius, half height)."""

    kind: str  # "hull", "box" or "cylinder"
    size: np.ndarray  # hull vertices (n, 3), box half extents (3,), or (radius, half height)

    def support(self, frame: np.ndarray, direction: np.ndarray) -> float:
        """The largest `direction . x` over the solid placed at `frame`
        (`direction` of unit length)."""
        local = frame[:3, :3].T @ direction
        offset = float(direction @ frame[:3, 3])
        if self.kind == "hull":
            return offset + float(np.max(self.size @ local))
        if self.kind == "box":
            return offset + float(np.abs(local) @ self.size)
        radius, half_height = self.size
        return offset + radius * math.sqrt(max(0.0, 1.0 - local[2] * local[2])) + half_height * abs(local[2])


def _separation(result: fcl.DistanceResult, first: tuple[Solid, np.ndarray], second: tuple[Solid, np.ndarray]) -> float:
    """A certain lower bound on the distance of two solids (each with its
    frame) that FCL measured apart (`result`, with nearest points): the gap
    between them across the plane normal to the segment joining those
    points. FCL's distance itself may overshoot (its GJK stops early: by
    centimetres for bodies far apart); the gap cannot, and for bodies a
    few centimetres apart it is within a tenth of a millimetre of it."""
    direction = np.asarray(result.nearest_points[1], dtype=float) - np.asarray(result.nearest_points[0], dtype=float)
    length = float(np.linalg.norm(direction))
    if length == 0.0:
        return -math.inf
    direction /= length
    return -first[0].support(first[1], direction) - second[0].support(second[1], -direction)


@dataclass(frozen=True)
class LinkShape:
    """One convex piece of one arm link, shared by every context."""

    link_index: int  # PyBullet link index (BASE_LINK for the base)
    link_name: str
    hull: ConvexHullMesh  # vertices in the link frame
    geometry: fcl.Convex
    grown: fcl.Convex  # the hull grown by SAFETY_BAND (fast path)
    shrunk: fcl.Convex  # the hull shrunk by SAFETY_BAND (fast path)
    grown_cover: tuple[tuple[np.ndarray, float], ...]  # spheres holding `grown` (so the hull too), link frame
    solid: Solid  # the hull, for support values
    grown_solid: Solid  # the grown hull, for support values

    @property
    def bounding_radius(self) -> float:
        return self.hull.bounding_radius

    @functools.cached_property
    def cover_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """`grown_cover` as centres (k, 3) and radii (k,): the bounds of the
        shape where it stays put (the other arm's links)."""
        return np.array([centre for centre, _ in self.grown_cover]), np.array([radius for _, radius in self.grown_cover])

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
            Solid("hull", hull.vertices),
            Solid("hull", grown.vertices),
        )


def _tightest_cover(hull: ConvexHullMesh) -> tuple[tuple[np.ndarray, float], ...]:
    """The sphere cover (1 to MAX_COVER_SPHERES spheres) of least volume: a
    long link gets several small spheres, a round one a single sphere."""
    covers = [hull.sphere_cover(pieces) for pieces in range(1, MAX_COVER_SPHERES + 1)]
    return min(covers, key=lambda cover: sum(radius**3 for _, radius in cover))


def _levers(
    checker: CollisionChecker,
    hand: str,
    row_body: np.ndarray,
    links: list[int],
    covers: list[tuple[tuple[np.ndarray, float], ...]],
    row_radius: np.ndarray,
    fixed_spheres: int,
    boxes: int,
    reach: np.ndarray,
    width: int,
    fixed_count: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per table entry and arm joint, how far a turn of that joint by one
    radian can shorten the entry's distance: (entries, dof); the same per
    pair of bodies, indexed by code: (codes, dof); and the largest of any
    entry per joint (dof,).

    A point of a moving sphere lies within chain_length(joint, link) +
    |centre| + radius of the joint's axis (the lever-arm bound of
    `motion.lever_arms`, per sphere), so it moves at most that far per
    radian of the joint, and not at all for joints it does not hang from; a
    body's spheres hold it, so their largest lever bounds it. Against a
    fixed body that bounds the change of distance; for two moving ones only
    the joints that move one but not the other count (the joints above both
    move them together). Entries that are never tested get zero."""
    centres = np.array([centre for cover in covers for centre, _ in cover]).reshape(len(row_body), 3)
    chains = np.array([checker.joint_chains(hand, links[body]) for body in row_body])
    moved = ~np.isnan(chains)
    levers = np.where(moved, chains + (np.linalg.norm(centres, axis=1) + row_radius)[:, None], 0.0)
    rows, dof = levers.shape
    # Laid out as the tables: boxes x rows, then rows x (fixed spheres + rows).
    entry_levers = np.empty((len(reach), dof))
    entry_levers[: boxes * rows].reshape(boxes, rows, dof)[:] = levers
    sphere_part = entry_levers[boxes * rows :].reshape(rows, fixed_spheres + rows, dof)
    sphere_part[:, :fixed_spheres] = levers[:, None, :]
    sphere_part[:, fixed_spheres:] = _relative(levers, moved)
    entry_levers *= (reach >= 0.0)[:, None]
    # Per body (its rows are consecutive), then per code: fixed bodies, then moving ones.
    starts = np.flatnonzero(np.diff(row_body, prepend=-1))
    body_levers = np.maximum.reduceat(levers, starts, axis=0)
    code_levers = np.empty((len(covers), width, dof))
    code_levers[:, :fixed_count] = body_levers[:, None, :]
    code_levers[:, fixed_count:] = _relative(body_levers, moved[starts])
    # An entry's lever is one of its spheres' for each joint: none exceeds the largest sphere's.
    return entry_levers, code_levers.reshape(-1, dof), levers.max(axis=0)


def _relative(levers: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """Levers (n, n, dof) of each pair of n moving things (levers (n,
    dof) each, moved by the joints in `moved`) relative to each other: the
    joints that move one but not the other, with that one's lever."""
    only_first = moved[:, None, :] & ~moved[None, :, :]
    return levers[:, None, :] * only_first + levers[None, :, :] * only_first.transpose(1, 0, 2)


def _cylinder_cover(frame: np.ndarray, radius: float, half_height: float) -> tuple[tuple[np.ndarray, float], ...]:
    """Spheres holding a cylinder (centre frame `frame`, axis z): one per
    slab of equal height along the axis, as many as make the spheres about
    as wide as the cylinder (a held can between its neighbours in a tray is
    then a candidate pair only where it really comes close)."""
    pieces = max(1, math.ceil(half_height / radius))
    slab = half_height / pieces
    return tuple(
        (frame[:3, :3] @ np.array([0.0, 0.0, -half_height + (2 * k + 1) * slab]) + frame[:3, 3], math.hypot(radius, slab))
        for k in range(pieces)
    )


def _first_contact_callback(o1: fcl.CollisionObject, o2: fcl.CollisionObject, data: fcl.CollisionData) -> bool:
    """Broad-phase callback: narrow-phase test, stop at the first contact."""
    if data.done:
        return True
    fcl.collide(o1, o2, data.request, data.result)
    if data.result.is_collision:
        data.done = True
    return data.done


@dataclass(frozen=True)
class BisectionLevel:
    """The midpoints that one level of a segment's bisection order visits.

    Interval j of the level is (lo, hi) in steps; its midpoint (lo + hi) //
    2 is row first_row + j of the order. `spread[j]` is how many steps the
    other interior points of the interval are from its midpoint at most;
    `parents[j]` is the interval of the level above that it halves;
    `under[r]` is the interval of this level that row first_row + r of the
    order (this level's or a deeper one's) lies in."""

    first_row: int
    midpoints: np.ndarray
    spread: np.ndarray
    parents: np.ndarray
    under: np.ndarray


@functools.lru_cache(maxsize=1024)
def bisection_levels(steps: int) -> tuple[BisectionLevel, ...]:
    """The levels of the bisection order of the interior points 1..steps-1
    of a segment cut into `steps` steps: the midpoint first, then the
    midpoints of both halves, and so on (coarse to fine, so that a blocked
    segment is usually found after a few checks)."""
    found: list[tuple[int, list[tuple[int, int, int]]]] = []
    intervals = [(0, steps, 0)] if steps >= 2 else []
    first_row = 0
    while intervals:
        found.append((first_row, intervals))
        first_row += len(intervals)
        intervals = [
            (x, y, j)
            for j, (lo, hi, _) in enumerate(intervals)
            for x, y in ((lo, (lo + hi) // 2), ((lo + hi) // 2, hi))
            if y - x >= 2
        ]
    order = [(lo + hi) // 2 for _, level in found for lo, hi, _ in level]
    levels = []
    for first_row, level in found:
        which = np.zeros(steps + 1, dtype=int)
        for j, (lo, hi, _) in enumerate(level):
            which[lo + 1 : hi] = j
        midpoints = np.array([(lo + hi) // 2 for lo, hi, _ in level])
        spread = np.array([max(mid - lo, hi - mid) - 1 for (lo, hi, _), mid in zip(level, midpoints)])
        under = which[np.array(order[first_row:])]
        levels.append(BisectionLevel(first_row, midpoints, spread, np.array([p for _, _, p in level]), under))
    return tuple(levels)


def bisection_order(steps: int) -> list[int]:
    """The interior indices 1..steps-1 in bisection order (`bisection_levels`)."""
    return [int(k) for level in bisection_levels(steps) for k in level.midpoints]


@functools.lru_cache(maxsize=1024)
def bisection_indices(steps: int) -> np.ndarray:
    """The indices k of `bisection_order`, as one array."""
    return np.array(bisection_order(steps), dtype=int)


class _SegmentWork:
    """One segment check in progress: the configurations in bisection order,
    each one's step index, the joint differences per step, and the
    candidate pairs FCL has measured apart so far (`certified`: code ->
    (step index, how many steps either side the pair stays apart))."""

    def __init__(self, a: np.ndarray, b: np.ndarray, steps: int, code_levers: np.ndarray) -> None:
        self.indices = bisection_indices(steps)
        self.configurations = a + (self.indices / steps)[:, None] * (b - a)
        self.step = np.abs(b - a) / steps
        self.code_levers = code_levers
        self.certified: dict[int, list[tuple[int, float]]] = {}
        self._code_steps: dict[int, float] = {}

    def code_step(self, code: int) -> float:
        """How much closer the pair `code` can come per step (`_levers`)."""
        found = self._code_steps.get(code)
        if found is None:
            found = self._code_steps[code] = float(self.code_levers[code].dot(self.step))
        return found

    def open_codes(self, codes: Iterable[int], row: int) -> list[int]:
        """The pairs among `codes` not yet known to be apart at `row`."""
        k = int(self.indices[row])
        return [code for code in set(codes) if not any(abs(k - at) <= steps for at, steps in self.certified.get(code, ()))]

    def certify(self, clear: dict[int, float], row: int) -> None:
        """Pairs measured `clear[code]` apart at `row` stay apart as many
        steps either side as they cannot close the gap to CLEARANCE in."""
        k = int(self.indices[row])
        for code, distance in clear.items():
            per_step = self.code_step(code)
            steps = (distance - CLEARANCE) / per_step if per_step > 0.0 else math.inf
            if steps >= 1.0:
                self.certified.setdefault(code, []).append((k, steps))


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
        self._joint_chains: dict[tuple[str, int], np.ndarray] = {}
        self._rigid_pair_bounds: dict[tuple[int, int], float] = {}
        self._layouts: dict[Hashable, _Layout] = {}
        self._arm_bodies: dict[tuple[str, Configuration, float], tuple[FixedBody, ...]] = {}
        self._resting_bodies: dict[tuple[str, UprightPose], FixedBody] = {}
        # The tables and obstacles, fixed in every context.
        self.static_bodies = tuple(
            FixedBody(box.name, fcl.CollisionObject(geometry, fcl_transform(pose)), (), box=(np.array(pose.position), np.array(box.size) / 2.0),
                      solid=Solid("box", np.array(box.size) / 2.0), frame=pose_matrix(pose))
            for box in scene.static_boxes
            for geometry, pose in [self.box_geometries[box.name]]
        )

    def apart_pairs(self, finger_opening: float) -> frozenset[tuple[int, int]]:
        """The self-collision pairs that can never meet with the fingers at
        `finger_opening`, whatever the arm joints (kept per opening).

        Only the joints between two links move them relative to each other
        (the same for every arm: one URDF). With no arm joint between them
        (a finger and the hand's parent) their distance is one number; with
        one revolute joint between them (the wrist link and the hand) it is
        a function of that joint's angle on a full turn, sampled every 40
        degrees and, where that is not enough, every 10, 5 or 1 degree
        (APART_SAMPLES): between samples neither link can move closer by
        more than half a step times the moving side's reach from the joint.
        Distances are certain lower bounds (`_separation`). A pair whose
        lower bound exceeds APART_CLEARANCE is never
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
                if self._pair_bound(arm, kinematics, i, j, finger_opening) > APART_CLEARANCE
            )
            self._apart_pairs[finger_opening] = apart
        return apart

    def _pair_bound(self, arm: ArmModel, kinematics: ArmKinematics, i: int, j: int, finger_opening: float) -> float:
        """`_lower_distance_bound` of link shapes i and j, kept once for
        pairs that no finger joint moves (the same at every opening)."""
        if any(arm.descends_from(self.link_shapes[k].link_index, finger) for k in (i, j) for finger in arm.finger_joints):
            return _lower_distance_bound(arm, kinematics, self.link_shapes[i], self.link_shapes[j], finger_opening)
        if (i, j) not in self._rigid_pair_bounds:
            self._rigid_pair_bounds[(i, j)] = _lower_distance_bound(arm, kinematics, self.link_shapes[i], self.link_shapes[j], finger_opening)
        return self._rigid_pair_bounds[(i, j)]

    def object_centre(self, name: str, base_pose: Pose) -> Pose:
        """FCL cylinders are centred on their origin; objects on their base."""
        return base_pose * Pose((0.0, 0.0, self.object_half_heights[name]))

    def object_body(self, name: str, centre: Pose, entities: tuple[str, ...]) -> FixedBody:
        """Object `name`'s cylinder (centre frame `centre`) as a fixed body,
        bounded by the exact AABB of a cylinder of any orientation."""
        axis = centre.rotation_matrix()[:, 2]
        radius, half_height = self.object_radii[name], self.object_half_heights[name]
        half = np.abs(axis) * half_height + radius * np.sqrt(np.maximum(0.0, 1.0 - axis * axis))
        obj = fcl.CollisionObject(self.object_geometries[name], fcl_transform(centre))
        solid = Solid("cylinder", np.array([radius, half_height]))
        return FixedBody(name, obj, entities, box=(np.array(centre.position), half), solid=solid, frame=pose_matrix(centre))

    def resting_body(self, name: str, pose: UprightPose) -> FixedBody:
        """`object_body` of object `name` resting at `pose` (kept: states
        share their resting objects)."""
        key = (name, pose)
        body = self._resting_bodies.get(key)
        if body is None:
            if len(self._resting_bodies) >= RESTING_CACHE_SIZE:
                self._resting_bodies.clear()
            body = self._resting_bodies[key] = self.object_body(name, self.object_centre(name, pose.to_pose()), (name,))
        return body

    def arm_bodies(self, hand: str, q: Configuration, finger_opening: float) -> tuple[FixedBody, ...]:
        """The link shapes of arm `hand` at q as fixed bodies, bounded by
        their sphere covers (kept: the contexts of the other arm share
        them; FCL objects that stay put can be shared)."""
        key = (hand, tuple(q), finger_opening)
        bodies = self._arm_bodies.get(key)
        if bodies is None:
            frames = self.link_frames(hand, q, finger_opening)
            found = []
            for shape in self.link_shapes:
                frame = frames[shape.link_index]
                centres, radii = shape.cover_arrays
                spheres = (centres @ frame.rotation_matrix().T + np.array(frame.position), radii)
                obj = fcl.CollisionObject(shape.geometry, fcl_transform(frame))
                found.append(FixedBody(f"{hand}/{shape.link_name}", obj, (hand,), spheres=spheres, solid=shape.solid, frame=pose_matrix(frame)))
            if len(self._arm_bodies) >= CONTEXT_CACHE_SIZE:
                self._arm_bodies.clear()
            bodies = self._arm_bodies[key] = tuple(found)
        return bodies

    def layout(self, key: Hashable, build: Callable[[], _Layout]) -> _Layout:
        """The bounding-table layout for `key` (kept: contexts of the same
        hand, finger opening, held object and kinds of fixed bodies share
        one), built by `build` the first time."""
        layout = self._layouts.get(key)
        if layout is None:
            if len(self._layouts) >= LAYOUT_CACHE_SIZE:
                self._layouts.clear()
            layout = self._layouts[key] = build()
        return layout

    def joint_chains(self, hand: str, link: int) -> np.ndarray:
        """For each arm joint, the summed origin offsets from it out to
        `link` (`ArmModel.chain_length`), NaN for joints that do not move
        the link (kept per hand and link)."""
        key = (hand, link)
        chains = self._joint_chains.get(key)
        if chains is None:
            arm = self.world.arms[hand]
            chains = np.array([
                arm.chain_length(joint, link) if link != BASE_LINK and arm.descends_from(link, joint) else math.nan
                for joint in arm.arm_joints
            ])
            self._joint_chains[key] = chains
        return chains

    def _self_collision_pairs(self) -> tuple[tuple[int, int], ...]:
        """Pairs of link-shape indices to test against each other.

        Adjacent links (parent and child) always touch at the joint, and
        pairs touching at the home configuration are taken as designed to
        touch (as MoveIt's setup assistant does); every other pair is tested.
        """
        first_arm = next(iter(self.world.arms.values()))
        parent = _shaped_parents(first_arm, {shape.link_index for shape in self.link_shapes})
        frames = self.link_frames(first_arm.hand, first_arm.home, self.world.finger_open)
        objects = [fcl.CollisionObject(shape.geometry, fcl_transform(frames[shape.link_index])) for shape in self.link_shapes]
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
            context = self.new_context(state, hand)
            self._contexts[key] = context
            if len(self._contexts) > CONTEXT_CACHE_SIZE:
                self._contexts.popitem(last=False)
        else:
            self._contexts.move_to_end(key)
        return context

    def new_context(self, state: GeometricState, hand: str) -> ArmCollisionContext:
        """A context for `context` to keep (a subclass may make its own kind)."""
        return ArmCollisionContext(self, state, hand)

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
    # The shape and where it is, for certain distance bounds (`_separation`).
    solid: Solid | None = None
    frame: np.ndarray | None = None


class _MovingBodies:
    """The fast path's FCL objects for the moving bodies (the arm's link
    shapes, then the held object), grown and shrunk by SAFETY_BAND, built
    once and moved in place, each only when a candidate pair needs it."""

    GROWN, SHRUNK = 0, 1

    def __init__(self, geometries: list[tuple[fcl.CollisionGeometry, fcl.CollisionGeometry]], links: list[int], held: np.ndarray | None,
                 solids: list[Solid]) -> None:
        self.geometries = geometries
        # The grown shapes, for support values (`_separation`), each for the
        # grown FCL geometry it was made for (a subclass that puts another
        # geometry in its place gets no certain distances for that body).
        self._solids = [(pair[0], solid) for pair, solid in zip(geometries, solids)]
        self.objects: list[list[fcl.CollisionObject | None]] = [[None, None] for _ in geometries]  # made on first use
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
        if obj is None:
            obj = self.objects[body][kind] = fcl.CollisionObject(self.geometries[body][kind], fcl.Transform())
        if (body, kind) not in self.placed:
            frame = self.frame(body, frames)
            obj.setRotation(frame[:3, :3])
            obj.setTranslation(frame[:3, 3])
            self.placed.add((body, kind))
        return obj

    def solid(self, body: int) -> Solid | None:
        """The body's grown shape for support values, if known."""
        geometry, solid = self._solids[body]
        return solid if self.geometries[body][0] is geometry else None

    def frame(self, body: int, frames: np.ndarray) -> np.ndarray:
        """Where the body is for `frames`: its link frame, or the held
        object's centre frame."""
        frame = frames[self.links[body]]
        if self.held is not None and body == len(self.objects) - 1:
            frame = frame.dot(self.held)
        return frame


@dataclass(frozen=True)
class _Layout:
    """The bounding tables of `ArmCollisionContext` without the positions of
    the fixed bodies (see `ArmCollisionContext._build_fast_path`): what the
    rows (moving spheres) and entries are, the distances below which an
    entry's bounds may meet, the codes, and the levers."""

    row_body: np.ndarray  # (rows,) the moving body of each sphere
    row_centres: np.ndarray  # (4, rows) sphere centres in their link frames, and 1
    row_points: np.ndarray  # (rows, 4) the same, row by row
    slots: np.ndarray  # (rows,) each sphere's link frame in the frames array
    pick: np.ndarray  # (3, rows) flat indices of the centres in frames (4 (links + 1), 4) @ row_centres
    width: int  # codes: body * width + target
    fixed_count: int
    reach: np.ndarray  # (entries,) distance below which the bounds may meet; -1: never tested
    limits: np.ndarray  # (entries,) its square; -1: never tested
    codes: np.ndarray  # (entries,)
    entry_row: np.ndarray  # (entries,) the moving sphere
    entry_target: np.ndarray  # (entries,) the point measured to: a moving sphere, or rows + a fixed point
    entry_slot: np.ndarray  # (entries,) the moving sphere's link frame in the frames array
    entry_point: np.ndarray  # (entries, 4) its centre in that frame, and 1
    entry_levers: np.ndarray  # (entries, dof), see `_levers`
    code_levers: np.ndarray  # (codes, dof)
    largest_levers: np.ndarray  # (dof,) the largest entry lever of each joint
    as_column: np.ndarray  # (5, 5): (c, 1, |c|^2) -> (-2c, |c|^2, 1)

    @staticmethod
    def build(context: ArmCollisionContext, links: list[int], covers: list[tuple[tuple[np.ndarray, float], ...]]) -> _Layout:
        checker = context.checker
        body_count, fixed_count = len(covers), len(context.fixed)
        width = fixed_count + body_count
        row_body = np.array([body for body, cover in enumerate(covers) for _ in cover], dtype=int)
        row_radius = np.array([radius for cover in covers for _, radius in cover]) + BOUND_PAD
        rows = len(row_body)
        # The sphere centres (3, rows) are entries of one product: all link
        # frames stacked (4 * (links + 1), 4) times the centres in their
        # link frames (4, rows); `pick` (flat indices) selects them.
        row_centres = np.ones((4, rows))
        row_centres[:3] = np.array([centre for cover in covers for centre, _ in cover]).T
        slots = np.array([links[body] for body in row_body], dtype=int) % (context.kinematics.chain.link_count + 1)
        box_target = np.array([f for f, body in enumerate(context.fixed) if body.box is not None], dtype=int)
        spheres = [(f, body.spheres[1]) for f, body in enumerate(context.fixed) if body.spheres is not None]
        sphere_target = np.array([f for f, radii in spheres for _ in radii], dtype=int)
        sphere_radius = np.concatenate([radii for _, radii in spheres] + [np.zeros(0)])
        boxes, fixed_spheres = len(box_target), len(sphere_target)
        checked = np.zeros((body_count, body_count), dtype=bool)
        apart = checker.apart_pairs(context.finger_opening)
        for i, j in checker.self_collision_pairs:
            checked[i, j] = (i, j) not in apart
        if context.held is not None:
            checked[context.held_against_links, body_count - 1] = True
        moving_checked = checked[row_body[:, None], row_body[None, :]]
        # Moving spheres x fixed boxes (boxes, rows), then moving spheres x
        # (fixed spheres, then the moving spheres themselves) (rows,
        # spheres + rows); moving pairs that are not checked get -1.
        sphere_reach = np.concatenate(
            [
                row_radius[:, None] + sphere_radius[None, :],
                np.where(moving_checked, row_radius[:, None] + row_radius[None, :], -1.0),
            ],
            axis=1,
        )
        box_codes = box_target[:, None] + row_body[None, :] * width
        sphere_codes = np.concatenate(
            [row_body[:, None] * width + sphere_target[None, :], row_body[:, None] * width + fixed_count + row_body[None, :]],
            axis=1,
        )
        reach = np.concatenate([np.broadcast_to(row_radius[None, :], box_codes.shape).ravel(), sphere_reach.ravel()])
        # The same entries one by one: the moving sphere and the point it is
        # measured to, an index into the moving sphere centres followed by
        # the box centres and the fixed sphere centres.
        sphere_columns = np.concatenate([rows + boxes + np.arange(fixed_spheres), np.arange(rows)])
        as_column = np.zeros((5, 5))
        as_column[[0, 1, 2], [0, 1, 2]] = -2.0
        as_column[4, 3] = 1.0
        as_column[3, 4] = 1.0
        entry_levers, code_levers, largest_levers = _levers(
            checker, context.hand, row_body, links, covers, row_radius, fixed_spheres, boxes, reach, width, fixed_count
        )
        entry_row = np.concatenate([np.tile(np.arange(rows), boxes), np.repeat(np.arange(rows), fixed_spheres + rows)])
        return _Layout(
            row_body=row_body,
            row_centres=row_centres,
            row_points=row_centres.T.copy(),
            slots=slots,
            pick=(4 * slots[None, :] + np.arange(3)[:, None]) * rows + np.arange(rows)[None, :],
            width=width,
            fixed_count=fixed_count,
            reach=reach,
            limits=np.where(reach >= 0.0, reach**2, -1.0),
            codes=np.concatenate([box_codes.ravel(), sphere_codes.ravel()]),
            entry_row=entry_row,
            entry_target=np.concatenate([np.repeat(rows + np.arange(boxes), rows), np.tile(sphere_columns, rows)]),
            entry_slot=slots[entry_row],
            entry_point=row_centres.T[entry_row],
            entry_levers=entry_levers,
            code_levers=code_levers,
            largest_levers=largest_levers,
            as_column=as_column,
        )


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
        self.fixed: list[FixedBody] = list(checker.static_bodies)
        for name, placement in state.resting_objects():
            self.fixed.append(checker.resting_body(name, placement))
        for other in world.hands:
            if other != hand:
                self._add_other_arm(state, other)
        self.fixed_objects = [body.obj for body in self.fixed]
        self.fixed_names = [body.name for body in self.fixed]
        self._build_fast_path()
        self._reference_managers: tuple[fcl.DynamicAABBTreeCollisionManager, fcl.DynamicAABBTreeCollisionManager] | None = None
        self._request = fcl.CollisionRequest()
        self._result = fcl.CollisionResult()
        self._segments: dict[tuple[bytes, bytes, int], tuple[int, np.ndarray] | None] = {}
        self._verdicts: dict[tuple[float, ...], bool] = {}
        self._distance_request = fcl.DistanceRequest(enable_nearest_points=True)

    def _object_centre(self, name: str, base_pose: Pose) -> Pose:
        return self.checker.object_centre(name, base_pose)

    def _add_other_arm(self, state: GeometricState, other: str) -> None:
        checker = self.checker
        self.fixed.extend(checker.arm_bodies(other, state.arm(other), checker.finger_opening(state, other)))
        held_name = state.held_object(other)
        if held_name is not None:
            placement = state.placement(held_name)
            assert isinstance(placement, HeldPlacement)
            tcp = checker.world.tcp_pose(other, state.arm(other))
            self.fixed.append(checker.object_body(held_name, self._object_centre(held_name, placement.object_pose(tcp)), (other, held_name)))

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
        body's index or len(fixed) + the other moving body's. All of that
        but where the fixed bodies are is a `_Layout`, which contexts with
        the same moving bodies and the same kinds of fixed bodies share.
        """
        checker = self.checker
        shapes = checker.link_shapes
        links = [shape.link_index for shape in shapes]
        covers = [shape.grown_cover for shape in shapes]
        geometries = [(shape.grown, shape.shrunk) for shape in shapes]
        held_in_tcp = None
        held_key = None
        if self.held is not None:
            name, placement, _ = self.held
            # The held cylinder's centre frame in the TCP frame.
            held_in_tcp = pose_matrix(placement.tcp_in_object.inverse() * Pose((0.0, 0.0, checker.object_half_heights[name])))
            radius, half_height = checker.object_radii[name], checker.object_half_heights[name]
            links.append(checker.world.arms[self.hand].tcp_link)
            covers.append(_cylinder_cover(held_in_tcp, radius + SAFETY_BAND, half_height + SAFETY_BAND))
            geometries.append(
                (
                    fcl.Cylinder(radius + SAFETY_BAND, 2.0 * (half_height + SAFETY_BAND)),
                    fcl.Cylinder(radius - SAFETY_BAND, 2.0 * (half_height - SAFETY_BAND)),
                )
            )
            held_key = (name, placement.tcp_in_object)
        solids = [shape.grown_solid for shape in shapes]
        if self.held is not None:
            solids.append(Solid("cylinder", np.array([radius + SAFETY_BAND, half_height + SAFETY_BAND])))
        self._moving = _MovingBodies(geometries, links, held_in_tcp, solids)
        kinds = tuple(None if body.spheres is None else tuple(body.spheres[1].tolist()) for body in self.fixed)
        layout = checker.layout((self.hand, self.finger_opening, held_key, kinds), lambda: _Layout.build(self, links, covers))
        self._width, self._fixed_count = layout.width, layout.fixed_count
        self._row_centres, self._pick, self._row_slots = layout.row_centres, layout.pick, layout.slots
        self._row_points = layout.row_points
        self._reach, self._limits, self._codes = layout.reach, layout.limits, layout.codes
        self._entry_row, self._entry_target = layout.entry_row, layout.entry_target
        self._entry_slot, self._entry_point = layout.entry_slot, layout.entry_point
        self._entry_levers, self._code_levers = layout.entry_levers, layout.code_levers
        self._largest_levers = layout.largest_levers
        self._as_column = layout.as_column
        rows = len(layout.row_body)
        # Where the fixed bodies are: box centres and half extents laid out
        # (3, boxes, rows) so that each numpy call runs over one contiguous
        # block, and the fixed spheres' column vectors (-2p, |p|^2, 1), then
        # the moving spheres' (written for each configuration), so that one
        # product gives |c - p|^2 = (c, 1, |c|^2) . (-2p, |p|^2, 1).
        box_centre = np.array([body.box[0] for body in self.fixed if body.box is not None]).reshape(-1, 3)
        box_half = np.array([body.box[1] for body in self.fixed if body.box is not None]).reshape(-1, 3)
        sphere_centre = np.concatenate([body.spheres[0] for body in self.fixed if body.spheres is not None] + [np.zeros((0, 3))])
        self._box_centres = box_centre.T[:, :, None].copy()  # (3, boxes, 1)
        self._box_half = np.ascontiguousarray(np.broadcast_to(box_half.T[:, :, None], (3, len(box_half), rows)))
        self._columns = np.zeros((len(sphere_centre) + rows, 5))
        self._columns[: len(sphere_centre), :3] = -2.0 * sphere_centre
        self._columns[: len(sphere_centre), 3] = np.sum(sphere_centre**2, axis=1)
        self._columns[: len(sphere_centre), 4] = 1.0
        self._moving_columns = self._columns[len(sphere_centre) :]
        # The points entries are measured to, after the moving spheres
        # (`_entry_target`), and the half extents of the box around each.
        self._targets = np.concatenate([box_centre, sphere_centre])
        self._target_points = np.concatenate([np.zeros((rows, 3)), self._targets])
        self._target_half = np.zeros((rows + len(self._targets), 3))
        self._target_half[rows : rows + len(box_half)] = box_half
        # Scratch buffers of `_fill_distances`.
        self._distances = np.empty(len(self._limits))
        self._box_distance = self._distances[: len(box_half) * rows].reshape(len(box_half), rows)
        self._sphere_distance = self._distances[len(box_half) * rows :].reshape(rows, -1)
        self._rows = np.ones((5, rows))  # (c, 1, |c|^2) per moving sphere
        self._ones = np.ones(3)

    def _fill_distances(self, frames: np.ndarray) -> np.ndarray:
        """Squared distances of every table entry for the link frames
        (links + 1, 4, 4) of one configuration, into `_distances`: about
        fifteen numpy calls on small arrays into preallocated buffers, whose
        fixed cost per call is what counts here."""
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
        return self._distances

    def _candidates(self, frames: np.ndarray) -> list[int]:
        """Codes of the body pairs whose bounds meet, for the link frames
        (links + 1, 4, 4) of one configuration (with repeats)."""
        return self._codes[self._fill_distances(frames) <= self._limits].tolist()

    def _collide(self, a: fcl.CollisionObject, b: fcl.CollisionObject) -> bool:
        """One narrow-phase test, reusing one request and result."""
        result = self._result
        fcl.collide(a, b, self._request, result)
        if result.is_collision:
            result.is_collision = False
            result.contacts.clear()
            return True
        return False

    def _decide(self, frames: np.ndarray, codes: list[int], clearances: dict[int, float] | None = None) -> bool | None:
        """True/False where certain (see the module docstring), None when a
        candidate pair lies within SAFETY_BAND of contact. Moving bodies
        meet grown against grown and shrunk against shrunk, fixed bodies
        as they are: either way the verdict holds for shifts of the shapes
        up to the band.

        With `clearances`, each pair's distance is measured first (grown as
        above, a certain lower bound: `_separation`): a pair farther apart
        than CLEARANCE is not in contact and its distance is recorded there,
        for `segment_collision` to rule the pair out nearby; the others are
        tested as without."""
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
            own = moving.get(body, grown, frames)
            second = self._solid(target, frames) if clearances is not None else None
            first = self._solid(self._fixed_count + body, frames) if second is not None else None
            if first is not None and second is not None:  # a body without a support function (a mesh) has no certain bound
                result = fcl.DistanceResult()
                if fcl.distance(own, other, self._distance_request, result) > CLEARANCE:
                    gap = _separation(result, first, second)
                    if gap > CLEARANCE:
                        clearances[code] = gap
                        continue
            if self._collide(own, other):
                if other_shrunk is None:
                    other_shrunk = moving.get(target - self._fixed_count, shrunk, frames)
                if self._collide(moving.get(body, shrunk, frames), other_shrunk):
                    return True
                unsure = True
        return None if unsure else False

    def _solid(self, target: int, frames: np.ndarray) -> tuple[Solid, np.ndarray] | None:
        """The solid of a pair's second body (a fixed body, or a grown
        moving one placed for `frames`) and its frame; None for a body
        that has none (a mesh: its distance is not bounded here)."""
        if target < self._fixed_count:
            body = self.fixed[target]
            if body.solid is None or body.frame is None:
                return None
            return body.solid, body.frame
        moving = target - self._fixed_count
        solid = self._moving.solid(moving)
        return None if solid is None else (solid, self._moving.frame(moving, frames))

    def in_collision(self, q: Configuration) -> bool:
        """Whether the arm at q collides: the reference's answer, computed
        without PyBullet unless a pair is within SAFETY_BAND of contact.
        Answers are kept (VERDICT_CACHE_SIZE): planners ask about the same
        configurations again (path ends, tree roots, IK answers)."""
        key = tuple(q)
        verdict = self._verdicts.get(key)
        if verdict is None:
            frames = self.kinematics.link_frames(q, self.finger_opening)
            verdict = self._decide(frames, self._candidates(frames))
            if verdict is None:
                verdict = self.in_collision_reference(q)
            if len(self._verdicts) >= VERDICT_CACHE_SIZE:
                self._verdicts.clear()
            self._verdicts[key] = verdict
        return verdict

    def segment_collision(self, a: np.ndarray, b: np.ndarray, steps: int) -> tuple[int, np.ndarray] | None:
        """The first interior configuration a + k / steps * (b - a), in
        bisection order (`bisection_order`), at which the arm collides (as
        `in_collision` says): its position in that order and itself; None
        if there is none.

        The order visits the midpoints of ever smaller intervals, level by
        level. Every configuration inside an interval is within (half its
        width) / steps * |b - a| of the interval's midpoint joint by joint,
        so no point of the arm is farther from where it is there than the
        entry levers (`_levers`) allow: an entry whose bounds are apart by
        more than that at the midpoint is apart everywhere inside, and an
        interval with no entry left holds no collision. So the midpoint is
        tested against every entry, and then level by level only the entries
        that an interval above left, only at the midpoints of the intervals
        still in question, until what is left is small enough
        (FLAT_WORK) to test at every configuration still in question at
        once. The narrow phase runs on the configurations whose bounds meet,
        in order, until the first collision. The answers are kept
        (SEGMENT_CACHE_SIZE): planners ask about the same segment again.
        """
        key = (a.tobytes(), b.tobytes(), steps)
        if key not in self._segments:
            if len(self._segments) >= SEGMENT_CACHE_SIZE:
                self._segments.clear()
            self._segments[key] = self._segment_collision(a, b, steps)
        return self._segments[key]

    def _segment_collision(self, a: np.ndarray, b: np.ndarray, steps: int) -> tuple[int, np.ndarray] | None:
        """`segment_collision`, computed."""
        levels = bisection_levels(steps)
        if not levels:
            return None
        work = _SegmentWork(a, b, steps, self._code_levers)
        first = work.configurations[0]
        frames = self.kinematics.link_frames(first, self.finger_opening)
        distances = self._fill_distances(frames)
        # Measuring distances pays where they can rule pairs out over many
        # configurations, not on a short segment.
        clear: dict[int, float] | None = {} if steps > MEASURE_ROWS else None
        if self._verdict(frames, self._codes[distances <= self._limits].tolist(), first, clear):
            return 0, first
        if clear:
            work.certify(clear, 0)
        # The entries whose bounds may meet somewhere on the segment, and how
        # much closer each one's can come per step (`per_step`). No entry's
        # come closer faster than the largest levers allow: that rules most
        # out before their own levers are looked at. Entries never tested
        # have a negative reach, and zero levers.
        root_spread = levels[0].spread[0]
        reach = self._reach + root_spread * self._largest_levers.dot(work.step) + BOUND_PAD
        entries = np.flatnonzero(distances <= reach * np.abs(reach))
        per_step = self._entry_levers[entries].dot(work.step)
        reach = self._reach[entries] + root_spread * per_step + BOUND_PAD
        keep = distances[entries] <= reach * np.abs(reach)
        entries, per_step = entries[keep], per_step[keep]
        alive = np.ones(1, dtype=bool)  # which intervals of the level above are still in question
        depth = 1
        while depth < len(levels):
            if entries.size == 0:
                return None
            above = levels[depth - 1]
            first_row = levels[depth].first_row
            rows = first_row + np.flatnonzero(alive[above.under[first_row - above.first_row :]])
            deepest = min(depth + PASS_LEVELS, len(levels)) - 1
            if rows.size * entries.size <= FLAT_WORK or deepest == len(levels) - 1:
                hit, _ = self._first_hit(work, rows, entries)
                return None if hit is None else (hit, work.configurations[hit])
            # This pass: the levels down to `deepest`; the intervals of that
            # level still in question are the last of its rows.
            level = levels[deepest]
            rows = rows[rows < level.first_row + len(level.midpoints)]
            intervals = np.flatnonzero(alive[above.under[level.first_row - above.first_row : level.first_row - above.first_row + len(level.midpoints)]])
            clearances: dict[int, dict[int, float]] = {}
            hit, squares = self._first_hit(work, rows, entries, clearances)
            if hit is not None:
                return hit, work.configurations[hit]
            offset = len(rows) - len(intervals)
            reach = self._reach[entries] + level.spread[intervals][:, None] * per_step + BOUND_PAD
            open_ = squares[offset:] <= reach * reach
            # A candidate pair farther apart at the midpoint than it can
            # come closer within the interval is apart all over it.
            for i, clear in clearances.items():
                if i < offset:
                    continue
                spread = level.spread[intervals[i - offset]]
                apart = [code for code, distance in clear.items() if distance - spread * work.code_step(code) > CLEARANCE]
                if apart:
                    open_[i - offset] &= ~np.isin(self._codes[entries], apart)
            alive = np.zeros(len(level.midpoints), dtype=bool)
            alive[intervals[open_.any(axis=1)]] = True
            keep = open_.any(axis=0)
            entries, per_step = entries[keep], per_step[keep]
            depth = deepest + 1
        return None

    def _first_hit(
        self, work: _SegmentWork, rows: np.ndarray, entries: np.ndarray, clearances: dict[int, dict[int, float]] | None = None
    ) -> tuple[int | None, np.ndarray]:
        """The first of `rows` (ascending) of the segment's configurations in
        collision, testing only `entries` of the bounding tables, and the
        squared distances of those entries (rows, entries). The narrow
        phase skips the candidate pairs already measured apart nearby and
        measures the others' distances (`_decide`), which rule them out
        nearby in turn (`_SegmentWork.certify`); with `clearances` they are
        kept there too, per position in `rows`."""
        frames = self.kinematics.link_frames(work.configurations[rows], self.finger_opening)
        if len(entries) > FULL_TABLE_ENTRIES:
            # Many entries: the whole table row by row costs less.
            squares = np.empty((len(rows), len(entries)))
            for i in range(len(rows)):
                squares[i] = self._fill_distances(frames[i])[entries]
        else:
            squares = self._entry_squares(frames, entries)
        near = squares <= self._limits[entries]
        codes = self._codes[entries]
        measure = clearances is not None or len(rows) > MEASURE_ROWS
        for i in np.flatnonzero(near.any(axis=1)).tolist():
            row = int(rows[i])
            open_codes = work.open_codes(codes[near[i]].tolist(), row)
            if not open_codes:
                continue
            clear = (clearances.setdefault(i, {}) if clearances is not None else {}) if measure else None
            if self._verdict(frames[i], open_codes, work.configurations[row], clear):
                return row, squares
            if clear:
                work.certify(clear, row)
        return None, squares

    def _entry_squares(self, frames: np.ndarray, entries: np.ndarray) -> np.ndarray:
        """The squared distances (rows, entries) of `entries` for link frames
        (rows, links + 1, 4, 4), entry by entry: the centre of each entry's
        moving sphere, less the point it is measured to (a fixed point, or
        another moving sphere's centre), then the box around that point."""
        gap = (frames[:, self._entry_slot[entries], :3, :] * self._entry_point[entries][None, :, None, :]).sum(axis=3)
        to_points = self._entry_target[entries]
        gap -= self._target_points[to_points]
        others = np.flatnonzero(to_points < len(self._row_points))
        if others.size:
            rows = to_points[others]
            gap[:, others] -= (frames[:, self._row_slots[rows], :3, :] * self._row_points[rows][None, :, None, :]).sum(axis=3)
        np.abs(gap, out=gap)
        gap -= self._target_half[to_points]
        np.maximum(gap, 0.0, out=gap)
        np.square(gap, out=gap)
        return gap.sum(axis=2)

    def _verdict(self, frames: np.ndarray, codes: list[int], q: np.ndarray, clearances: dict[int, float] | None = None) -> bool:
        """`_decide`, and the reference where it is unsure."""
        verdict = self._decide(frames, codes, clearances)
        if verdict is None:
            return self.in_collision_reference(tuple(q.tolist()))
        return verdict

    def is_valid(self, q: Configuration) -> bool:
        return not self.in_collision(q)

    # -- the reference: PyBullet link frames, FCL broad phase ------------------

    @functools.cached_property
    def link_objects(self) -> list[fcl.CollisionObject]:
        """The reference's FCL objects of this arm's link shapes (built on
        first use: most contexts never need the reference)."""
        return [fcl.CollisionObject(shape.geometry, fcl.Transform()) for shape in self.checker.link_shapes]

    def place_moving(self, q: Configuration) -> dict[int, Pose]:
        """Move the reference's FCL bodies (and the held object) to
        configuration q, with PyBullet's link frames."""
        frames = self.checker.link_frames(self.hand, q, self.finger_opening)
        for shape, obj in zip(self.checker.link_shapes, self.link_objects):
            obj.setTransform(fcl_transform(frames[shape.link_index]))
        if self.held is not None:
            name, placement, obj = self.held
            tcp_link = self.checker.world.arms[self.hand].tcp_link
            obj.setTransform(fcl_transform(self._object_centre(name, placement.object_pose(frames[tcp_link]))))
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

    def colliding_candidates(self, q: Configuration) -> list[tuple[str, str]]:
        """The same pairs as `colliding_pairs` (in another order), testing
        only the fast path's candidates at q with the reference's placement:
        a pair in contact there is a candidate (its grown bounds meet), so
        no other pair can be in contact."""
        self.place_moving(q)
        moving = len(self.checker.link_shapes)
        named = [(name, obj) for name, obj in zip(self.link_names, self.link_objects)]
        if self.held is not None:
            named.append((self.held[0], self.held[2]))
        request = fcl.CollisionRequest()
        found = []
        for code in sorted(set(self._candidates(self.kinematics.link_frames(q, self.finger_opening)))):
            body, target = divmod(code, self._width)
            if target < self._fixed_count:
                other_name, other = self.fixed[target].name, self.fixed[target].obj
            else:
                other_name, other = named[target - self._fixed_count]
            result = fcl.CollisionResult()
            fcl.collide(named[body][1], other, request, result)
            if result.is_collision:
                if target - self._fixed_count == moving:  # as `_self_collision` names it: the held object first
                    found.append((other_name, named[body][0]))
                else:
                    found.append((named[body][0], other_name))
        return found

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
        for moving_name, other_name in self.colliding_candidates(q):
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
    sampled coarsely (APART_SAMPLES[0]); only the stretches of it whose
    bound is not enough are sampled more finely, down to the last
    resolution. Between two samples the distance is at least the smaller
    of theirs less half the gap times the turning side's reach."""
    joints = [j for j in _joints_between(arm, a.link_index, b.link_index) if j in arm.arm_joints]
    if len(joints) > 1:
        return -math.inf
    objects = [fcl.CollisionObject(shape.geometry, fcl.Transform()) for shape in (a, b)]
    home = np.array(arm.home)
    if not joints:
        return float(_distances(objects, (a, b), kinematics.link_frames(home[None, :], finger_opening))[0])
    joint = joints[0]
    # The side beyond the joint turns about its axis through the joint
    # link's origin: no point of it moves faster than its distance from it.
    frames = kinematics.link_frames(home, finger_opening)
    moving = a if arm.descends_from(a.link_index, joint) else b
    frame = frames[moving.link_index]
    points = moving.hull.vertices @ frame[:3, :3].T + frame[:3, 3]
    reach = float(np.max(np.linalg.norm(points - frames[joint][:3, 3], axis=1)))
    column = arm.arm_joints.index(joint)

    def measure(angles: np.ndarray) -> np.ndarray:
        configurations = np.repeat(home[None, :], len(angles), axis=0)
        configurations[:, column] = angles
        return _distances(objects, (a, b), kinematics.link_frames(configurations, finger_opening))

    def bound(stretch: tuple[float, float, float, float]) -> float:
        _, width, left, right = stretch
        return min(left, right) - reach * width / 2.0

    starts = np.linspace(-math.pi, math.pi, APART_SAMPLES[0], endpoint=False)
    measured = measure(starts)
    # Stretches of the turn: (start, width, distance at the start, at the end).
    width = 2.0 * math.pi / APART_SAMPLES[0]
    stretches = [(start, width, left, right) for start, left, right in zip(starts.tolist(), measured.tolist(), np.roll(measured, -1).tolist())]
    for finer in APART_SAMPLES[1:]:
        if min(min(left, right) for _, _, left, right in stretches) <= APART_CLEARANCE:
            break  # a sample is (nearly) in contact: not apart
        open_ = [stretch for stretch in stretches if bound(stretch) <= APART_CLEARANCE]
        if not open_:
            break
        pieces = round(open_[0][1] / (2.0 * math.pi / finer))
        inner = np.array([start + k * width / pieces for start, width, _, _ in open_ for k in range(1, pieces)])
        inner_measured = measure(inner).reshape(len(open_), pieces - 1).tolist()
        stretches = [stretch for stretch in stretches if bound(stretch) > APART_CLEARANCE]
        for (start, width, left, right), between in zip(open_, inner_measured):
            ends = [left] + between + [right]
            stretches += [(start + k * width / pieces, width / pieces, ends[k], ends[k + 1]) for k in range(pieces)]
    return min(bound(stretch) for stretch in stretches)


def _distances(objects: list[fcl.CollisionObject], shapes: tuple[LinkShape, LinkShape], frames: np.ndarray) -> np.ndarray:
    """Certain lower bounds (`_separation`) on the distance between two link
    shapes for each of a batch of link frames (n, links + 1, 4, 4); -inf
    where they touch."""
    found = np.empty(len(frames))
    request = fcl.DistanceRequest(enable_nearest_points=True)
    for k, configuration in enumerate(frames):
        for obj, shape in zip(objects, shapes):
            obj.setRotation(configuration[shape.link_index][:3, :3])
            obj.setTranslation(configuration[shape.link_index][:3, 3])
        result = fcl.DistanceResult()
        if fcl.distance(objects[0], objects[1], request, result) <= 0.0:
            found[k] = -math.inf
        else:
            placed = [(shape.solid, configuration[shape.link_index]) for shape in shapes]
            found[k] = _separation(result, placed[0], placed[1])
    return found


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
