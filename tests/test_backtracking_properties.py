"""Property tests: informed backtracking gives the chronological odometer's verdict.

Random small tray instances (the shipped trays package, 1-D and 2-D) and shelf instances
(tests/data/toys/shelf.py: a hand grabs items with a sampled grip and stows them on shelves
with a reach limit, and a goal checker may want a shelf tidy) are solved with both
backtrackers at random resolutions.  Both must agree on solvable or not (completeness
relative to the resolution), and every plan the informed mode finds is checked here from
the scene's numbers and the plan's witnesses, not with the packages' code.  The shelf runs
use three packages that tell the planner more or less (explained failures, declared or
diffed effects, nothing), so every path of the informed backtracker is exercised.

More examples: ``pytest -m slow tests/test_backtracking_properties.py``.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tamp.planner import solve

ROOT = Path(__file__).resolve().parent.parent
TRAYS_DOMAIN = ROOT / "pddl" / "trays" / "domain.pddl"
SHELF_PACKAGE = ROOT / "tests" / "data" / "toys" / "shelf.py"
FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
SLOW = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


# --- trays ------------------------------------------------------------------------------------

@st.composite
def tray_instances(draw):
    dimensions = draw(st.integers(1, 2))
    trays = {f"t{k}": [draw(st.floats(2.0, 9.0)) for _ in range(dimensions)]
             for k in range(1, draw(st.integers(1, 2)) + 1)}
    discs = {f"d{k}": draw(st.floats(0.5, 2.0)) for k in range(1, draw(st.integers(2, 4)) + 1)}
    goal = {disc: draw(st.sampled_from(sorted(trays))) for disc in discs}
    return trays, discs, goal, draw(st.integers(2, 6))


def _write_trays(directory: Path, trays: dict, discs: dict, goal: dict) -> Path:
    scene = "".join(f"[trays.{name}]\nlower = [{', '.join('0.0' for _ in size)}]\n"
                    f"upper = [{', '.join(repr(v) for v in size)}]\n" for name, size in trays.items())
    scene += "".join(f"[discs.{name}]\nradius = {radius!r}\n" for name, radius in discs.items())
    problem = directory / "random.pddl"
    (directory / "random.toml").write_text(scene)
    problem.write_text(f"(define (problem random) (:domain trays)\n  (:objects {' '.join(discs)} - disc "
                       f"{' '.join(trays)} - tray)\n  (:init {' '.join(f'(free {d})' for d in discs)})\n"
                       f"  (:goal (and {' '.join(f'(in {d} {t})' for d, t in goal.items())})))\n")
    return problem


def _check_trays(result, trays: dict, discs: dict, goal: dict) -> None:
    placements = result.search_result.states[-1].geometry.placements
    assert {disc: tray for disc, tray, _ in placements} == goal
    for disc, tray, centre in placements:
        r = discs[disc]
        assert all(r - 1e-9 <= c <= size - r + 1e-9 for c, size in zip(centre, trays[tray]))
    for (a, ta, ca), (b, tb, cb) in itertools.combinations(placements, 2):
        if ta == tb:
            assert math.dist(ca, cb) >= discs[a] + discs[b] - 1e-9


def _agree_on_trays(directory: Path, instance) -> None:
    trays, discs, goal, resolution = instance
    problem = _write_trays(directory, trays, discs, goal)
    verdicts = {}
    for mode in ("chronological", "informed"):
        result = solve(TRAYS_DOMAIN, problem, resolutions={"can-place": resolution}, backtracking=mode)
        verdicts[mode] = result.status
        if result.status == "solved":
            _check_trays(result, trays, discs, goal)
    assert verdicts["informed"] == verdicts["chronological"], (instance, verdicts)


@FAST
@given(instance=tray_instances())
def test_trays_verdicts_agree(tmp_path: Path, instance) -> None:
    _agree_on_trays(tmp_path, instance)


@pytest.mark.slow
@SLOW
@given(instance=tray_instances())
def test_trays_verdicts_agree_on_many_instances(tmp_path: Path, instance) -> None:
    _agree_on_trays(tmp_path, instance)


# --- shelves ----------------------------------------------------------------------------------

@st.composite
def shelf_instances(draw):
    shelves = {}
    for k in range(1, draw(st.integers(1, 2)) + 1):
        length = draw(st.floats(2.0, 7.0))
        shelves[f"s{k}"] = {"length": length, "reach": draw(st.floats(0.5, 1.0)) * length,
                            "slack": draw(st.floats(0.0, 2.5))}
    items = {f"i{k}": draw(st.floats(0.6, 2.2)) for k in range(1, draw(st.integers(1, 3)) + 1)}
    goal = {item: draw(st.sampled_from(sorted(shelves))) for item in items}
    tidy = sorted({shelf for shelf in goal.values() if draw(st.booleans())})
    package = draw(st.sampled_from(["shelf", "shelfdiff", "shelfplain"]))
    return shelves, items, goal, tidy, package, draw(st.integers(1, 3)), draw(st.integers(2, 5))


def _write_shelf(directory: Path, shelves: dict, items: dict, goal: dict, tidy: list, package: str) -> tuple[Path, Path]:
    domain = directory / f"{package}-domain.pddl"
    domain.write_text(_shelf_module().domain_text(package))
    problem = directory / "shelf-random.pddl"
    (directory / "shelf-random.json").write_text(json.dumps({"shelves": shelves, "items": items}))
    goals = " ".join(f"(stowed {i} {s})" for i, s in goal.items()) + " " + " ".join(f"(tidy {s})" for s in tidy)
    problem.write_text(f"(define (problem shelf-random) (:domain shelf)\n  (:objects {' '.join(items)} - item "
                       f"{' '.join(shelves)} - shelf)\n  (:init (hand-free) {' '.join(f'(on-floor {i})' for i in items)})\n"
                       f"  (:goal (and {goals})))\n")
    return domain, problem


def _shelf_module():
    import importlib.util
    import sys

    module = sys.modules.get("shelf_for_tests")
    if module is None:
        spec = importlib.util.spec_from_file_location("shelf_for_tests", SHELF_PACKAGE)
        module = importlib.util.module_from_spec(spec)
        sys.modules["shelf_for_tests"] = module
        spec.loader.exec_module(module)
    return module


def _check_shelf(result, shelves: dict, items: dict, goal: dict, tidy: list) -> None:
    """Recompute every grip and position from the plan's witnesses and the scene's numbers."""
    grips, stowed = {}, {}
    for step, detail in zip(result.plan, result.details):
        if step[0] == "grab":
            grips[step[1]] = detail["witness"]
            assert abs(grips[step[1]]) <= 0.3 * items[step[1]] + 1e-9
        else:
            item, shelf = step[1], step[2]
            x = detail["witness"]
            stowed[item] = (shelf, x)
            assert items[item] / 2 - 1e-9 <= x <= shelves[shelf]["length"] - items[item] / 2 + 1e-9
            assert x + grips[item] <= shelves[shelf]["reach"] + 1e-9
    assert {item: shelf for item, (shelf, _) in stowed.items()} == goal
    for (a, (sa, xa)), (b, (sb, xb)) in itertools.combinations(stowed.items(), 2):
        if sa == sb:
            assert abs(xa - xb) >= (items[a] + items[b]) / 2 - 1e-9
    for shelf in tidy:
        left, item = min((x - items[i] / 2, i) for i, (s, x) in stowed.items() if s == shelf)
        assert left <= shelves[shelf]["slack"] + 1e-9 and grips[item] <= -0.1 * items[item]


def _agree_on_shelves(directory: Path, instance) -> None:
    shelves, items, goal, tidy, package, grab_resolution, stow_resolution = instance
    domain, problem = _write_shelf(directory, shelves, items, goal, tidy, package)
    verdicts = {}
    for mode in ("chronological", "informed"):
        result = solve(domain, problem, attachments=(str(SHELF_PACKAGE),), backtracking=mode,
                       resolutions={"can-grab": grab_resolution, "can-stow": stow_resolution})
        verdicts[mode] = result.status
        if result.status == "solved":
            _check_shelf(result, shelves, items, goal, tidy)
    assert verdicts["informed"] == verdicts["chronological"], (instance, verdicts)


# A goal checker that only another grip can satisfy: the provenance must run through the place
# (which copies the grip) back to the grab.
GRIP_FOR_THE_GOAL = ({"s1": {"length": 3.0, "reach": 3.0, "slack": 1.0}}, {"i1": 1.0}, {"i1": "s1"}, ["s1"],
                     "shelf", 2, 2)
# Two items that fit only after the first moves (backtracking), and two that never fit.
TIGHT_SHELF = ({"s1": {"length": 5.5, "reach": 5.5, "slack": 0.2}}, {"i1": 2.0, "i2": 2.0},
               {"i1": "s1", "i2": "s1"}, [], "shelf", 2, 4)
IMPOSSIBLE_SHELF = ({"s1": {"length": 3.0, "reach": 3.0, "slack": 1.0}}, {"i1": 2.0, "i2": 2.0},
                    {"i1": "s1", "i2": "s1"}, [], "shelf", 2, 4)


@FAST
@given(instance=shelf_instances())
@example(instance=GRIP_FOR_THE_GOAL)
@example(instance=TIGHT_SHELF)
@example(instance=IMPOSSIBLE_SHELF)
def test_shelf_verdicts_agree(tmp_path: Path, instance) -> None:
    _agree_on_shelves(tmp_path, instance)


@pytest.mark.slow
@SLOW
@given(instance=shelf_instances())
def test_shelf_verdicts_agree_on_many_instances(tmp_path: Path, instance) -> None:
    _agree_on_shelves(tmp_path, instance)


def test_the_shelf_instances_include_both_verdicts_and_real_backtracking(tmp_path: Path) -> None:
    """Guard against a vacuous property: fixed instances that need backtracking, or have no plan."""
    for instance, status in ((TIGHT_SHELF, "solved"), (IMPOSSIBLE_SHELF, "unsolvable"), (GRIP_FOR_THE_GOAL, "solved")):
        shelves, items, goal, tidy, package, g, s = instance
        domain, problem = _write_shelf(tmp_path, shelves, items, goal, tidy, package)
        result = solve(domain, problem, attachments=(str(SHELF_PACKAGE),), backtracking="informed",
                       resolutions={"can-grab": g, "can-stow": s})
        assert result.status == status
        if status == "solved":
            assert result.statistics["geometry"]["geometric_backtracks"] >= 1
        _agree_on_shelves(tmp_path, instance)
