"""A robot-free attachment package: discs placed into trays (1-D intervals or 2-D rectangles).

It exists to show and test the attachment API and geometric backtracking with nothing but
Python.  ``can-place(d, t)`` samples the disc's centre inside the tray from its cursor and
fails when the disc would overlap a disc already in the tray; ``is-placed(d, t)`` records
the placement.

It uses everything informed backtracking can use: a failure says why and names the disc in
the way (``Failure("disc-overlap", {"d1"})``), or nothing when the tray is too small for
the disc whatever happens before; the state exposes each placed disc as an entity; and the
effect declares that it changes the disc's entity (argument 0) to a value that depends on
the sample alone (``changes={0: ()}``).  Tray and disc sizes come from a TOML scene: ``--scene FILE``, or the file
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

from tamp.attachment import AttachmentPackage, Failure, ProblemContext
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

    def entities(self) -> dict[str, tuple[str, tuple[float, ...]]]:
        """Each placed disc: (tray, centre).  A disc not placed yet has no entry."""
        return {disc: (tray, centre) for disc, tray, centre in self.placements}


@attachments.initial_state
def initial_state(context: ProblemContext) -> TrayState:
    scene = Path(context.options["scene"]) if "scene" in context.options else context.problem_path.with_suffix(".toml")
    try:
        data = tomllib.loads(scene.read_text())
    except OSError:
        raise InputError(f"trays: scene file {scene} not found (give --scene FILE)") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{scene}: not valid TOML: {error}") from None
    for table in ("trays", "discs"):
        if not isinstance(data.get(table, {}), dict) or not all(isinstance(e, dict) for e in data.get(table, {}).values()):
            raise InputError(f"{scene}: [{table}.NAME] must be tables (e.g. [{table}.t1] with its keys)")
    trays = {}
    for name, entry in data.get("trays", {}).items():
        try:
            lower, upper = tuple(map(_number, entry["lower"])), tuple(map(_number, entry["upper"]))
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{scene}: trays.{name}: needs lists 'lower' and 'upper' of finite numbers") from None
        if len(lower) != len(upper) or not 1 <= len(lower) <= 2:
            raise InputError(f"{scene}: trays.{name}: 'lower' and 'upper' must both have 1 or 2 numbers")
        if any(low >= high for low, high in zip(lower, upper)):
            raise InputError(f"{scene}: trays.{name}: each 'lower' number must be below its 'upper' number")
        trays[name.lower()] = (lower, upper)
    radii = {}
    for name, entry in data.get("discs", {}).items():
        radius = entry.get("radius")
        if not isinstance(radius, int | float) or isinstance(radius, bool) or not math.isfinite(radius):
            raise InputError(f"{scene}: discs.{name}: missing finite number 'radius'")
        if not radius > 0:
            raise InputError(f"{scene}: discs.{name}: 'radius' must be positive, not {radius}")
        radii[name.lower()] = float(entry["radius"])
    for obj, kind in context.objects.items():
        table = {"tray": trays, "disc": radii}.get(kind)
        if table is not None and obj not in table:
            raise InputError(f"{scene}: no entry for {kind} '{obj}' of the problem")
    return TrayState(TrayWorld(trays, radii))


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"not a finite number: {value!r}")
    return float(value)


@attachments.checker("can-place", arity=2, dimensions=2, resolution=16)
def can_place(state: TrayState, args: tuple[str, ...], cursor: Cursor) -> tuple[float, ...] | Failure:
    """A centre for disc d in tray t, from the cursor, clear of the discs already there."""
    disc, tray = args
    lower, upper = state.world.trays[tray]
    radius = state.world.radii[disc]
    sample = cursor.sample()
    centre = []
    for axis, (low, high) in enumerate(zip(lower, upper)):
        room = high - low - 2 * radius
        if room < 0:
            return Failure("tray-too-small", frozenset())  # no earlier choice can help
        centre.append(round(low + radius + sample[axis] * room, 9))
    for other, other_tray, other_centre in state.placements:
        if other_tray == tray and math.dist(centre, other_centre) < radius + state.world.radii[other] - 1e-9:
            return Failure("disc-overlap", frozenset({other}))  # only moving `other` can help
    return tuple(centre)


# The disc's entity gets the centre the sample chose: it depends on nothing else.
@attachments.effect("is-placed", arity=2, changes={0: ()})
def is_placed(state: TrayState, args: tuple[str, ...], witness: tuple[float, ...]) -> TrayState:
    """Record disc d at the centre its checker chose in tray t."""
    disc, tray = args
    return replace(state, placements=tuple(sorted(state.placements + ((disc, tray, witness),))))
