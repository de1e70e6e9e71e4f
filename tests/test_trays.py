"""The trays problems end to end: tight ones need geometric backtracking, roomy ones none.

Tight problems: the first samples of the early discs block the later ones, so they are solved
with geometric backtracking and reported unsolvable without it (``tamp solve`` exit 3).  Roomy
problems (the seed paper's P5/P6: spare room on the tray) are solved with ``#conf bt`` = 0,
identically with and without backtracking.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import helpers

from tamp.planner import PlanResult, solve

ROOT = Path(__file__).resolve().parent.parent
TRAYS = ROOT / "pddl" / "trays"
DOMAIN = TRAYS / "domain.pddl"
HAND_DOMAIN = TRAYS / "hand-domain.pddl"

# (domain, problem, number of place actions, extra --resolution); all at the default 16 unless given.
TIGHT = [
    (DOMAIN, "tight-2.pddl", 2, None),
    (DOMAIN, "tight-3.pddl", 3, None),
    (DOMAIN, "tight-2d-3.pddl", 3, None),
    (DOMAIN, "tight-2d-4.pddl", 4, None),
    (DOMAIN, "coarse-3.pddl", 3, 4),
    (HAND_DOMAIN, "hand-tight-2.pddl", 2, None),
    (HAND_DOMAIN, "hand-tight-2.pddl", 2, 4),
]
TIGHT_IDS = [f"{p.removesuffix('.pddl')}{'' if r is None else f'@{r}'}" for _, p, _, r in TIGHT]
ROOMY = ["roomy-2.pddl", "roomy-2d-3.pddl"]


def run(domain: Path, problem: str, resolution: int | None = None, backtracking: bool = True,
        scene: Path | None = None) -> PlanResult:
    return solve(domain, TRAYS / problem, resolutions={"can-place": resolution} if resolution else None,
                 geometric_backtracking=backtracking, options={"scene": str(scene)} if scene else None)


def tamp(*args: str | Path) -> tuple[int, str]:
    return helpers.run_tamp_in_process(*args)


def resolution_args(resolution: int | None) -> list[str]:
    return [] if resolution is None else ["--resolution", f"can-place={resolution}"]


def assert_valid_placements(result: PlanResult, scene: Path) -> None:
    """Every disc inside its tray and clear of the others (checked here, not by the package)."""
    data = tomllib.loads(scene.read_text())
    placements = result.search_result.states[-1].geometry.placements
    assert sorted(disc for disc, _, _ in placements) == sorted(data["discs"])
    for disc, tray, centre in placements:
        r = data["discs"][disc]["radius"]
        box = data["trays"][tray]
        assert len(centre) == len(box["lower"])
        assert all(lo + r - 1e-9 <= c <= hi - r + 1e-9 for c, lo, hi in zip(centre, box["lower"], box["upper"]))
    for (a, ta, ca), (b, tb, cb) in itertools.combinations(placements, 2):
        if ta == tb:
            assert math.dist(ca, cb) >= data["discs"][a]["radius"] + data["discs"][b]["radius"] - 1e-9


@pytest.mark.parametrize("domain, problem, discs, resolution", TIGHT, ids=TIGHT_IDS)
def test_tight_problem_is_solved_with_geometric_backtracking(domain: Path, problem: str, discs: int,
                                                            resolution: int | None) -> None:
    result = run(domain, problem, resolution)
    assert result.status == "solved"
    places = [step for step in result.plan if step[0] == "place"]
    assert sorted(step[1] for step in places) == [f"d{k}" for k in range(1, discs + 1)]
    geometry = result.statistics["geometry"]
    assert geometry["conf_bt"] > 0 and geometry["geometric_backtracks"] >= 1
    assert_valid_placements(result, (TRAYS / problem).with_suffix(".toml"))
    # The paper's odometer never gives a sequence up while it has samples left: geometry, not the
    # symbolic search, does the work.  (Informed episodes have a budget; a cut one lets the
    # search try other orders first.)
    chronological = solve(domain, TRAYS / problem, resolutions={"can-place": resolution} if resolution else None,
                          backtracking="chronological")
    assert chronological.status == "solved" and chronological.statistics["geometry"]["sym_bt"] == 0


@pytest.mark.parametrize("domain, problem, discs, resolution", TIGHT, ids=TIGHT_IDS)
def test_tight_problem_is_unsolvable_without_geometric_backtracking(domain: Path, problem: str, discs: int,
                                                                   resolution: int | None) -> None:
    result = run(domain, problem, resolution, backtracking=False)
    assert result.status == "unsolvable" and result.plan == []
    geometry = result.statistics["geometry"]
    assert geometry["conf_bt"] == 0 and geometry["fail_conf_bt"] == 0 and geometry["geometric_backtracks"] == 0
    assert geometry["geometric_backtracking"] is False
    assert geometry["sym_bt"] > 0  # every order of the discs was tried


@pytest.mark.parametrize("domain, problem, discs, resolution", TIGHT, ids=TIGHT_IDS)
def test_tight_problem_exit_codes(domain: Path, problem: str, discs: int, resolution: int | None) -> None:
    code, output = tamp("solve", domain, TRAYS / problem, *resolution_args(resolution))
    assert code == 0, output
    assert "Solution found." in output and "geometric backtracking informed" in output
    code, output = tamp("solve", domain, TRAYS / problem, *resolution_args(resolution), "--no-geometric-backtracking")
    assert code == 3, output
    assert "No plan exists" in output and "geometric backtracking off" in output


def test_tight_exit_code_in_a_real_process() -> None:
    for flags, expected in (([], 0), (["--no-geometric-backtracking"], 3)):
        done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(TRAYS / "tight-3.pddl"),
                               "-q", *flags], capture_output=True, text=True, cwd=ROOT, timeout=60)
        assert done.returncode == expected, done.stdout + done.stderr
        assert "Traceback" not in done.stderr


def test_coarse_3_needs_backtracking_only_at_a_coarse_resolution() -> None:
    # At its default resolution 16, the small discs find room beside d1's first sample.
    result = run(DOMAIN, "coarse-3.pddl")
    assert result.status == "solved" and result.statistics["geometry"]["conf_bt"] == 0


# roomy-2: tray [0, 9], radius 1, centre 1 + 7v.  d1 at v = 1/2 (4.5).  d2: 4.5 (on d1), 2.75 and
# 6.25 (1.75 away), then 1.875 (2.625 away): #conf 2, #fail conf 3.
# roomy-2d-3: 8 x 8, radius 1, centre (1 + 6x, 1 + 6y) for the Halton point (x, y).
# d1 at (1/2, 1/3) -> (4, 3).  d2: (4, 3) fails, (1/4, 2/3) -> (2.5, 5) is 2.5 away.  d3: (4, 3)
# and (2.5, 5) fail, (3/4, 1/9) -> (5.5, 1.67) is 2.007 from d1: #conf 3, #fail conf 3.
ROOMY_COUNTERS = {"roomy-2.pddl": (2, 3), "roomy-2d-3.pddl": (3, 3)}


@pytest.mark.parametrize("problem", ROOMY)
@pytest.mark.parametrize("backtracking", [True, False], ids=["bt", "no-bt"])
def test_roomy_problem_needs_no_backtracking(problem: str, backtracking: bool) -> None:
    result = run(DOMAIN, problem, backtracking=backtracking)
    assert result.status == "solved"
    geometry = result.statistics["geometry"]
    assert geometry["conf_bt"] == 0 and geometry["fail_conf_bt"] == 0 and geometry["geometric_backtracks"] == 0
    assert (geometry["conf"], geometry["fail_conf"]) == ROOMY_COUNTERS[problem]
    assert geometry["plans"] == geometry["acts"] == len(result.plan) and geometry["sym_bt"] == 0
    assert_valid_placements(result, (TRAYS / problem).with_suffix(".toml"))


@pytest.mark.parametrize("problem", ROOMY)
def test_roomy_problem_on_the_command_line(problem: str) -> None:
    code, output = tamp("solve", DOMAIN, TRAYS / problem)
    assert code == 0, output
    assert "#conf bt 0, #fail c bt 0" in output


def test_scene_option_replaces_the_problems_own_scene() -> None:
    # tight-2's discs in roomy-2's tray: no backtracking needed any more.
    result = run(DOMAIN, "tight-2.pddl", scene=TRAYS / "roomy-2.toml")
    assert result.status == "solved"
    assert result.statistics["geometry"]["conf_bt"] == 0


def test_a_physically_impossible_tray_is_unsolvable_even_with_backtracking(tmp_path: Path) -> None:
    # Three discs of diameter 2 in a tray of length 5.5: backtracking tries every combination of
    # samples along every order of the discs, then the search gives up.
    scene = tmp_path / "small.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [5.5]\n'
                     + "".join(f"[discs.d{k}]\nradius = 1.0\n" for k in (1, 2, 3)))
    code, output = tamp("solve", DOMAIN, TRAYS / "tight-3.pddl", "--scene", scene)
    assert code == 3, output
    assert "geometric backtracking informed" in output


def test_json_output_reports_the_backtracked_choices() -> None:
    code, output = tamp("solve", DOMAIN, TRAYS / "tight-2.pddl", "--json", "--trace")
    assert code == 0, output
    payload = json.loads(output)
    assert payload["plan"] == ["(place d1 t1)", "(place d2 t1)"]
    assert payload["steps"] == [{"action": "(place d1 t1)", "cursor_index": 3, "witness": [1.3125]},
                                {"action": "(place d2 t1)", "cursor_index": 14, "witness": [3.34375]}]
    trace, geometry = payload["statistics"]["trace"], payload["statistics"]["geometry"]
    calls = [event for event in trace if event["source"] == "call"]
    assert len(calls) == geometry["conf"] + geometry["fail_conf"]  # one "call" entry per checker call
    assert len(trace) == len(calls) + geometry["cache_hits"] + geometry["nogood_hits"]
    assert geometry["resolution"] == "16"
    # The paper's odometer: the same choices, with every attempt a call (5 found, 62 failed).
    code, output = tamp("solve", DOMAIN, TRAYS / "tight-2.pddl", "--json", "--trace", "--backtracking",
                        "chronological")
    payload = json.loads(output)
    assert len(payload["statistics"]["trace"]) == 5 + 62
    assert all(event["source"] == "call" for event in payload["statistics"]["trace"])


def _solve_in_process(problem: str, domain: Path, seed: str) -> dict:
    env = {**os.environ, "PYTHONHASHSEED": seed}
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(domain), str(TRAYS / problem), "--json",
                           "--trace"], capture_output=True, text=True, cwd=ROOT, env=env, timeout=60)
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    geometry = {k: v for k, v in payload["statistics"]["geometry"].items() if "time" not in k}
    return {"plan": payload["plan"], "steps": payload["steps"], "geometry": geometry,
            "trace": payload["statistics"]["trace"]}


@pytest.mark.parametrize("problem, domain", [("tight-2d-4.pddl", DOMAIN), ("hand-tight-2.pddl", HAND_DOMAIN)])
def test_same_problem_twice_gives_the_same_plan_and_counters(problem: str, domain: Path) -> None:
    first = _solve_in_process(problem, domain, "1")
    second = _solve_in_process(problem, domain, "2")  # another hash seed: no set-order luck
    assert first == second
    assert first["geometry"]["conf_bt"] > 0


def test_scene_missing_an_object_is_an_input_error(tmp_path: Path) -> None:
    scene = tmp_path / "partial.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [4.5]\n[discs.d1]\nradius = 1.0\n')
    code, output = tamp("solve", DOMAIN, TRAYS / "tight-2.pddl", "--scene", scene)
    assert code == 2 and "no entry for disc 'd2'" in output and "Traceback" not in output


def test_scene_that_is_not_toml_is_an_input_error(tmp_path: Path) -> None:
    scene = tmp_path / "broken.toml"
    scene.write_text("[trays.t1\nlower = ")
    code, output = tamp("solve", DOMAIN, TRAYS / "tight-2.pddl", "--scene", scene)
    assert code == 2 and "not valid TOML" in output and "Traceback" not in output


@pytest.mark.parametrize("disc, tray, message", [
    ("radius = -1.0", "lower = [0.0]\nupper = [4.5]", "'radius' must be positive"),
    ("radius = 0", "lower = [0.0]\nupper = [4.5]", "'radius' must be positive"),
    ("radius = true", "lower = [0.0]\nupper = [4.5]", "missing finite number 'radius'"),
    ("radius = 1.0", "lower = [5.0]\nupper = [0.5]", "'lower' number must be below its 'upper'"),
    ("radius = 1.0", "lower = [0.0, 0.0, 0.0]\nupper = [1.0, 1.0, 1.0]", "1 or 2 numbers"),
    ("radius = nan", "lower = [0.0]\nupper = [4.5]", "missing finite number 'radius'"),
    ("radius = 1.0", "lower = [nan]\nupper = [4.5]", "lists 'lower' and 'upper' of finite numbers"),
    ("radius = 1.0", "lower = [0.0]\nupper = [inf]", "lists 'lower' and 'upper' of finite numbers"),
], ids=["negative", "zero", "bool", "upside-down", "3-d", "nan-radius", "nan-lower", "inf-upper"])
def test_nonsense_scene_values_are_input_errors(tmp_path: Path, disc: str, tray: str, message: str) -> None:
    scene = tmp_path / "odd.toml"
    scene.write_text(f"[trays.t1]\n{tray}\n[discs.d1]\n{disc}\n[discs.d2]\nradius = 1.0\n")
    code, output = tamp("solve", DOMAIN, TRAYS / "tight-2.pddl", "--scene", scene)
    assert code == 2, output
    assert message in output and str(scene) in output and "Traceback" not in output


@pytest.mark.parametrize("text", ["trays = 5\n", "[trays]\nt1 = 3\n", "discs = [1, 2]\n"])
def test_a_scene_whose_tables_are_not_tables_is_an_input_error(tmp_path: Path, text: str) -> None:
    scene = tmp_path / "flat.toml"
    scene.write_text(text)
    code, output = tamp("solve", DOMAIN, TRAYS / "tight-2.pddl", "--scene", scene)
    assert code == 2 and str(scene) in output and "must be tables" in output and "Traceback" not in output
