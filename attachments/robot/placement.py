"""Where an object may be put down: cheap 2-D tests done before any IK.

A placement is sampled in a region as (x, y) from u in [0, 1]^2, mapped
onto the rectangle of centres whose footprint disc fits inside the region
(less a small margin), so every sample is a candidate, even on a tray that
just fits the objects; the planner's backtracking then spreads the samples.
Before the expensive steps, the footprint must lie inside the region and
must not overlap any other resting object.
"""

from __future__ import annotations

import math

import numpy as np

from attachments.robot.grasping import yaw_from_unit
from attachments.robot.pose import Pose, UprightPose
from attachments.robot.scene import RESTING_CLEARANCE, ObjectSpec, RegionSpec, Scene, SupportSpec
from attachments.robot.state import GeometricState

# Two objects standing closer than this (gap between footprints) count as
# overlapping: the fingers need a little room and meshes are not exact.
MIN_FOOTPRINT_GAP = 0.002
# Sampled footprints keep this far inside the region's border, so that an
# object put down against a tray's rim does not touch it.
REGION_BORDER_MARGIN = 0.003


def _centres(region: RegionSpec, obj: ObjectSpec) -> tuple[float, float, float, float] | None:
    """The rectangle (x_lo, x_hi, y_lo, y_hi) of centres whose footprint keeps inside the
    region by the margin; None when the object does not fit."""
    (x_lo, x_hi), (y_lo, y_hi) = region.x_range, region.y_range
    keep_off = obj.radius + REGION_BORDER_MARGIN
    x_lo, x_hi = x_lo + keep_off, x_hi - keep_off
    y_lo, y_hi = y_lo + keep_off, y_hi - keep_off
    return None if x_lo > x_hi or y_lo > y_hi else (x_lo, x_hi, y_lo, y_hi)


def pose_in_region(region: RegionSpec, obj: ObjectSpec, u_x: float, u_y: float, yaw: float) -> UprightPose | None:
    """The sampled pose, or None if the region is too small for the object."""
    rectangle = _centres(region, obj)
    if rectangle is None:
        return None
    x_lo, x_hi, y_lo, y_hi = rectangle
    x = x_lo + min(max(u_x, 0.0), 1.0) * (x_hi - x_lo)
    y = y_lo + min(max(u_y, 0.0), 1.0) * (y_hi - y_lo)
    return UprightPose(x, y, region.z + RESTING_CLEARANCE, yaw)


# With the "border" placement, a place's first samples go round the region's border: a
# can put against the rim (or a corner) leaves the most room for the next ones, which is
# where a uniform sampler needs backtracking on a tray that just fits.
BORDER_SAMPLES = 8


def pose_on_border(region: RegionSpec, obj: ObjectSpec, t: float, yaw: float) -> UprightPose | None:
    """The pose at fraction t of the way round the border of the region's rectangle of
    centres (starting at its lower corner), so that the footprint touches the border."""
    rectangle = _centres(region, obj)
    if rectangle is None:
        return None
    x_lo, x_hi, y_lo, y_hi = rectangle
    width, depth = x_hi - x_lo, y_hi - y_lo
    along = min(max(t, 0.0), 1.0) * 2.0 * (width + depth)
    for length, start, direction in (
        (width, (x_lo, y_lo), (1.0, 0.0)),
        (depth, (x_hi, y_lo), (0.0, 1.0)),
        (width, (x_hi, y_hi), (-1.0, 0.0)),
        (depth, (x_lo, y_hi), (0.0, -1.0)),
    ):
        if along <= length:
            x, y = start[0] + direction[0] * along, start[1] + direction[1] * along
            return UprightPose(x, y, region.z + RESTING_CLEARANCE, yaw)
        along -= length
    return UprightPose(x_lo, y_lo, region.z + RESTING_CLEARANCE, yaw)


def _heights_overlap(z: float, height: float, other_z: float, other_height: float) -> bool:
    """Whether two upright objects standing at these heights share a horizontal slice."""
    return z < other_z + other_height and other_z < z + height


def overlapping_object(scene: Scene, state: GeometricState, obj: ObjectSpec, pose: UprightPose) -> str | None:
    """The first resting object whose footprint overlaps `pose`'s, if any.  Meshes are
    not tested (their bounding cylinders may overlap where the shapes do not: a disc on a
    disc's handle); the collision tests decide them."""
    if obj.mesh_path is not None:
        return None
    for name, other_pose in state.resting_objects():
        if name == obj.name:
            continue
        other = scene.object(name)
        if other.mesh_path is not None:
            continue
        if not _heights_overlap(pose.z, obj.height, other_pose.z, other.height):
            continue
        gap = math.hypot(pose.x - other_pose.x, pose.y - other_pose.y) - obj.radius - other.radius
        if gap < MIN_FOOTPRINT_GAP:
            return name
    return None


# A sample whose footprint overlaps a resting object is rated this (worse than any other).
OVERLAPPING = 1e6
# The room left in a region is measured on this many points per side of its rectangle of centres.
ROOM_GRID = 24


def room_taken(scene: Scene, state: GeometricState, region: str, obj: str,
               spots: "list[tuple[tuple[float, ...], float | None]]") -> list[float]:
    """For each place sample, how much of the region's free room it takes: the share of the
    centres still free for another object like this one that its footprint rules out (least
    constraining first: a corner takes least, the middle of a tray most), OVERLAPPING when it
    overlaps a resting object.  The value ordering of a place (``spots`` as the package's
    ``_place_spot`` gives them).  Uses the object's scene heading, as the place does."""
    region_spec, obj_spec = scene.region(region), scene.object(obj)
    rectangle = _centres(region_spec, obj_spec)
    if rectangle is None:
        return [0.0] * len(spots)
    x_lo, x_hi, y_lo, y_hi = rectangle
    xs, ys = np.meshgrid(np.linspace(x_lo, x_hi, ROOM_GRID), np.linspace(y_lo, y_hi, ROOM_GRID))
    grid = np.column_stack([xs.ravel(), ys.ravel()])
    free = np.ones(len(grid), dtype=bool)
    z = region_spec.z + RESTING_CLEARANCE
    for name, other_pose in state.resting_objects():
        other = scene.object(name)
        if name != obj and _heights_overlap(z, obj_spec.height, other_pose.z, other.height):
            reach = obj_spec.radius + other.radius + MIN_FOOTPRINT_GAP
            free &= np.hypot(grid[:, 0] - other_pose.x, grid[:, 1] - other_pose.y) >= reach
    yaw = obj_spec.initial_pose.yaw
    taken: list[float] = []
    for u, border in spots:
        pose = (pose_in_region(region_spec, obj_spec, u[0], u[1], yaw) if border is None
                else pose_on_border(region_spec, obj_spec, border, yaw))
        if pose is None or overlapping_object(scene, state, obj_spec, pose) is not None:
            taken.append(OVERLAPPING)
            continue
        near = np.hypot(grid[:, 0] - pose.x, grid[:, 1] - pose.y) < 2.0 * obj_spec.radius + MIN_FOOTPRINT_GAP
        taken.append(float(np.count_nonzero(free & near)) / len(grid))
    return taken


def target_on_support(support: SupportSpec, owner_pose: Pose, u: tuple[float, ...]) -> UprightPose:
    """The object's resting pose on the support for the sample: the point, or the spot
    (u[3], u[4]) of the rectangle, RESTING_CLEARANCE above it, turned by u[2] * 2 pi."""
    x = support.x_range[0] + (u[3] if len(u) > 3 else 0.5) * (support.x_range[1] - support.x_range[0])
    y = support.y_range[0] + (u[4] if len(u) > 4 else 0.5) * (support.y_range[1] - support.y_range[0])
    pose = owner_pose * Pose.from_xyz_yaw(x, y, support.z + RESTING_CLEARANCE, yaw_from_unit(u[2]))
    rotation = pose.rotation_matrix()
    return UprightPose(*pose.position, math.atan2(rotation[1, 0], rotation[0, 0]))
