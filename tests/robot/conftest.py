"""Shared fixtures for the robot-geometry tests: real PyBullet, FCL, OMPL.

Workcells are built once per session: loading the arms and hulls takes a
fraction of a second, and OMPL's seed is process-wide (motion.seed_ompl), so
every workcell here uses the same seed.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
if str(REPO_ROOT) not in sys.path:  # plain `pytest` without an installed package
    sys.path.insert(0, str(REPO_ROOT))

from attachments.robot.workcell import Workcell  # noqa: E402

SCENES = REPO_ROOT / "scenes"
# Override to check that the tests do not depend on one lucky seed.
SEED = int(os.environ.get("ROBOT_TEST_SEED", "1"))


@pytest.fixture(scope="session")
def demo_cell() -> Workcell:
    cell = Workcell.from_scene_file(SCENES / "demo1.toml", seed=SEED, contact_shapes=True)
    yield cell
    cell.close()


@pytest.fixture(scope="session")
def box_cell() -> Workcell:
    cell = Workcell.from_scene_file(SCENES / "p1_box.toml", seed=SEED, contact_shapes=True)
    yield cell
    cell.close()
