"""A robot-free attachment package: discs placed into trays (1-D intervals or 2-D rectangles).

It exists to show and test the attachment API and geometric backtracking with nothing but
Python.  ``can-place(d, t)`` samples the disc's centre inside the tray from its cursor and
fails when the disc would overlap a disc already in the tray; ``is-placed(d, t)`` records
the placement.  Tray and disc sizes come from a TOML scene: ``--scene FILE``, or the file
next to the problem with the same name and the suffix ``.toml``.

Scene format::

    [trays.t1]
    lower = [0.0]        # one number per dimension
    upper = [4.2]
    [discs.d1]
    radius = 1.0
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from tamp.attachment import AttachmentPackage, ProblemContext
from tamp.sampling import Cursor
from tamp.sexpr import InputError

attachments = AttachmentPackage("trays", description="discs into trays, for testing geometric backtracking")


@dataclass(frozen=True, eq=False)
class TrayWorld:
    """The fixed part: tray boxes and disc radii.  Compared by identity (one per run)."""

    trays: dict[str, tuple[tuple[float, ...], tuple[float, ...]]]
    radii: dict[str, float]


@dataclass(frozen=True)
class TrayState:
    world: TrayWorld
    placements: tuple[tuple[str, str, tuple[float, ...]], ...] = ()  # (disc, tray, centre), sorted


@attachments.initial_state
def initial_state(context: ProblemContext) -> TrayState:
    scene = Path(context.options["scene"]) if "scene" in context.options else context.problem_path.with_suffix(".toml")
    try:
        data = tomllib.loads(scene.read_text())
    except OSError:
        raise InputError(f"trays: scene file {scene} not found (give --scene FILE)") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{scene}: not valid TOML: {error}") from None
    trays = {}
    for name, entry in data.get("trays", {}).items():
        try:
            lower, upper = tuple(map(float, entry["lower"])), tuple(map(float, entry["upper"]))
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{scene}: trays.{name}: needs lists 'lower' and 'upper' of numbers") from None
        if len(lower) != len(upper) or not 1 <= len(lower) <= 2:
            raise InputError(f"{scene}: trays.{name}: 'lower' and 'upper' must both have 1 or 2 numbers")
        if any(low >= high for low, high in zip(lower, upper)):
            raise InputError(f"{scene}: trays.{name}: each 'lower' number must be below its 'upper' number")
        trays[name.lower()] = (lower, upper)
    radii = {}
    for name, entry in data.get("discs", {}).items():
        radius = entry.get("radius")
        if not isinstance(radius, int | float) or isinstance(radius, bool):
            raise InputError(f"{scene}: discs.{name}: missing number 'radius'")
        if not radius > 0:
            raise InputError(f"{scene}: discs.{name}: 'radius' must be positive, not {radius}")
        radii[name.lower()] = float(entry["radius"])
    for obj, kind in context.objects.items():
        table = {"tray": trays, "disc": radii}.get(kind)
        if table is not None and obj not in table:
            raise InputError(f"{scene}: no entry for {kind} '{obj}' of the problem")
    return TrayState(TrayWorld(trays, radii))


@attachments.checker("can-place", arity=2, dimensions=2, resolution=16)
def can_place(state: TrayState, args: tuple[str, ...], cursor: Cursor) -> tuple[float, ...] | None:
    """A centre for disc d in tray t, from the cursor, clear of the discs already there."""
    disc, tray = args
    lower, upper = state.world.trays[tray]
    radius = state.world.radii[disc]
    sample = cursor.sample()
    centre = []
    for axis, (low, high) in enumerate(zip(lower, upper)):
        room = high - low - 2 * radius
        if room < 0:
            return None
        centre.append(round(low + radius + sample[axis] * room, 9))
    for other, other_tray, other_centre in state.placements:
        if other_tray == tray and math.dist(centre, other_centre) < radius + state.world.radii[other] - 1e-9:
            return None
    return tuple(centre)


@attachments.effect("is-placed", arity=2)
def is_placed(state: TrayState, args: tuple[str, ...], witness: tuple[float, ...]) -> TrayState:
    """Record disc d at the centre its checker chose in tray t."""
    disc, tray = args
    return replace(state, placements=tuple(sorted(state.placements + ((disc, tray, witness),))))
