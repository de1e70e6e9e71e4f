"""The paper's experiment settings: the P1 box hand-over and a P2 tray."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from attachments.robot.pose import UprightPose
from attachments.robot.primitives import (
    apply_move_hand_away,
    apply_pick,
    apply_place,
    plan_move_hand_away,
    plan_pick,
    plan_place,
)
from attachments.robot.witnesses import PrimitiveStats
from attachments.robot.workcell import Workcell

from test_primitives import first_pick, first_place, halton, van_der_corput  # noqa: E402  (sibling test module)

SCENES = Path(__file__).resolve().parents[2] / "scenes"
SEED = int(os.environ.get("ROBOT_TEST_SEED", "1"))


@pytest.fixture(scope="module")
def tray2_cell() -> Workcell:
    cell = Workcell.from_scene_file(SCENES / "p2_tray2.toml", seed=SEED)
    yield cell
    cell.close()


def test_p1_hand_over_on_the_box(box_cell: Workcell) -> None:
    """pick(right), place(right, box-top), move-hand-away(right), pick(left),
    place(left, red-left): the cup crosses the table via the box top."""
    cell = box_cell
    state = cell.initial_state()
    state = apply_pick(state, first_pick(cell, state, "right", "cup1"))
    state = apply_place(state, first_place(cell, state, "right", "box-top", "cup1"))
    on_box = state.placement("cup1")
    assert isinstance(on_box, UprightPose) and on_box.z > 0.9
    away = plan_move_hand_away(cell, state, "right", "cup1")
    assert away is not None
    state = apply_move_hand_away(state, away)
    state = apply_pick(state, first_pick(cell, state, "left", "cup1"))
    state = apply_place(state, first_place(cell, state, "left", "red-left", "cup1"))
    final = state.placement("cup1")
    assert isinstance(final, UprightPose)
    assert cell.scene.region("red-left").contains_disc(final.x, final.y, 0.035)


def test_p2_first_can_in_the_middle_blocks_the_second(tray2_cell: Workcell) -> None:
    """The case for geometric backtracking: with can1 in the middle of a tray
    that just fits two cans, no sample places can2; with can1 at one end,
    can2 fits at the other."""
    cell = tray2_cell
    start = cell.initial_state()

    def put_can1(u: tuple[float, float]):
        state = apply_pick(start, first_pick(cell, start, "right", "can1"))
        witness = plan_place(cell, state, "right", "tray", "can1", u)
        assert witness is not None
        return apply_place(state, witness)

    blocked = put_can1((0.5, 0.5))
    holding_can2 = apply_pick(blocked, first_pick(cell, blocked, "right", "can2"))
    stats = PrimitiveStats()
    assert not any(plan_place(cell, holding_can2, "right", "tray", "can2", halton(i), stats) for i in range(1, 31))
    assert stats.failures["object-overlap"] == 30

    spread = put_can1((0.0, 0.5))
    holding_can2 = apply_pick(spread, first_pick(cell, spread, "right", "can2"))
    assert plan_place(cell, holding_can2, "right", "tray", "can2", (1.0, 0.5)) is not None


def test_pick_of_a_can_far_from_the_right_arm_is_rejected_fast(tray2_cell: Workcell) -> None:
    stats = PrimitiveStats()
    state = tray2_cell.initial_state().with_object("can1", UprightPose(0.9, 0.72, 0.702))
    assert plan_pick(tray2_cell, state, "right", "top", "can1", (0.1,), stats) is None
    assert stats.failures == {"out-of-reach": 1}


@pytest.mark.slow
def test_p4_four_cans_fit_when_put_in_the_corners() -> None:
    with Workcell.from_scene_file(SCENES / "p4_tray4.toml", seed=SEED) as cell:
        state = cell.initial_state()
        for number, u in enumerate([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)], start=1):
            can = f"can{number}"
            placed = None
            for i in range(1, 33):  # the pick's grasp yaw decides whether the fingers fit
                pick = plan_pick(cell, state, "right", "top", can, (van_der_corput(i),))
                if pick is None:
                    continue
                holding = apply_pick(state, pick)
                placed = plan_place(cell, holding, "right", "tray", can, u)
                if placed is not None:
                    state = apply_place(holding, placed)
                    break
            assert placed is not None, f"{can} did not fit at {u}"
