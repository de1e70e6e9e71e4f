"""Generated robot programs, run for real: PyBullet, FCL, a Python subprocess.

The plans here are built by calling the geometric primitives directly on
scenes/demo1.toml (the package's own state type is not needed): each state
is wrapped in a small frozen value with `.cell` and `.geometry`, which is
all the program writer reads. `build_demo_plan` is also used by
test_render.py.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pytest

from attachments.robot.primitives import (
    apply_move_hand_away,
    apply_pick,
    apply_place,
    plan_move_hand_away,
    plan_pick,
    plan_place,
)
from attachments.robot.program import ProgramError, check_name, robot_program, run_program, write_program
from attachments.robot.sim_robot import SimRobot
from attachments.robot.workcell import Workcell
from tamp.attachment import PlanStep, ProblemContext, SolvedPlan

SCENE = Path(__file__).resolve().parents[2] / "scenes" / "demo1.toml"
GOAL = frozenset({("in", "cup2", "red-left"), ("in", "cup1", "green-right")})
# Left arm reaching forward and down: its hand is 4 cm inside the table.
INTO_THE_TABLE = (0.0, 1.2, 0.0, -1.2, 0.0, 2.0, 0.785)


@dataclass(frozen=True)
class StandInState:
    """What the planner's RobotState offers the program writer."""

    cell: Any
    geometry: Any


def van_der_corput(i: int, base: int = 2) -> float:
    value, denominator = 0.0, 1.0
    while i:
        denominator *= base
        i, digit = divmod(i, base)
        value += digit / denominator
    return value


def build_demo_plan(cell: Workcell, both_cups: bool = True, options: dict[str, str] | None = None) -> SolvedPlan:
    """pick cup2 (left), place it in red-left, move the left hand away; then
    the same for cup1 with the right hand into green-right."""
    state = cell.initial_state()
    start = state
    steps: list[PlanStep] = []

    def record(action: str, args: tuple[str, ...], index: int | None, witness: Any, after: Any) -> Any:
        steps.append(PlanStep(action, args, index, witness, StandInState(cell, after)))
        return after

    plan_items = [("left", "cup2", "red-left")] + ([("right", "cup1", "green-right")] if both_cups else [])
    for hand, obj, region in plan_items:
        index, pick = next((i, w) for i in range(1, 33)
                           if (w := plan_pick(cell, state, hand, "top", obj, (van_der_corput(i),))) is not None)
        state = record("pick", (hand, "top", obj), index, pick, apply_pick(state, pick))
        index, place = next((i, w) for i in range(1, 33)
                            if (w := plan_place(cell, state, hand, region, obj,
                                                (van_der_corput(i), van_der_corput(i, 3)))) is not None)
        state = record("place", (hand, region, obj), index, place, apply_place(state, place))
        away = plan_move_hand_away(cell, state, hand, obj)
        assert away is not None
        state = record("move-hand-away", (hand, obj), None, away, apply_move_hand_away(state, away))
    goal = GOAL if both_cups else frozenset({("in", "cup2", "red-left")})
    context = ProblemContext(SCENE.parent / "domain.pddl", SCENE.parent / "demo1.pddl", {}, frozenset(), goal,
                             dict(options or {}))
    return SolvedPlan(context, StandInState(cell, start), tuple(steps))


def run_script(path: Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(path)], cwd=cwd or path.parent, capture_output=True, text=True,
                          timeout=120)


@pytest.fixture(scope="module")
def demo_plan(demo_cell: Workcell) -> SolvedPlan:
    return build_demo_plan(demo_cell)


def test_generated_script_replays_the_plan(demo_plan: SolvedPlan, tmp_path: Path) -> None:
    script = tmp_path / "out" / "plan_script.py"
    text = write_program(demo_plan, script)
    assert script.read_text() == text
    # One commented segment per action, the paths as numeric literals.
    assert text.count("# --- step ") == len(demo_plan.steps) == 6
    assert "# --- step 1: pick(left, top, cup2): open the fingers, RRT path" in text
    assert "path1_1 = [\n    [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]," in text
    assert "robot.execute_path('left', path1_1, shorten=True)" in text
    assert repr(str(SCENE)) in text
    result = run_script(script, cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "collisions: none" in result.stdout
    assert "faults: none" in result.stdout
    assert "goal: holds (2 atoms)" in result.stdout


def test_a_path_through_the_table_is_reported(demo_cell: Workcell, demo_plan: SolvedPlan, tmp_path: Path) -> None:
    assert demo_cell.world.tcp_pose("left", INTO_THE_TABLE).position[2] < demo_cell.scene.tables[0].top_z
    pick_step = demo_plan.steps[0]
    transit = pick_step.witness.transit_path
    tampered = replace(pick_step.witness, transit_path=(transit[0], INTO_THE_TABLE, *transit[1:]))
    plan = replace(demo_plan, steps=(replace(pick_step, witness=tampered), *demo_plan.steps[1:]))
    script = tmp_path / "plan_script.py"
    write_program(plan, script)
    result = run_script(script)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "collisions: 1" in result.stdout
    line = next(line for line in result.stdout.splitlines() if line.startswith("  step 1 pick(left, top, cup2)"))
    assert "execute_path" in line and "left/panda_hand with table" in line
    assert "goal: holds" in result.stdout  # the shortened path still got there


HOSTILE_NAMES = [
    'x\nimport os; os.system("touch {marker}")',
    '"); import os; os.system("touch {marker}") #',
    "cup2\n",  # `^...$` with re.match lets a trailing newline through
    "cup2'",
    "Cup2",
    "",
]


@pytest.mark.parametrize("template", HOSTILE_NAMES)
@pytest.mark.parametrize("where", ["argument", "object", "goal"])
def test_hostile_names_are_refused(demo_plan: SolvedPlan, tmp_path: Path, template: str, where: str) -> None:
    marker = tmp_path / "pwned"
    name = template.format(marker=marker)
    pick_step = demo_plan.steps[0]
    if where == "argument":
        plan = replace(demo_plan, steps=(replace(pick_step, args=("left", "top", name)), *demo_plan.steps[1:]))
    elif where == "object":
        step = replace(pick_step, witness=replace(pick_step.witness, obj=name))
        plan = replace(demo_plan, steps=(step, *demo_plan.steps[1:]))
    else:
        plan = replace(demo_plan, context=replace(demo_plan.context, goal=frozenset({("in", name, "red-left")})))
    script = tmp_path / "plan_script.py"
    with pytest.raises(ProgramError, match="is not a plain name"):
        write_program(plan, script)
    assert not script.exists()
    assert not marker.exists()


def test_names_are_matched_whole() -> None:
    assert check_name("move-hand-away", "action") == "move-hand-away"
    assert check_name("cup_2", "object") == "cup_2"
    for bad in ("cup2\n", "cup 2", "cup2;", "ümlaut", 3):
        with pytest.raises(ProgramError):
            check_name(bad, "object")


def test_hostile_file_names_do_not_break_the_script(demo_plan: SolvedPlan, demo_cell: Workcell,
                                                     tmp_path: Path) -> None:
    """Paths are data in the script (repr literals): quotes, a newline and a
    comment sign in the scene's and the script's folder change nothing."""
    folder = tmp_path / 'evil\'"\n); import os; os.system("touch pwned") #'
    folder.mkdir()
    marker = folder / "pwned"  # where the payload would create it (the script runs in its folder)
    scene = folder / "demo1.toml"
    shutil.copy(SCENE, scene)
    # A plain geometric state (no workcell): the writer takes the scene from the "scene" option.
    plan = replace(demo_plan, initial_state=demo_plan.initial_state.geometry,
                   context=replace(demo_plan.context, options={"scene": str(scene)}))
    script = folder / "plan_script.py"
    write_program(plan, script)
    result = run_script(script)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "goal: holds" in result.stdout
    assert not marker.exists()


def test_unmet_goal_fails(demo_cell: Workcell, demo_plan: SolvedPlan, capsys: pytest.CaptureFixture[str]) -> None:
    """Only the first pick: cup2 is still in the hand, cup1 where it was."""
    program = robot_program(replace(demo_plan, steps=demo_plan.steps[:1]))
    with SimRobot(program.scene_path) as robot:
        run_program(program, robot)
        status = robot.finish(program.goal)
    out = capsys.readouterr().out
    assert status == 1
    assert "collisions: none" in out
    assert "goal: FAILS (in cup1 green-right): cup1 stands at (0.600, -0.060)" in out
    assert "(in cup2 red-left): cup2 is held by left" in out


def test_sim_robot_faults() -> None:
    with SimRobot(SCENE) as robot:
        robot.begin_action(1, "pick", ["left", "top", "cup2"])
        robot.grasp("left", "cup2", 0.035)  # the hand is still at home
        robot.execute_path("left", [(0.5, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)])  # starts 0.5 rad away
        robot.release("left", "cup2")
        report = robot.report()
    assert not report.ok
    assert any("grasp cup2 with left: the hand is not around it" in fault for fault in report.faults)
    assert any("the path starts 0.500 rad away" in fault for fault in report.faults)
    assert any("release cup2 from left: left does not grip it" in fault for fault in report.faults)
    assert report.collisions == ()
    assert all(fault.startswith("step 1 pick(left, top, cup2): ") for fault in report.faults)


def test_the_audit_rejects_any_other_call_or_import() -> None:
    from attachments.robot.program import _audit

    _audit("import sys\nrobot = SimRobot('s.toml')\nrobot.move_hand('left', 0.04)\nsys.exit(robot.finish([]))\n")
    for text in ("import os\n", "robot.__class__('x')\n", "open('f', 'w')\n", "robot.move_hand(__import__('os'))\n"):
        with pytest.raises(ProgramError, match="unexpected"):
            _audit(text)


def test_the_program_writer_never_replaces_what_is_not_a_regular_file(tmp_path: Path) -> None:
    import os

    from attachments.robot.program import write_program

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="not a regular file"):
        write_program(None, fifo)  # refused before the plan is even looked at
    assert not fifo.is_file() and fifo.exists()
