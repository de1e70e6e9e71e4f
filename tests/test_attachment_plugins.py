"""Attachment packages from outside the project: a file, a module, a Python path, an entry point.

tests/data/attachments/outside_pkg.py is written as a third party would write it (rings on a
rail of pegs, a JSON scene), using only ``tamp.attachment``.  The entry-point tests build a real
installed distribution (a ``*.dist-info`` folder with ``entry_points.txt``) in a temporary
folder and run ``tamp`` in a child process with that folder on PYTHONPATH, so that
``importlib.metadata`` finds it exactly as it finds pip-installed packages.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import helpers

from tamp.planner import solve

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "attachments"
OUTSIDE = DATA / "outside_pkg.py"
PEGS = DATA / "pegs"
HOOKS = DATA / "hooks"


def tamp_process(*args: str | Path, pythonpath: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    return subprocess.run([sys.executable, "-m", "cli.main", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=60)


def tamp(*args: str | Path) -> tuple[int, str]:
    return helpers.run_tamp_in_process(*args)


# Rail of 5 pegs; ring a covers 2 pegs (4 possible first pegs), ring b covers 3 (3 possible).
# The package maps v to first peg int(v * starts).  Resolution 8; v = 1/2 1/4 3/4 1/8 5/8 3/8 7/8 1/16:
#   a's first peg by index: 2 1 3 0 2 1 3 0        b's: 1 0 2 0 1 1 2 0
# a at index 0 covers 2-3: every b (0-2, 1-3, 2-4) overlaps: 8 failures; backtracking moves a to
# index 1 (pegs 1-2): 8 failures again; a to index 2 (pegs 3-4): b index 0 (1-3) fails, index 1
# (0-2) fits.  #conf 4, #fail conf 17, #conf bt 3, #fail c bt 9.  That is the odometer's walk
# (--backtracking chronological): the package explains no failure, so the informed mode would
# suspect every earlier choice as well, but cuts the episode at its budget and tries b first.
PEGS_COUNTERS = {"conf": 4, "fail_conf": 17, "conf_bt": 3, "fail_conf_bt": 9}


def check_pegs_result(payload: dict) -> None:
    assert payload["status"] == "solved"
    assert payload["plan"] == ["(hang a r1)", "(hang b r1)"]
    assert [(s["cursor_index"], s["witness"]) for s in payload["steps"]] == [(2, 3), (1, 0)]
    geometry = payload["statistics"]["geometry"]
    assert {k: geometry[k] for k in PEGS_COUNTERS} == PEGS_COUNTERS
    assert geometry["resolution"] == "8"  # the outside checker's own default


def test_outside_file_by_registered_name() -> None:
    code, output = tamp("solve", PEGS / "domain.pddl", PEGS / "two-rings.pddl", "--attachments", OUTSIDE, "--json",
                        "--backtracking", "chronological")
    assert code == 0, output
    check_pegs_result(json.loads(output))


def test_outside_file_through_solve() -> None:
    result = solve(PEGS / "domain.pddl", PEGS / "two-rings.pddl", attachments=(str(OUTSIDE),))
    assert result.status == "solved"
    assert result.search_result.states[-1].geometry.hung == (("a", "r1", 3), ("b", "r1", 0))


def test_outside_file_needs_loading() -> None:
    code, output = tamp("solve", PEGS / "domain.pddl", PEGS / "two-rings.pddl")
    assert code == 2
    assert "unknown attachment 'pegs.can-hang'" in output and "--attachments" in output


def test_outside_problem_without_backtracking_is_unsolvable() -> None:
    code, output = tamp("solve", PEGS / "domain.pddl", PEGS / "two-rings.pddl", "--attachments", OUTSIDE,
                        "--no-geometric-backtracking", "-q")
    assert code == 3, output


def test_outside_resolution_option_reaches_the_outside_checker() -> None:
    # At resolution 2 (first pegs 2, 1 for a) the rings never fit, even with backtracking.
    code, output = tamp("solve", PEGS / "domain.pddl", PEGS / "two-rings.pddl", "--attachments", OUTSIDE,
                        "--resolution", "can-hang=2", "-q")
    assert code == 3, output


def test_the_same_file_named_twice_is_loaded_once() -> None:
    relative = os.path.relpath(OUTSIDE)
    code, output = tamp("solve", PEGS / "domain.pddl", PEGS / "two-rings.pddl", "--attachments", OUTSIDE,
                        "--attachments", relative, "-q")
    assert code == 0, output


def test_two_different_packages_of_one_name_are_refused(tmp_path: Path) -> None:
    twin = tmp_path / "twin.py"
    twin.write_text(OUTSIDE.read_text())
    code, output = tamp("attachments", "--attachments", OUTSIDE, "--attachments", twin)
    assert code == 2
    assert "two attachment packages are named 'pegs'" in output and str(twin) in output


def test_outside_package_listed_by_tamp_attachments() -> None:
    code, output = tamp("attachments", "--attachments", OUTSIDE, "--json")
    assert code == 0, output
    rows = {row["name"]: row for row in json.loads(output)}
    assert rows["pegs.can-hang"]["kind"] == "checker" and rows["pegs.can-hang"]["arity"] == 2
    assert rows["pegs.is-hung"]["kind"] == "effect"
    assert rows["pegs.can-hang"]["origin"] == str(OUTSIDE)
    assert rows["pegs.can-hang"]["summary"].startswith("The first peg for the ring")
    assert "trays.can-place" in rows  # the built-in package is still there


def test_outside_module_by_python_path() -> None:
    # The domain names outside_pkg:can_hang and outside_pkg:is_hung; no --attachments at all.
    done = tamp_process("solve", PEGS / "domain-paths.pddl", PEGS / "two-rings.pddl", "--json",
                        "--backtracking", "chronological", pythonpath=DATA)
    assert done.returncode == 0, done.stderr
    check_pegs_result(json.loads(done.stdout))


def test_outside_module_by_module_name() -> None:
    done = tamp_process("solve", PEGS / "domain.pddl", PEGS / "two-rings.pddl", "--attachments", "outside_pkg",
                        "--json", "--backtracking", "chronological", pythonpath=DATA)
    assert done.returncode == 0, done.stderr
    check_pegs_result(json.loads(done.stdout))


def test_python_path_without_the_module_on_the_path() -> None:
    done = tamp_process("solve", PEGS / "domain-paths.pddl", PEGS / "two-rings.pddl")
    assert done.returncode == 2
    assert "cannot import module 'outside_pkg'" in done.stderr and "Traceback" not in done.stderr


# --- entry points of an installed distribution ---------------------------------------------------
def install_fake_dist(target: Path, entry_points: str | None = None) -> Path:
    """Copy tests/data/attachments/fake_dist (a dist-info folder and its module) into ``target``."""
    shutil.copytree(DATA / "fake_dist", target, dirs_exist_ok=True)
    if entry_points is not None:
        (target / "fake_dist-0.1.dist-info" / "entry_points.txt").write_text(entry_points)
    return target


def test_installed_entry_point_appears_in_tamp_attachments(tmp_path: Path) -> None:
    site = install_fake_dist(tmp_path / "site")
    done = tamp_process("attachments", "--json", pythonpath=site)
    assert done.returncode == 0, done.stderr
    rows = {row["name"]: row for row in json.loads(done.stdout)}
    assert rows["hooks.can-hook"]["origin"] == "entry point 'hooks' of fake-dist"
    assert rows["hooks.can-hook"]["kind"] == "checker" and rows["hooks.can-hook"]["arity"] == 1
    assert "fake-dist marker" in rows["hooks.can-hook"]["summary"]
    assert rows["hooks.is-hooked"]["kind"] == "effect"
    assert rows["trays.can-place"]["origin"] == "entry point 'trays' of tamp-planner"
    table = tamp_process("attachments", pythonpath=site)
    assert table.returncode == 0
    assert any(line.startswith("hooks.can-hook") and "fake-dist" in line for line in table.stdout.splitlines())


def test_without_the_distribution_the_entry_point_is_absent(tmp_path: Path) -> None:
    done = tamp_process("attachments", "--json", pythonpath=tmp_path)
    assert done.returncode == 0, done.stderr
    names = {row["name"] for row in json.loads(done.stdout)}
    assert "hooks.can-hook" not in names and "trays.can-place" in names


def test_installed_entry_point_serves_a_domain(tmp_path: Path) -> None:
    site = install_fake_dist(tmp_path / "site")
    done = tamp_process("solve", HOOKS / "domain.pddl", HOOKS / "two-coats.pddl", "--json", pythonpath=site)
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    assert payload["plan"] == ["(hook c1)", "(hook c2)"]
    assert payload["statistics"]["geometry"]["resolution"] == "3"
    absent = tamp_process("solve", HOOKS / "domain.pddl", HOOKS / "two-coats.pddl")
    assert absent.returncode == 2 and "unknown attachment 'hooks.can-hook'" in absent.stderr


def test_entry_point_that_fails_to_load(tmp_path: Path) -> None:
    site = install_fake_dist(tmp_path / "site", "[tamp.attachments]\nhooks = no_such_module_in_fake_dist\n")
    done = tamp_process("attachments", pythonpath=site)
    assert done.returncode == 2
    assert "entry point 'hooks' of fake-dist" in done.stderr and "failed to load" in done.stderr
    assert "Traceback" not in done.stderr


def test_entry_point_holding_no_package(tmp_path: Path) -> None:
    site = install_fake_dist(tmp_path / "site", "[tamp.attachments]\nhooks = json\n")
    done = tamp_process("attachments", pythonpath=site)
    assert done.returncode == 2
    assert "holds no AttachmentPackage" in done.stderr


def test_entry_point_whose_package_name_is_taken(tmp_path: Path) -> None:
    site = install_fake_dist(tmp_path / "site", "[tamp.attachments]\nhooks = fake_trays\n")
    (site / "fake_trays.py").write_text("from tamp.attachment import AttachmentPackage\n"
                                        "imposter = AttachmentPackage('trays')\n")
    done = tamp_process("attachments", pythonpath=site)
    assert done.returncode == 2
    assert "two attachment packages are named 'trays'" in done.stderr


@pytest.mark.parametrize("source", [OUTSIDE, DATA / "flaky_pkg.py"])
def test_loading_a_file_does_not_change_the_builtin_package(source: Path) -> None:
    code, output = tamp("solve", ROOT / "pddl" / "trays" / "domain.pddl", ROOT / "pddl" / "trays" / "tight-2.pddl",
                        "--attachments", source, "--json", "--backtracking", "chronological")
    assert code == 0, output
    assert json.loads(output)["statistics"]["geometry"]["conf"] == 5  # the paper's odometer, as by hand
