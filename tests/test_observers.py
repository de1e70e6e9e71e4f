"""Observed fluents (``observer`` in ``(:modules ...)``): their initial atoms come from the
package's initial state, each disagreement with the problem file is a warning, and the
plan starts from what the package sees (a toy package; the robot's are in tests/robot)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "attachments" / "observers"


def run(*extra: str, domain: Path = DATA / "domain.pddl") -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cli.main", "solve", str(domain), str(DATA / "problem.pddl"),
                           "--attachments", str(DATA / "shelves_pkg.py"), *extra],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_the_plan_starts_where_the_package_sees_the_box_and_each_difference_is_reported() -> None:
    done = run("--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["plan"] == ["(move box1 shelf2 shelf3)"]
    lines = [line for line in done.stderr.splitlines() if line.startswith("warning: initial state:")]
    assert lines == [
        "warning: initial state: (on-shelf box1 shelf1): the problem says it holds but shelves.on-shelf does not "
        "see it in the scene; the scene is followed",
        "warning: initial state: (on-shelf box1 shelf2): the problem does not say it but shelves.on-shelf sees it "
        "in the scene; the scene is followed",
        "warning: initial state: (on-shelf box2 shelf3): the problem does not say it but shelves.on-shelf sees it "
        "in the scene; the scene is followed",
    ]


def test_an_observer_declared_as_a_checker_is_an_input_error(tmp_path: Path) -> None:
    domain = tmp_path / "domain.pddl"
    domain.write_text((DATA / "domain.pddl").read_text().replace(
        "(on-shelf ?b - box ?s - shelf observer shelves.on-shelf)",
        "(on-shelf ?b - box ?s - shelf conditionchecker shelves.on-shelf)"))
    done = run(domain=domain)
    assert done.returncode == 2
    assert "is declared as a condition checker but shelves.on-shelf is an observer" in done.stderr


def test_objects_of_a_type_include_its_subtypes() -> None:
    from fast_downward.translate import pddl

    from tamp.observation import objects_of_type

    task = pddl.Task("d", "p", [], [pddl.Type("thing", "object"), pddl.Type("block", "thing")],
                     [pddl.TypedObject("a", "block"), pddl.TypedObject("t", "thing"), pddl.TypedObject("x", "object")],
                     [], [], [], pddl.Truth(), [], [], False)
    assert objects_of_type(task, "thing") == ["a", "t"]
    assert objects_of_type(task, "block") == ["a"]
    assert objects_of_type(task, "object") == ["a", "t", "x"]
