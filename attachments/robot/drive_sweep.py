"""Which body the driving robot meets first, swept one body at a time and kept per body.

A drive between stations is checked at every pose of its corridor (`driving`): the hull
of the arms at home and what they hold against every fixed body and resting object, and
each arm's base column against the tables.  The search asks this for every sample of
every action that drives, in states that mostly differ in one object.  Sweeping the whole
scene at once (one FCL manager per state, as before) redid the work for the bodies that
had not moved: on the RA-L problem 4, 1687 sweeps of 27 ms each, 12 % of a profiled run.

So each body is swept alone, and its first hits are kept by what decides them: the
drive's two stations, what the robot carries, and the body and its pose.  A box test
first (the robot's reach round the base's centre against the body's bounding box) leaves
FCL only the poses near the body.  The answer is the one of the scene-wide sweep: the
earliest pose with a contact, at that pose the hull before the columns, and among the
bodies hit the first in the scene's order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import fcl
import numpy as np

SWEEP_MEMO_SIZE = 1 << 16
T = TypeVar("T")


@dataclass(frozen=True)
class MovingShape:
    """A shape carried by the base (in the base's frame) and what bounds it: its points'
    largest distance from the base's vertical axis, and its lowest and highest z.  A
    column's `centre` is its axis in the base frame (radius `radius` round it); the hull's
    is (0, 0)."""

    geometry: fcl.CollisionGeometry
    centre: tuple[float, float]
    radius: float
    z_range: tuple[float, float]


@dataclass(frozen=True)
class Body:
    """A fixed body or resting object, placed: its name, its FCL object and its bounding box."""

    name: str
    obj: fcl.CollisionObject
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]


def bounding_shape(points: np.ndarray, geometry: fcl.CollisionGeometry,
                   centre: tuple[float, float] = (0.0, 0.0)) -> MovingShape:
    """The shape of `geometry`, whose points (in the base frame) are `points`."""
    radius = float(np.max(np.hypot(points[:, 0] - centre[0], points[:, 1] - centre[1])))
    return MovingShape(geometry, centre, radius, (float(points[:, 2].min()), float(points[:, 2].max())))


# A body as the sweep asks for it: its name, what places it (its pose), whether the columns
# are checked against it, and how to build it (only when its hits are not kept).
Placed = tuple[str, object, bool, Callable[[], "Body"]]


def placed_body(name: str, geometry: fcl.CollisionGeometry, transform: fcl.Transform,
                world_points: np.ndarray) -> Body:
    lower, upper = world_points.min(axis=0), world_points.max(axis=0)
    return Body(name, fcl.CollisionObject(geometry, transform), tuple(map(float, lower)), tuple(map(float, upper)))


class DriveSweeps:
    """First hits per (drive, carried load, body, pose), shared by a scene's workcells, and
    what they are computed from: each drive's poses, the robot's shapes per load, the
    bodies placed."""

    def __init__(self) -> None:
        self._hits: dict[tuple[object, ...], tuple[int | None, ...]] = {}
        self._kept: dict[tuple[object, ...], object] = {}

    def kept(self, key: tuple[object, ...], compute: Callable[[], T]) -> T:
        """`compute()`, once per key (the drive's poses, the robot's shapes, a placed body)."""
        if key not in self._kept:
            if len(self._kept) >= SWEEP_MEMO_SIZE:
                self._kept.clear()
            self._kept[key] = compute()
        return self._kept[key]  # type: ignore[return-value]

    def first_hit(self, drive: tuple[object, ...], poses: np.ndarray, transforms: Sequence[fcl.Transform],
                  shapes: Sequence[MovingShape], bodies: Sequence[Placed]) -> str | None:
        """The first body met along the poses (module docstring), or None.

        `shapes` are the hull, then the columns; `bodies` are in the scene's order;
        `drive` names the path and what the robot carries."""
        best: tuple[int, int, int] | None = None
        found = None
        for order, (name, placed, against_columns, body) in enumerate(bodies):
            key = (drive, name, placed)
            hits = self._hits.get(key)
            if hits is None:
                if len(self._hits) >= SWEEP_MEMO_SIZE:
                    self._hits.clear()
                hits = self._hits[key] = tuple(
                    _first_contact(shape, body(), poses, transforms) if group == 0 or against_columns else None
                    for group, shape in enumerate(shapes))
            for group, hit in enumerate(hits):
                if hit is not None and (best is None or (hit, group, order) < best):
                    best, found = (hit, group, order), name
        return found


def _first_contact(shape: MovingShape, body: Body, poses: np.ndarray, transforms: Sequence[fcl.Transform]) -> int | None:
    """The first pose index at which `shape` touches `body`, or None: FCL only at the
    poses the box test leaves."""
    if shape.z_range[1] < body.lower[2] or shape.z_range[0] > body.upper[2]:
        return None
    cos, sin = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x = poses[:, 0] + cos * shape.centre[0] - sin * shape.centre[1]
    y = poses[:, 1] + sin * shape.centre[0] + cos * shape.centre[1]
    dx = np.maximum(np.maximum(body.lower[0] - x, 0.0), x - body.upper[0])
    dy = np.maximum(np.maximum(body.lower[1] - y, 0.0), y - body.upper[1])
    near = np.flatnonzero(dx * dx + dy * dy <= shape.radius * shape.radius + 1e-12)
    if not len(near):
        return None
    moving = fcl.CollisionObject(shape.geometry)
    request = fcl.CollisionRequest()
    for index in near:
        moving.setTransform(transforms[index])
        if fcl.collide(moving, body.obj, request, fcl.CollisionResult()) > 0:
            return int(index)
    return None
