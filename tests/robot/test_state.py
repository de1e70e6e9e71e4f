"""The geometric state is an immutable, hashable value."""

from __future__ import annotations

import dataclasses

import pytest

from attachments.robot.grasping import tcp_in_object
from attachments.robot.pose import UprightPose
from attachments.robot.state import HeldPlacement
from attachments.robot.workcell import Workcell


def test_initial_state(demo_cell: Workcell) -> None:
    state = demo_cell.initial_state()
    assert [hand for hand, _ in state.arms] == ["left", "right"]
    assert state.arm("left") == demo_cell.world.home("left")
    assert isinstance(state.placement("cup1"), UprightPose)
    assert state.held_object("left") is None
    assert [name for name, _ in state.resting_objects()] == ["cup1", "cup2"]


def test_updates_return_new_states_and_share_the_rest(demo_cell: Workcell) -> None:
    state = demo_cell.initial_state()
    moved = state.with_arm("left", (0.1,) * 7)
    assert moved.arm("left") == (0.1,) * 7 and state.arm("left") == demo_cell.world.home("left")
    assert moved.objects is state.objects
    grasp = demo_cell.scene.grasp("cup", "top")
    held = HeldPlacement("right", "top", tcp_in_object(grasp, 1.0), 0.035, 0.0, 1.0)
    holding = moved.with_object("cup2", held)
    assert holding.held_object("right") == "cup2" and holding.held_object("left") is None
    assert [name for name, _ in holding.resting_objects()] == ["cup1"]


def test_states_are_hashable_and_compare_by_value(demo_cell: Workcell) -> None:
    a = demo_cell.initial_state().with_arm("left", (0.2,) * 7)
    b = demo_cell.initial_state().with_arm("left", (0.2,) * 7)
    assert a == b and hash(a) == hash(b)
    assert len({a, b, demo_cell.initial_state()}) == 2
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.arms = ()  # type: ignore[misc]


def test_unknown_names_raise(demo_cell: Workcell) -> None:
    state = demo_cell.initial_state()
    with pytest.raises(KeyError):
        state.arm("middle")
    with pytest.raises(KeyError):
        state.with_object("teapot", UprightPose(0, 0, 0))


def test_the_search_key_leaves_out_the_arms_and_a_cylinders_heading(demo_cell: Workcell) -> None:
    """Two states that differ only in where the arms were left, or in how an upright
    cylinder is turned, are one state to the search; a moved or held cup is not."""
    from attachments.robot.robot_state import RobotState

    start = demo_cell.initial_state()
    key = RobotState(demo_cell, start).search_key()
    assert demo_cell.turn_free == {"cup1", "cup2"}
    assert RobotState(demo_cell, start.with_arm("left", (0.1,) * 7)).search_key() == key
    cup = start.placement("cup1")
    turned = start.with_object("cup1", dataclasses.replace(cup, yaw=cup.yaw + 1.0))
    assert turned != start and RobotState(demo_cell, turned).search_key() == key
    moved = start.with_object("cup1", dataclasses.replace(cup, x=cup.x + 0.05))
    assert RobotState(demo_cell, moved).search_key() != key
    grasp = demo_cell.scene.grasp("cup", "top")
    held = start.with_object("cup2", HeldPlacement("right", "top", tcp_in_object(grasp, 1.0), 0.035, 0.0, 1.0))
    assert RobotState(demo_cell, held).search_key() != key
