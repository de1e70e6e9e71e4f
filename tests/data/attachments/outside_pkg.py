"""Rings hung on a rail of pegs: an attachment package written outside the tamp project.

It uses only the public API (``tamp.attachment``), the way a third party would.  A rail is a
row of ``pegs`` evenly spaced pegs numbered 0, 1, ...; a ring of width k covers k neighbouring
pegs.  ``can-hang(ring, rail)`` maps the cursor's sample to the first peg the ring covers and
fails when a peg is already covered.  The scene is a JSON file next to the problem (same name,
suffix ``.json``) or the ``--scene`` file::

    {"rails": {"r1": 5}, "rings": {"a": 2, "b": 3}}
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from tamp.attachment import AttachmentPackage, ProblemContext

pegs = AttachmentPackage("pegs", description="rings hung on pegs along a rail")


@dataclass(frozen=True)
class Rails:
    pegs: tuple[tuple[str, int], ...]  # (rail, number of pegs)
    widths: tuple[tuple[str, int], ...]  # (ring, pegs covered)
    hung: tuple[tuple[str, str, int], ...] = ()  # (ring, rail, first peg), sorted


@pegs.initial_state
def load_rails(context: ProblemContext) -> Rails:
    scene = Path(context.options.get("scene") or context.problem_path.with_suffix(".json"))
    data = json.loads(scene.read_text())
    return Rails(tuple(sorted(data["rails"].items())), tuple(sorted(data["rings"].items())))


@pegs.checker("can-hang", arity=2, dimensions=1, resolution=8)
def can_hang(state: Rails, args: tuple[str, ...], cursor) -> int | None:
    """The first peg for the ring on the rail, from the cursor; None when a peg is taken."""
    ring, rail = args
    count, width = dict(state.pegs)[rail], dict(state.widths)[ring]
    starts = count - width + 1
    if starts <= 0:
        return None
    first = min(int(cursor.value * starts), starts - 1)
    taken = {peg for other, other_rail, start in state.hung if other_rail == rail
             for peg in range(start, start + dict(state.widths)[other])}
    if taken & set(range(first, first + width)):
        return None
    return first


@pegs.effect("is-hung", arity=2)
def is_hung(state: Rails, args: tuple[str, ...], first: int) -> Rails:
    """Record the ring on the rail from the peg its checker chose."""
    ring, rail = args
    return Rails(state.pegs, state.widths, tuple(sorted(state.hung + ((ring, rail, first),))))
