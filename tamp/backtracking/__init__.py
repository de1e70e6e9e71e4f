"""Geometric backtrackers, chosen by name (``--backtracking informed``), all over one chain model.

A backtracker is handed to the hybrid space (``tamp.hybrid.HybridSpace``); when an action's
own samples all fail, or the goal's checkers fail, the space asks it to revisit the choices
made along the action sequence.  None of these modules imports ``tamp.hybrid``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

DEFAULT_BACKTRACKING = "informed"


def _informed() -> Any:
    from tamp.backtracking.informed import InformedBacktracker
    return InformedBacktracker()


def _chronological() -> Any:
    from tamp.backtracking.chronological import ChronologicalBacktracker
    return ChronologicalBacktracker()


def _off() -> Any:
    from tamp.backtracking.chronological import NoBacktracker
    return NoBacktracker()


# Factories, imported on use: a classical run (and `tamp --help`) never loads the geometry.
BACKTRACKERS: dict[str, tuple[Callable[[], Any], str]] = {
    "informed": (_informed, "conflict-directed backjumping on failure explanations, memoised checks, "
                            "motion plans last"),
    "chronological": (_chronological, "the seed paper's Fig. 4 odometer, every earlier choice a suspect"),
    "off": (_off, "no geometric backtracking: an action whose own samples fail is given up"),
}


def make_backtracker(name: str):
    try:
        factory, _ = BACKTRACKERS[name]
    except KeyError:
        raise ValueError(f"unknown backtracking '{name}'; choose one of {', '.join(BACKTRACKERS)}") from None
    return factory()
