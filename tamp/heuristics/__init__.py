"""Heuristics on the symbolic part of a state, chosen by name (``--heuristic hff``).

Each heuristic is built from a ``Task`` and called on a state (an ``int`` bitset); it
returns an estimate (``math.inf`` for a dead end) and, if it has them, preferred operators.
"""

from __future__ import annotations

from collections.abc import Callable

from tamp.heuristics.base import Heuristic
from tamp.task import Task


def _hff(task: Task) -> Heuristic:
    from tamp.heuristics.relaxation import FFHeuristic
    return FFHeuristic(task)


def _hff_nopref(task: Task) -> Heuristic:
    from tamp.heuristics.relaxation import FFWithoutPreferredHeuristic
    return FFWithoutPreferredHeuristic(task)


def _hadd(task: Task) -> Heuristic:
    from tamp.heuristics.relaxation import AdditiveHeuristic
    return AdditiveHeuristic(task)


def _hmax(task: Task) -> Heuristic:
    from tamp.heuristics.relaxation import MaxHeuristic
    return MaxHeuristic(task)


def _goalcount(task: Task) -> Heuristic:
    from tamp.heuristics.goalcount import GoalCountHeuristic
    return GoalCountHeuristic(task)


def _lmcount(task: Task) -> Heuristic:
    from tamp.heuristics.landmarks import LandmarkCountHeuristic
    return LandmarkCountHeuristic(task)


def _blind(task: Task) -> Heuristic:
    from tamp.heuristics.blind import BlindHeuristic
    return BlindHeuristic(task)


HEURISTICS: dict[str, tuple[Callable[[Task], Heuristic], str]] = {
    "hff": (_hff, "FF relaxed-plan cost, with preferred operators (inadmissible)"),
    "hff-nopref": (_hff_nopref, "hFF without preferred operators (to measure what they bring)"),
    "hadd": (_hadd, "additive heuristic: sum of relaxed fact costs (inadmissible)"),
    "hmax": (_hmax, "max heuristic: costliest relaxed goal fact (admissible)"),
    "lmcount": (_lmcount, "landmark count (LAMA) over Zhu-Givan landmarks, with preferred operators; "
                          "path-dependent (inadmissible)"),
    "goalcount": (_goalcount, "number of unsatisfied goal facts (inadmissible with action costs)"),
    "blind": (_blind, "0 at the goal, else the cheapest operator cost (admissible)"),
}


def make_heuristic(name: str, task: Task) -> Heuristic:
    try:
        factory, _ = HEURISTICS[name]
    except KeyError:
        raise ValueError(f"unknown heuristic '{name}'; choose one of {', '.join(HEURISTICS)}") from None
    return factory(task)
