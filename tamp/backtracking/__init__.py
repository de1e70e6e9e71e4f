"""Geometric backtrackers, chosen by name (``--backtracking informed``), all over one chain model.

A backtracker is handed to the hybrid space (``tamp.hybrid.HybridSpace``); when an action's
own samples all fail, or the goal's checkers fail, the space asks it to revisit the choices
made along the action sequence.  None of these modules imports ``tamp.hybrid``.
"""

from __future__ import annotations

from tamp.backtracking.chronological import ChronologicalBacktracker, NoBacktracker
from tamp.backtracking.informed import InformedBacktracker

DEFAULT_BACKTRACKING = "informed"

BACKTRACKERS: dict[str, tuple[type, str]] = {
    "informed": (InformedBacktracker, "conflict-directed backjumping on failure explanations, memoised checks, "
                                      "motion plans last"),
    "chronological": (ChronologicalBacktracker, "the seed paper's Fig. 4 odometer, every earlier choice a suspect"),
    "off": (NoBacktracker, "no geometric backtracking: an action whose own samples fail is given up"),
}


def make_backtracker(name: str):
    try:
        kind, _ = BACKTRACKERS[name]
    except KeyError:
        raise ValueError(f"unknown backtracking '{name}'; choose one of {', '.join(BACKTRACKERS)}") from None
    return kind()
