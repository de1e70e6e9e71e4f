"""Geometric backtracking (the seed paper's Fig. 4) checked against traces worked out by hand.

The trays package maps a cursor sample v in [0, 1) to a disc centre ``lower + r + v * (L - 2r)``
on each axis (L the tray's length on that axis, r the disc's radius) and rejects a centre
closer than r + r' to a disc already in the tray.  Cursor index i reads the sequence's term
n = i + 1; in base 2 the terms for i = 0, 1, 2, 3 are 1/2, 1/4, 3/4, 1/8.

The procedure (paper, section "Geometric backtracking"): the new action a_n tries its
indices 0 .. res-1.  When all fail, the newest earlier geometric action a_{n-1} moves to its
next index; at its maximum the index is reset to 0 and we move up to a_{n-2}, and so on.
Whenever an action gets a new sample, the actions after it are redone downwards, each from
index 0.  Actions without geometric predicates are replayed as they are.

Trace entries below are (step, cursor index, success, during backtracking); step 1 is the
first action of the plan.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from pathlib import Path

import pytest

from tamp.planner import PlanResult, solve

ROOT = Path(__file__).resolve().parent.parent
TRAYS = ROOT / "pddl" / "trays"
DOMAIN = TRAYS / "domain.pddl"
HAND_DOMAIN = TRAYS / "hand-domain.pddl"

Event = tuple[int, int, bool, bool]


def run(problem: str, domain: Path = DOMAIN, resolution: int | None = None, backtracking: bool = True,
        scene: Path | None = None) -> PlanResult:
    return solve(domain, TRAYS / problem, resolutions={"can-place": resolution} if resolution else None,
                 backtracking="chronological" if backtracking else "off", trace=True,
                 options={"scene": str(scene)} if scene else None)


def events(result: PlanResult) -> list[Event]:
    return [(e["step"], e["index"], e["success"], e["backtracking"]) for e in result.statistics["trace"]]


def counters(result: PlanResult) -> dict[str, int]:
    g = result.statistics["geometry"]
    return {key: g[key] for key in ("conf", "fail_conf", "conf_bt", "fail_conf_bt", "plans", "sym_bt",
                                    "geometric_backtracks")}


def tally(trace: list[Event]) -> dict[str, int]:
    return {"conf": sum(ok for _, _, ok, _ in trace), "fail_conf": sum(not ok for _, _, ok, _ in trace),
            "conf_bt": sum(ok and bt for _, _, ok, bt in trace),
            "fail_conf_bt": sum(not ok and bt for _, _, ok, bt in trace)}


# --- coarse-3 at resolution 4, worked out by hand ----------------------------------------------
# Tray [0, 9].  d1: radius 2.5, centre 2.5 + 4v.  d2, d3: radius 0.5, centre 0.5 + 8v.
#   index:            0     1     2     3        (v = 1/2, 1/4, 3/4, 1/8)
#   d1 centre:       4.5   3.5   5.5   3.0
#   d2/d3 centre:    4.5   2.5   6.5   1.5
# Clearances: d1 to a small disc >= 3.0; small to small >= 1.0.
# The search (depth first, ties in operator order) tries place d1, then d2, then d3.
COARSE_3_TRACE: list[Event] = [
    # step 1, place d1 into the empty tray: index 0 -> 4.5.
    (1, 0, True, False),
    # step 2, d2 against d1 = 4.5 (needs |c - 4.5| >= 3).
    (2, 0, False, False),   # 4.5: distance 0
    (2, 1, False, False),   # 2.5: distance 2
    (2, 2, False, False),   # 6.5: distance 2
    (2, 3, True, False),    # 1.5: distance 3 -> d2 = 1.5
    # step 3, d3 against d1 = 4.5, d2 = 1.5.
    (3, 0, False, False),   # 4.5: on d1
    (3, 1, False, False),   # 2.5: 2 from d1
    (3, 2, False, False),   # 6.5: 2 from d1
    (3, 3, False, False),   # 1.5: on d2
    # a3 has no index left: backtracking.  a2's index is 3, the maximum for resolution 4, so
    # it is reset to 0 and we move up to a1: index 0 -> 1.
    (1, 1, True, True),     # d1 = 3.5
    # down to a2 from index 0, against d1 = 3.5.
    (2, 0, False, True),    # 4.5: 1 from d1
    (2, 1, False, True),    # 2.5: 1 from d1
    (2, 2, True, True),     # 6.5: 3 from d1 -> d2 = 6.5
    # down to a3 from index 0, against d1 = 3.5, d2 = 6.5.
    (3, 0, False, True),    # 4.5: 1 from d1
    (3, 1, False, True),    # 2.5: 1 from d1
    (3, 2, False, True),    # 6.5: on d2
    (3, 3, False, True),    # 1.5: 2 from d1
    # a3 used up again: up to a2, index 2 -> 3.
    (2, 3, False, True),    # 1.5: 2 from d1
    # a2 at its maximum: reset, up to a1, index 1 -> 2.
    (1, 2, True, True),     # d1 = 5.5
    # down to a2 from index 0, against d1 = 5.5.
    (2, 0, False, True),    # 4.5: 1 from d1
    (2, 1, True, True),     # 2.5: 3 from d1 -> d2 = 2.5
    # down to a3 from index 0, against d1 = 5.5, d2 = 2.5.
    (3, 0, False, True),    # 4.5: 1 from d1
    (3, 1, False, True),    # 2.5: on d2
    (3, 2, False, True),    # 6.5: 1 from d1
    (3, 3, True, True),     # 1.5: 4 from d1, 1 from d2 (touching is allowed) -> d3 = 1.5
]
# Counted from the list: 7 successes (2 outside backtracking, 5 inside), 18 failures
# (7 outside: 3 at step 2 and 4 at step 3; 11 inside).  Three partial plans, no symbolic
# backtracking, one backtracking episode.
COARSE_3_COUNTERS = {"conf": 7, "fail_conf": 18, "conf_bt": 5, "fail_conf_bt": 11, "plans": 3, "sym_bt": 0,
                     "geometric_backtracks": 1}


def test_coarse_3_trace_matches_the_hand_derivation() -> None:
    result = run("coarse-3.pddl", resolution=4)
    assert result.status == "solved"
    assert result.plan == [("place", "d1", "t1"), ("place", "d2", "t1"), ("place", "d3", "t1")]
    assert events(result) == COARSE_3_TRACE
    assert {e["action"] for e in result.statistics["trace"] if e["step"] == 1} == {"(place d1 t1)"}


def test_coarse_3_counters_match_the_hand_derivation() -> None:
    result = run("coarse-3.pddl", resolution=4)
    assert counters(result) == COARSE_3_COUNTERS
    assert tally(COARSE_3_TRACE) == {k: COARSE_3_COUNTERS[k] for k in ("conf", "fail_conf", "conf_bt",
                                                                        "fail_conf_bt")}
    assert result.statistics["geometry"]["acts"] == 3


def test_coarse_3_plan_carries_the_backtracked_choices() -> None:
    # The plan's states are the rebuilt chain, not the first choices: d1 index 2 (5.5),
    # d2 index 1 (2.5), d3 index 3 (1.5).
    result = run("coarse-3.pddl", resolution=4)
    assert [(d["cursor_index"], d["witness"]) for d in result.details] == [(2, [5.5]), (1, [2.5]), (3, [1.5])]
    final = result.search_result.states[-1].geometry
    assert sorted((disc, centre) for disc, _, centre in final.placements) == [
        ("d1", (5.5,)), ("d2", (2.5,)), ("d3", (1.5,))]
    # Every state along the plan holds exactly the discs placed so far, at their final spots.
    for count, state in enumerate(result.search_result.states):
        assert len(state.geometry.placements) == count


# Without geometric backtracking each action keeps its first working sample, and the
# depth-first search tries the other orders (same table as above):
#   d1 (4.5) | d2: 3 fail, 1.5        | d3: 4 fail                 -> back (sym bt 1)
#            | d3: 3 fail, 1.5        | d2: 4 fail                 -> back (2), back (3)
#   d2 (4.5) | d1: 4 fail (3.5 and 5.5 are 1 away, 3.0 is 1.5 away)
#            | d3: 4.5 fail, 2.5      | d1: 4 fail                 -> back (4), back (5)
#   d3 (4.5) | d1: 4 fail | d2: 4.5 fail, 2.5 | d1: 4 fail          -> back (6), back (7)
# Successes: d1, d2, d3 from the root (3) + 4 second discs = 7 partial plans and 7 #conf.
# Failures: 3 + 4 + 3 + 4 + 4 + 1 + 4 + 4 + 1 + 4 = 32.
def test_coarse_3_without_backtracking_matches_the_hand_count() -> None:
    result = run("coarse-3.pddl", resolution=4, backtracking=False)
    assert result.status == "unsolvable"
    assert counters(result) == {"conf": 7, "fail_conf": 32, "conf_bt": 0, "fail_conf_bt": 0, "plans": 7,
                                "sym_bt": 7, "geometric_backtracks": 0}
    assert not any(bt for *_, bt in events(result))


# --- hand-tight-2 at resolution 4: a symbolic pick between the geometric places ----------------
# Tray [0, 5.5], both discs radius 1: centre 1 + 3.5v, i.e. 2.75, 1.875, 3.625, 1.4375 for
# indices 0..3; the discs need centres 2 apart.  Plan: (pick d1) (place d1 t1) (pick d2)
# (place d2 t1), so the places are steps 2 and 4; picks have no checker and leave no trace.
HAND_TIGHT_2_TRACE: list[Event] = [
    (2, 0, True, False),    # d1 = 2.75
    (4, 0, False, False),   # 2.75: 0
    (4, 1, False, False),   # 1.875: 0.875
    (4, 2, False, False),   # 3.625: 0.875
    (4, 3, False, False),   # 1.4375: 1.3125
    # backtracking: step 3 (pick d2) has no geometric choice, so we move past it to step 2.
    (2, 1, True, True),     # d1 = 1.875; then (pick d2) is replayed in the new geometric state
    (4, 0, False, True),    # 2.75: 0.875
    (4, 1, False, True),    # 1.875: 0
    (4, 2, False, True),    # 3.625: 1.75
    (4, 3, False, True),    # 1.4375: 0.4375
    (2, 2, True, True),     # d1 = 3.625
    (4, 0, False, True),    # 2.75: 0.875
    (4, 1, False, True),    # 1.875: 1.75
    (4, 2, False, True),    # 3.625: 0
    (4, 3, True, True),     # 1.4375: 2.1875 -> d2 = 1.4375
]


def test_hand_tight_2_trace_steps_over_the_symbolic_pick() -> None:
    result = run("hand-tight-2.pddl", domain=HAND_DOMAIN, resolution=4)
    assert result.status == "solved"
    assert result.plan == [("pick", "d1"), ("place", "d1", "t1"), ("pick", "d2"), ("place", "d2", "t1")]
    assert events(result) == HAND_TIGHT_2_TRACE
    # 4 successes (3 in backtracking), 11 failures (7 in backtracking); one partial plan per action.
    assert counters(result) == {"conf": 4, "fail_conf": 11, "conf_bt": 3, "fail_conf_bt": 7, "plans": 4,
                                "sym_bt": 0, "geometric_backtracks": 1}
    assert [(d["cursor_index"], d["witness"]) for d in result.details] == [
        (None, None), (2, [3.625]), (None, None), (3, [1.4375])]
    # The replayed pick carries the moved d1: the state after it holds d1 at 3.625.
    after_pick = result.search_result.states[3].geometry
    assert after_pick.placements == (("d1", "t1", (3.625,)),)


# Without backtracking: pick d1, place d1 (2.75), pick d2, place d2 fails 4 times; back out of
# pick d2, place d1, pick d1 (3 symbolic backtracks); the same from pick d2 (3 more).
def test_hand_tight_2_without_backtracking_matches_the_hand_count() -> None:
    result = run("hand-tight-2.pddl", domain=HAND_DOMAIN, resolution=4, backtracking=False)
    assert result.status == "unsolvable"
    assert counters(result) == {"conf": 2, "fail_conf": 8, "conf_bt": 0, "fail_conf_bt": 0, "plans": 6,
                                "sym_bt": 6, "geometric_backtracks": 0}


# --- tight-2 at its default resolution 16 --------------------------------------------------------
# Tray [0, 4.5], radius 1: centre 1 + 2.5v; two discs need |v - v'| >= 0.8.  Terms for
# indices 0..15: 1/2 1/4 3/4 1/8 5/8 3/8 7/8 1/16 9/16 5/16 13/16 3/16 11/16 7/16 15/16 1/32.
#   d1 index 0 (1/2): d2 would need v <= -0.3 or >= 1.3: 16 failures (not backtracking)
#   d1 index 1 (1/4): needs v >= 1.05: 16 failures             } backtracking
#   d1 index 2 (3/4): needs v <= -0.05: 16 failures            }
#   d1 index 3 (1/8): needs v >= 0.925: 15/16 at index 14, after 14 failures
# #conf 1 + 3 + 1 = 5, #fail conf 16 + 16 + 16 + 14 = 62, #conf bt 4, #fail c bt 46.
def test_tight_2_counters_match_the_hand_count() -> None:
    result = run("tight-2.pddl")
    assert result.status == "solved"
    assert counters(result) == {"conf": 5, "fail_conf": 62, "conf_bt": 4, "fail_conf_bt": 46, "plans": 2,
                                "sym_bt": 0, "geometric_backtracks": 1}
    assert [(d["cursor_index"], d["witness"]) for d in result.details] == [(3, [1.3125]), (14, [3.34375])]
    trace = events(result)
    assert [(s, i) for s, i, ok, _ in trace if ok] == [(1, 0), (1, 1), (1, 2), (1, 3), (2, 14)]
    assert trace[:17] == [(1, 0, True, False)] + [(2, i, False, False) for i in range(16)]


# --- backtracking that cannot succeed --------------------------------------------------------------
# tight-2's discs in a tray of length 3.5 (room 1.5 < 2): d2 never fits.  At resolution 4:
# from the root, place d1 (index 0) and place d2 fails indices 0..3; backtracking moves d1 to
# indices 1, 2, 3 (each works: the tray is otherwise empty) and d2 fails 0..3 after each; d1 is
# used up and (place d2) is given up.  The search backs out and does the same with d2 first.
def test_exhausted_backtracking_gives_up_after_every_index(tmp_path: Path) -> None:
    scene = tmp_path / "short.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [3.5]\n[discs.d1]\nradius = 1.0\n'
                     '[discs.d2]\nradius = 1.0\n')
    result = run("tight-2.pddl", resolution=4, scene=scene)
    assert result.status == "unsolvable"
    one_order: list[Event] = [(1, 0, True, False)] + [(2, i, False, False) for i in range(4)]
    for first in (1, 2, 3):
        one_order += [(1, first, True, True)] + [(2, i, False, True) for i in range(4)]
    assert events(result) == one_order + one_order
    assert counters(result) == {"conf": 8, "fail_conf": 32, "conf_bt": 6, "fail_conf_bt": 24, "plans": 2,
                                "sym_bt": 2, "geometric_backtracks": 2}


def test_a_single_geometric_action_has_nothing_to_backtrack_to(tmp_path: Path) -> None:
    # Neither disc fits into a tray of length 1.5: (place d1) fails its 4 samples at step 1,
    # and with no earlier geometric choice no backtracking episode starts; then (place d2).
    scene = tmp_path / "narrow.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [1.5]\n[discs.d1]\nradius = 1.0\n'
                     '[discs.d2]\nradius = 1.0\n')
    result = run("tight-2.pddl", resolution=4, scene=scene)
    assert result.status == "unsolvable"
    assert events(result) == [(1, i, False, False) for i in range(4)] * 2
    assert counters(result)["geometric_backtracks"] == 0


# --- larger problems against an independent reference ----------------------------------------------
# A direct transcription of the paper's procedure for discs in one tray, written for these tests
# (it shares no code with tamp.backtracking).  It follows one fixed order of place actions.
def _term(n: int, base: int) -> float:
    value, scale = 0.0, 1.0 / base
    while n:
        n, digit = divmod(n, base)
        value += digit * scale
        scale /= base
    return value


def reference_trace(scene: Path, discs: list[str], resolution: int) -> tuple[list[Event], list[int], int]:
    """The trace, the final cursor index of each action, and the number of backtracking episodes."""
    data = tomllib.loads(scene.read_text())
    (tray,) = data["trays"].values()
    lower, upper = tray["lower"], tray["upper"]
    radius = {name: entry["radius"] for name, entry in data["discs"].items()}
    trace: list[Event] = []
    centres: list[tuple[float, ...] | None] = [None] * len(discs)
    chosen = [0] * len(discs)
    episodes = 0

    def attempt(step: int, index: int, backtracking: bool) -> bool:
        r = radius[discs[step]]
        centre = tuple(round(lo + r + _term(index + 1, (2, 3)[axis]) * (hi - lo - 2 * r), 9)
                       for axis, (lo, hi) in enumerate(zip(lower, upper)))
        ok = all(math.dist(centre, centres[j]) >= r + radius[discs[j]] - 1e-9 for j in range(step))
        trace.append((step + 1, index, ok, backtracking))
        if ok:
            centres[step], chosen[step] = centre, index
        return ok

    for n in range(len(discs)):
        if any(attempt(n, i, False) for i in range(resolution)):
            continue
        episodes += 1
        level, index = n - 1, {k: chosen[k] for k in range(n)}
        while level >= 0:
            moved = False
            while index[level] + 1 < resolution:
                index[level] += 1
                if attempt(level, index[level], True):
                    moved = True
                    break
            if not moved:
                index[level] = 0
                level -= 1
                continue
            for later in range(level + 1, n + 1):
                if not any(attempt(later, i, True) for i in range(resolution)):
                    index[later] = 0
                    level = later - 1
                    break
                index[later] = chosen[later]
            else:
                break
        else:
            raise AssertionError("the reference found no placement")
    return trace, chosen, episodes


@pytest.mark.parametrize("problem, discs", [
    ("tight-2.pddl", ["d1", "d2"]),
    ("tight-3.pddl", ["d1", "d2", "d3"]),
    ("tight-2d-3.pddl", ["d1", "d2", "d3"]),
    ("tight-2d-4.pddl", ["d1", "d2", "d3", "d4"]),
])
def test_tight_problems_follow_the_reference_procedure(problem: str, discs: list[str]) -> None:
    result = run(problem)
    assert result.status == "solved"
    expected, chosen, episodes = reference_trace((TRAYS / problem).with_suffix(".toml"), discs, 16)
    assert events(result) == expected
    assert [d["cursor_index"] for d in result.details] == chosen
    assert counters(result) == {**tally(expected), "plans": len(discs), "sym_bt": 0,
                                "geometric_backtracks": episodes}


def test_the_reference_agrees_with_the_hand_trace() -> None:
    trace, chosen, episodes = reference_trace(TRAYS / "coarse-3.toml", ["d1", "d2", "d3"], 4)
    assert trace == COARSE_3_TRACE and chosen == [2, 1, 3] and episodes == 1


def test_tight_2d_4_backtracks_through_a_middle_action_that_runs_dry() -> None:
    # The 2-D four-disc case is the one where, coming down again, a middle action (step 3)
    # finds no index at all and backtracking must climb past it.
    trace = events(run("tight-2d-4.pddl"))
    runs_dry = any(trace[k:k + 16] == [(3, i, False, True) for i in range(16)] for k in range(len(trace)))
    assert runs_dry


def test_placements_of_backtracked_plans_are_valid() -> None:
    for problem in ("tight-2.pddl", "tight-3.pddl", "tight-2d-3.pddl", "tight-2d-4.pddl"):
        result = run(problem)
        data = tomllib.loads((TRAYS / problem).with_suffix(".toml").read_text())
        (tray,) = data["trays"].values()
        placements = result.search_result.states[-1].geometry.placements
        assert len(placements) == len(data["discs"])
        for disc, _, centre in placements:
            r = data["discs"][disc]["radius"]
            assert all(lo + r - 1e-9 <= c <= hi - r + 1e-9 for c, lo, hi in zip(centre, tray["lower"], tray["upper"]))
        for (a, _, ca), (b, _, cb) in itertools.combinations(placements, 2):
            assert math.dist(ca, cb) >= data["discs"][a]["radius"] + data["discs"][b]["radius"] - 1e-9


# --- backtracking that stops at the middle action, seen through the hybrid space -------------------
# coarse-3's discs in a tray of length 6 with d1, d2 radius 0.5 (centre 0.5 + 5v: 3.0, 1.75, 4.25,
# 1.125 for indices 0..3) and d3 radius 1 (centre 1 + 4v: 3.0, 2.0, 4.0, 1.5); clearances 1 between
# the small discs, 1.5 between a small disc and d3.  Resolution 4.
SHORT_TRAY_TRACE: list[Event] = [
    (1, 0, True, False),    # d1 = 3.0
    (2, 0, False, False),   # 3.0: on d1
    (2, 1, True, False),    # 1.75: 1.25 from d1 -> d2 = 1.75
    (3, 0, False, False),   # 3.0: on d1
    (3, 1, False, False),   # 2.0: 1.0 from d1
    (3, 2, False, False),   # 4.0: 1.0 from d1
    (3, 3, False, False),   # 1.5: 1.5 from d1 but 0.25 from d2
    (2, 2, True, True),     # backtracking: d2 index 1 -> 2, 4.25 (1.25 from d1)
    (3, 0, False, True),    # 3.0: on d1
    (3, 1, False, True),    # 2.0: 1.0 from d1
    (3, 2, False, True),    # 4.0: 1.0 from d1
    (3, 3, True, True),     # 1.5: 1.5 from d1, 2.75 from d2 -> d3 = 1.5; d1 was never revisited
]


def test_backtracking_keeps_the_unchanged_prefix(tmp_path: Path) -> None:
    from attachments.trays import initial_state
    from tamp.attachment import ProblemContext
    from tamp.backtracking.chronological import ChronologicalBacktracker
    from tamp.hybrid import HybridSpace
    from tamp.loading import load

    scene = tmp_path / "short.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [6.0]\n[discs.d1]\nradius = 0.5\n'
                     '[discs.d2]\nradius = 0.5\n[discs.d3]\nradius = 1.0\n')
    problem = TRAYS / "coarse-3.pddl"
    loaded = load(DOMAIN, problem)
    context = ProblemContext(DOMAIN, problem, loaded.objects, loaded.init_atoms, loaded.goal_atoms,
                             {"scene": str(scene)})
    space = HybridSpace(loaded.task, loaded.bindings, initial_state(context), {"can-place": 4},
                        ChronologicalBacktracker(), trace=True)
    operators = {op.name: op for op in loaded.task.operators}

    def step(state, disc: str):
        operator = operators[f"(place {disc} t1)"]
        return space.realize(state, operator, operator.apply(state.symbolic))

    first = step(space.initial(), "d1")
    second = step(first, "d2")
    third = step(second, "d3")
    assert [(e.step, e.index, e.success, e.backtracking) for e in space.trace] == SHORT_TRAY_TRACE
    assert third.parent is not second  # d2 was moved: a new state for it ...
    assert third.parent.index == 2 and third.parent.witness == (4.25,)
    assert third.parent.parent is first  # ... on the very same state for d1, which kept its sample
    assert second.index == 1 and second.witness == (1.75,)  # the search's own branch is untouched
    assert third.index == 3 and third.witness == (1.5,)
    assert space.statistics.geometric_backtracks == 1
