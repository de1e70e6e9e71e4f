"""Every scenario's plan, written as a robot program, replays in a fresh world.

``tamp solve --program`` writes the script; running it builds a new PyBullet world from
the scene, executes every path, and exits 0 only when no motion collides and the goal
holds.  P3 and P4 take tens of seconds to minutes to plan and are marked slow.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PDDL = ROOT / "pddl" / "robot"
SEED = os.environ.get("ROBOT_TEST_SEED", "1")

SCENARIOS = ["demo1", "demo2", "p1_box", "p2_tray2",
             pytest.param("p3_tray3", marks=pytest.mark.slow), pytest.param("p4_tray4", marks=pytest.mark.slow),
             "p5_tray4", "p6_tray4"]


@pytest.mark.parametrize("problem", SCENARIOS)
def test_plan_replays_without_collision_and_reaches_the_goal(problem: str, tmp_path: Path) -> None:
    script = tmp_path / "plan_script.py"
    env = {**os.environ, "TAMP_ROBOT_SEED": SEED}
    solved = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(PDDL / "domain.pddl"),
                             str(PDDL / f"{problem}.pddl"), "--program", str(script), "-q"],
                            cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert solved.returncode == 0, solved.stdout + solved.stderr
    assert script.is_file(), solved.stdout
    replay = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert replay.returncode == 0, replay.stdout + replay.stderr
    assert "collisions: none" in replay.stdout
    assert "faults: none" in replay.stdout
    assert "goal: holds" in replay.stdout
    # The verdict rests on real checks: every motion was checked densely (1 cm), not skipped.
    counts = re.search(r"executed (\d+) actions, (\d+) motions, (\d+) configurations checked", replay.stdout)
    assert counts, replay.stdout
    actions, motions, checked = map(int, counts.groups())
    assert actions > 0 and motions >= actions and checked > 20 * motions
