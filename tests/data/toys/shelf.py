"""Items grabbed by one hand and stowed on shelves: a robot-free package for property tests.

A shelf is a segment [0, length] with a reach limit; an item has a width.  ``can-grab(i)``
samples the grip offset g = (v - 1/2) * width and fails when the grip is too far off the
middle; ``can-stow(i, s)`` samples the item's centre x = width/2 + v * (length - width) and
fails when the shelf is too short, when the item would overlap one already there, or when
the hand (at x + g) is beyond the shelf's reach, which depends on the grip chosen by the
earlier grab.  The goal checker ``tidy(s)`` wants the leftmost item on s to start within the
shelf's slack of its left end and to have been gripped left of its middle (so a failing goal
can call for another grip as well as another place).

Three packages differ only in what they tell the planner: ``shelf`` explains failures,
exposes entities and declares its effects; ``shelfdiff`` does not declare its effects (the
planner must compare entities); ``shelfplain`` says nothing (plain None, no entities).
Scene: a JSON file named like the problem::

    {"shelves": {"s1": {"length": 5.0, "reach": 4.0, "slack": 1.0}}, "items": {"a": 1.0}}
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

from tamp.attachment import AttachmentPackage, Failure, ProblemContext

GRIP_LIMIT = 0.3  # the grip offset may be at most this fraction of the item's width
TIDY_GRIP = 0.1  # a tidy shelf's leftmost item was gripped at least this far left of its middle


@dataclass(frozen=True, eq=False)
class ShelfWorld:
    shelves: dict[str, tuple[float, float, float]]  # length, reach, slack
    widths: dict[str, float]


@dataclass(frozen=True)
class Shelves:
    world: ShelfWorld
    items: tuple[tuple[str, tuple], ...] = ()  # (item, ("held", g) | ("on", shelf, x, g)), sorted

    def value(self, item: str) -> tuple | None:
        return dict(self.items).get(item)

    def with_item(self, item: str, value: tuple) -> "Shelves":
        others = tuple(entry for entry in self.items if entry[0] != item)
        return replace(self, items=tuple(sorted(others + ((item, value),))))

    def entities(self) -> dict[str, tuple]:
        return dict(self.items)


@dataclass(frozen=True)
class PlainShelves(Shelves):
    """The same state without ``entities()``: the planner cannot look inside."""

    entities = None  # type: ignore[assignment]


def _load(context: ProblemContext, kind: type) -> Shelves:
    scene = Path(context.options.get("scene") or context.problem_path.with_suffix(".json"))
    data = json.loads(scene.read_text())
    shelves = {name: (float(s["length"]), float(s["reach"]), float(s["slack"])) for name, s in data["shelves"].items()}
    return kind(ShelfWorld(shelves, {name: float(w) for name, w in data["items"].items()}))


def _grab(state: Shelves, args, cursor, explain: bool):
    item, = args
    width = state.world.widths[item]
    grip = round((cursor.value - 0.5) * width, 9)
    if abs(grip) > GRIP_LIMIT * width + 1e-12:
        return Failure("slippery", frozenset()) if explain else None
    return grip


def _stow(state: Shelves, args, cursor, explain: bool):
    item, shelf = args
    length, reach, _ = state.world.shelves[shelf]
    width = state.world.widths[item]
    held = state.value(item)
    if held is None or held[0] != "held":
        return Failure("not-held", frozenset({item})) if explain else None
    if length < width:
        return Failure("too-short", frozenset()) if explain else None
    x = round(width / 2 + cursor.value * (length - width), 9)
    for other, value in state.items:
        if other != item and value[0] == "on" and value[1] == shelf:
            if abs(value[2] - x) < (width + state.world.widths[other]) / 2 - 1e-9:
                return Failure("overlap", frozenset({other})) if explain else None
    if x + held[1] > reach + 1e-9:
        return Failure("out-of-reach", frozenset({item})) if explain else None
    return x


def _tidy(state: Shelves, args, cursor, explain: bool):
    shelf, = args
    slack = state.world.shelves[shelf][2]
    lefts = sorted((value[2] - state.world.widths[item] / 2, value[3] <= -TIDY_GRIP * state.world.widths[item])
                   for item, value in state.items if value[0] == "on" and value[1] == shelf)
    if lefts and lefts[0][0] <= slack + 1e-9 and lefts[0][1]:
        return True
    return Failure("untidy", frozenset(state.world.widths)) if explain else None


def _make(name: str, declare: bool, explain: bool, kind: type) -> AttachmentPackage:
    package = AttachmentPackage(name, description=f"items on shelves ({name})")
    package.initial_state(lambda context: _load(context, kind))
    package.checker("can-grab", arity=1, resolution=3)(lambda s, a, c: _grab(s, a, c, explain))
    package.checker("can-stow", arity=2, resolution=4)(lambda s, a, c: _stow(s, a, c, explain))
    package.checker("tidy", arity=1, resolution=1)(lambda s, a, c: _tidy(s, a, c, explain))
    package.effect("is-grabbed", arity=1, changes={0: ()} if declare else None)(
        lambda s, a, w: s.with_item(a[0], ("held", w)))
    package.effect("is-stowed", arity=2, changes={0: (0,)} if declare else None)(
        lambda s, a, w: s.with_item(a[0], ("on", a[1], w, s.value(a[0])[1])))
    return package


shelf = _make("shelf", declare=True, explain=True, kind=Shelves)
shelfdiff = _make("shelfdiff", declare=False, explain=True, kind=Shelves)
shelfplain = _make("shelfplain", declare=False, explain=False, kind=PlainShelves)

DOMAIN = """(define (domain shelf)
  (:requirements :strips :typing)
  (:types item shelf)
  (:predicates (on-floor ?i - item) (held ?i - item) (hand-free) (stowed ?i - item ?s - shelf)
               (can-grab ?i - item) (is-grabbed ?i - item) (can-stow ?i - item ?s - shelf)
               (is-stowed ?i - item ?s - shelf) (tidy ?s - shelf))
  (:modules
    (can-grab ?i - item conditionchecker PKG.can-grab)
    (is-grabbed ?i - item effect PKG.is-grabbed)
    (can-stow ?i - item ?s - shelf conditionchecker PKG.can-stow)
    (is-stowed ?i - item ?s - shelf effect PKG.is-stowed)
    (tidy ?s - shelf conditionchecker PKG.tidy))
  (:action grab
    :parameters (?i - item)
    :precondition (and (on-floor ?i) (hand-free) (can-grab ?i))
    :effect (and (not (on-floor ?i)) (not (hand-free)) (held ?i) (is-grabbed ?i)))
  (:action stow
    :parameters (?i - item ?s - shelf)
    :precondition (and (held ?i) (can-stow ?i ?s))
    :effect (and (not (held ?i)) (hand-free) (stowed ?i ?s) (is-stowed ?i ?s))))
"""


def domain_text(package: str) -> str:
    return DOMAIN.replace("PKG", package)
