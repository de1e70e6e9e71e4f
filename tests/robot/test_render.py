"""Pictures and the plan-output hook, with real PyBullet TinyRenderer and Pillow."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image  # a dependency (pyproject.toml): a broken install fails here, it is not skipped

from attachments.robot.outputs import plan_outputs
from attachments.robot.workcell import Workcell
from test_program import build_demo_plan  # the same demo plan (tests/robot is on sys.path)


@pytest.fixture(scope="module")
def outputs(demo_cell: Workcell, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str], float]:
    """pick, place, move-hand-away with the left hand: program and pictures."""
    out = tmp_path_factory.mktemp("out")
    options = {"program": str(out / "plan_script.py"), "render": str(out / "render")}
    plan = build_demo_plan(demo_cell, both_cups=False, options=options)
    started = time.perf_counter()
    lines = plan_outputs(plan)
    return out, lines, time.perf_counter() - started


def test_plan_outputs_say_what_they_wrote(outputs: tuple[Path, list[str], float]) -> None:
    out, lines, _ = outputs
    script = out / "plan_script.py"
    assert lines == [
        f"robot program: {script} (run: python {script})",
        f"pictures: {out / 'render'}/ (4 PNG key frames, plan.gif)",
    ]
    assert script.is_file()


def test_key_frames_are_pictures_of_the_plan(outputs: tuple[Path, list[str], float]) -> None:
    out, _, seconds = outputs
    render = out / "render"
    names = sorted(path.name for path in render.glob("*.png"))
    assert names == ["frame_00_initial.png", "frame_01_pick.png", "frame_02_place.png", "frame_03_move-hand-away.png"]
    frames = [np.asarray(Image.open(render / name).convert("RGB"), dtype=float) for name in names]
    for frame in frames:
        assert frame.shape == (360, 480, 3)
        assert frame.std() > 20.0  # not blank
    # Each action changes the picture (an arm moved, a cup moved).
    for before, after in zip(frames, frames[1:]):
        assert np.abs(after - before).mean() > 0.2
    assert seconds < 60.0


def test_gif_animates_the_whole_plan(outputs: tuple[Path, list[str], float]) -> None:
    out, _, _ = outputs
    with Image.open(out / "render" / "plan.gif") as gif:
        assert gif.n_frames > 3 * 10  # about 12 per action
        assert gif.info.get("loop") == 0
        gif.seek(gif.n_frames // 2)
        middle = np.asarray(gif.convert("RGB"), dtype=float)
    assert middle.std() > 20.0


def test_a_plan_that_cannot_be_written_says_so(demo_cell: Workcell, tmp_path: Path) -> None:
    plan = build_demo_plan(demo_cell, both_cups=False,
                           options={"program": str(tmp_path / "p.py"), "render": str(tmp_path / "r")})
    bad = replace(plan.steps[0], args=("left", "top", "cup2\nimport os"))
    lines = plan_outputs(replace(plan, steps=(bad, *plan.steps[1:])))
    assert lines[0].startswith("robot program: not written: argument of pick 'cup2\\nimport os' is not a plain name")
    assert lines[1].startswith("pictures: not written: ")
    assert not (tmp_path / "p.py").exists()
    assert not (tmp_path / "r").exists()
