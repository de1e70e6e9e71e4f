"""The geometric predicates on the demo-1 scene, with real PyBullet/FCL/OMPL."""

from __future__ import annotations

import math
import statistics
import time

import pytest

from attachments.robot.motion import SegmentChecker, path_is_collision_free
from attachments.robot.pose import UprightPose, quaternion_angle
from attachments.robot.primitives import (
    apply_move_hand_away,
    apply_pick,
    apply_place,
    plan_move_hand_away,
    plan_pick,
    plan_place,
)
from attachments.robot.state import GeometricState, HeldPlacement
from attachments.robot.witnesses import PickWitness, PlaceWitness, PrimitiveStats
from attachments.robot.world import IK_POSITION_TOLERANCE
from attachments.robot.workcell import Workcell


def van_der_corput(i: int, base: int = 2) -> float:
    value, denominator = 0.0, 1.0
    while i:
        denominator *= base
        i, digit = divmod(i, base)
        value += digit / denominator
    return value


def halton(i: int) -> tuple[float, float]:
    return (van_der_corput(i, 2), van_der_corput(i, 3))


def first_pick(cell: Workcell, state: GeometricState, hand: str, obj: str, tries: int = 32) -> PickWitness:
    for i in range(1, tries + 1):
        witness = plan_pick(cell, state, hand, "top", obj, (van_der_corput(i),))
        if witness is not None:
            return witness
    raise AssertionError(f"no pick of {obj} with {hand} in {tries} samples")


def first_place(cell: Workcell, state: GeometricState, hand: str, region: str, obj: str, tries: int = 32) -> PlaceWitness:
    for i in range(1, tries + 1):
        witness = plan_place(cell, state, hand, region, obj, halton(i))
        if witness is not None:
            return witness
    raise AssertionError(f"no place of {obj} in {region} with {hand} in {tries} samples")


def checker_for(cell: Workcell, state: GeometricState, hand: str, resolution: float = 0.01) -> SegmentChecker:
    return SegmentChecker(cell.world, cell.checker.context(state, hand), resolution)


def test_pick_then_place_on_demo1(demo_cell: Workcell) -> None:
    cell = demo_cell
    start = cell.initial_state()
    pick = first_pick(cell, start, "left", "cup2")
    assert pick.transit_path[0] == start.arm("left")
    assert pick.transit_path[-1] == pick.approach_path[0]
    # Every pick path is collision-free, re-checked here at 1 cm.
    before = checker_for(cell, start, "left")
    assert path_is_collision_free(before, pick.transit_path)
    assert path_is_collision_free(before, pick.approach_path)

    picked = apply_pick(start, pick)
    assert picked.held_object("left") == "cup2"
    assert picked.arm("left") == pick.grasp_configuration
    held = picked.placement("cup2")
    assert isinstance(held, HeldPlacement)
    # The object, following the hand, is still where it stood.
    where = held.object_pose(cell.world.tcp_pose("left", picked.arm("left")))
    assert math.dist(where.position, start.placement("cup2").to_pose().position) <= 2 * IK_POSITION_TOLERANCE

    place = first_place(cell, picked, "left", "red-left", "cup2")
    region = cell.scene.region("red-left")
    assert region.contains_disc(place.pose.x, place.pose.y, cell.scene.object("cup2").radius)
    carrying = checker_for(cell, picked, "left")
    assert place.lift_path[0] == picked.arm("left")
    for path in (place.lift_path, place.transit_path, place.descend_path):
        assert path_is_collision_free(carrying, path)
    assert place.lift_path[-1] == pytest.approx(place.transit_path[0])
    assert place.transit_path[-1] == pytest.approx(place.descend_path[0])

    placed = apply_place(picked, place)
    assert placed.placement("cup2") == place.pose
    assert placed.held_object("left") is None
    assert path_is_collision_free(checker_for(cell, placed, "left"), place.retreat_path)
    assert placed.arm("left") == place.final_configuration
    tcp = cell.world.tcp_pose("left", place.place_configuration)
    expected = place.pose.to_pose() * held.tcp_in_object
    assert math.dist(tcp.position, expected.position) <= IK_POSITION_TOLERANCE
    assert quaternion_angle(tcp.orientation, expected.orientation) <= 0.02
    assert pick.counters.ik_queries > 0 and place.counters.collision_checks > 0


def test_place_fails_where_another_object_stands(demo_cell: Workcell) -> None:
    cell = demo_cell
    start = cell.initial_state()
    # cup1 stands in the middle of red-left; cup2 is in the left hand.
    region = cell.scene.region("red-left")
    middle = UprightPose(sum(region.x_range) / 2, sum(region.y_range) / 2, start.placement("cup1").z)
    state = apply_pick(start.with_object("cup1", middle), first_pick(cell, start, "left", "cup2"))
    stats = PrimitiveStats()
    assert plan_place(cell, state, "left", "red-left", "cup2", (0.5, 0.5), stats) is None
    assert plan_place(cell, state, "left", "red-left", "cup2", (0.55, 0.45), stats) is None
    assert stats.failures == {"object-overlap": 2} and stats.successes == 0
    # Elsewhere in the region it works.
    assert any(plan_place(cell, state, "left", "red-left", "cup2", u, stats) for u in [(0.1, 0.9), (0.9, 0.1), (0.1, 0.1)])


def test_fail_fast_for_objects_out_of_reach(demo_cell: Workcell) -> None:
    cell = demo_cell
    far = cell.initial_state().with_object("cup1", UprightPose(1.0, 0.9, 0.702))
    stats = PrimitiveStats()
    started = time.perf_counter()
    assert plan_pick(cell, far, "right", "top", "cup1", (0.3,), stats) is None
    assert time.perf_counter() - started < 0.2  # no IK was tried
    assert stats.failures == {"out-of-reach": 1}


def test_preconditions(demo_cell: Workcell) -> None:
    cell = demo_cell
    start = cell.initial_state()
    stats = PrimitiveStats()
    assert plan_place(cell, start, "left", "red-left", "cup1", (0.5, 0.5), stats) is None  # not held
    picked = apply_pick(start, first_pick(cell, start, "left", "cup2"))
    assert plan_pick(cell, picked, "left", "top", "cup1", (0.5,), stats) is None  # hand full
    assert plan_pick(cell, picked, "right", "top", "cup2", (0.5,), stats) is None  # held by the other hand
    assert plan_move_hand_away(cell, picked, "left", "cup2", stats) is None
    assert stats.failures == {"not-held": 1, "hand-not-empty": 2, "object-held": 1}


def test_same_query_same_answer(demo_cell: Workcell) -> None:
    cell = demo_cell
    start = cell.initial_state()
    a = plan_pick(cell, start, "right", "top", "cup1", (0.25,))
    b = plan_pick(cell, start, "right", "top", "cup1", (0.25,))
    assert a is not None and b is not None
    assert (a.approach_path, a.transit_path, a.grasp_yaw) == (b.approach_path, b.transit_path, b.grasp_yaw)


def test_demo2_handover_plan(demo_cell: Workcell) -> None:
    """The paper's second demonstration, with a move-hand-away between the
    right hand's place and the left hand's pick of the same cup."""
    cell = demo_cell
    state = cell.initial_state()
    state = apply_pick(state, first_pick(cell, state, "right", "cup2"))
    state = apply_place(state, first_place(cell, state, "right", "green-right", "cup2"))
    state = apply_pick(state, first_pick(cell, state, "right", "cup1"))
    state = apply_place(state, first_place(cell, state, "right", "grey-front", "cup1"))
    away = plan_move_hand_away(cell, state, "right", "cup1")
    assert away is not None and away.path[0] == state.arm("right")
    assert path_is_collision_free(checker_for(cell, state, "right"), away.path)
    state = apply_move_hand_away(state, away)
    assert state.arm("right") == cell.world.home("right")
    state = apply_pick(state, first_pick(cell, state, "left", "cup1"))
    state = apply_place(state, first_place(cell, state, "left", "red-left", "cup1"))
    red, green = cell.scene.region("red-left"), cell.scene.region("green-right")
    cup1, cup2 = state.placement("cup1"), state.placement("cup2")
    assert isinstance(cup1, UprightPose) and isinstance(cup2, UprightPose)
    assert red.contains_disc(cup1.x, cup1.y, 0.035) and green.contains_disc(cup2.x, cup2.y, 0.035)


@pytest.mark.slow
def test_median_times_of_successful_picks_and_places(demo_cell: Workcell, capsys: pytest.CaptureFixture[str]) -> None:
    """Prints the figures quoted in the docs (not an assertion on speed), and checks that
    they are what they claim: every call counted once, successes and failures adding up,
    medians over the successful calls, every hand able to pick every cup."""
    cell = demo_cell
    start = cell.initial_state()
    pick_times, place_times = [], []
    pick_stats, place_stats = PrimitiveStats(), PrimitiveStats()
    picked_by: dict[tuple[str, str], int] = {}
    pick_calls = place_calls = 0
    for hand in ("left", "right"):
        for obj in ("cup1", "cup2"):
            for i in range(1, 17):
                began = time.process_time()
                pick = plan_pick(cell, start, hand, "top", obj, (van_der_corput(i),), pick_stats)
                pick_calls += 1
                if pick is None:
                    continue
                pick_times.append(time.process_time() - began)
                picked_by[(hand, obj)] = picked_by.get((hand, obj), 0) + 1
                picked = apply_pick(start, pick)
                assert picked.held_object(hand) == obj
                for region in ("red-left", "green-right", "grey-front"):
                    for j in range(1, 4):
                        began = time.process_time()
                        place = plan_place(cell, picked, hand, region, obj, halton(j + 4 * i), place_stats)
                        place_calls += 1
                        if place is not None:
                            place_times.append(time.process_time() - began)
                            assert cell.scene.region(region).contains_disc(place.pose.x, place.pose.y, 0.035)
    print(
        f"\nplan_pick: {pick_stats.successes}/{pick_stats.calls} succeeded, median CPU "
        f"{statistics.median(pick_times) * 1000:.1f} ms; failures {dict(pick_stats.failures)}"
        f"\nplan_place: {place_stats.successes}/{place_stats.calls} succeeded, median CPU "
        f"{statistics.median(place_times) * 1000:.1f} ms; failures {dict(place_stats.failures)}"
    )
    printed = capsys.readouterr().out
    for stats, calls, times in ((pick_stats, pick_calls, pick_times), (place_stats, place_calls, place_times)):
        assert stats.calls == calls  # every call counted once
        assert stats.successes == len(times)  # a success is a witness returned
        assert sum(stats.failures.values()) == stats.failed  # every failure has a reason
        assert all(t > 0.0 for t in times)
    assert pick_calls == 64 and place_calls == 9 * len(pick_times)
    assert set(picked_by) == {(h, o) for h in ("left", "right") for o in ("cup1", "cup2")}, picked_by
    assert place_times, "no place succeeded"
    assert f"plan_pick: {len(pick_times)}/64 succeeded, median CPU {statistics.median(pick_times) * 1000:.1f} ms" \
        in printed
    assert f"plan_place: {len(place_times)}/{place_calls} succeeded" in printed
    print(printed, end="")  # captured again: shown with -s, as before


def test_place_heading_from_the_third_sample_coordinate(demo_cell: Workcell) -> None:
    cell = demo_cell
    start = cell.initial_state()
    picked = apply_pick(start, first_pick(cell, start, "left", "cup2"))
    for i in range(1, 17):
        u = (*halton(i), 0.125)
        witness = plan_place(cell, picked, "left", "red-left", "cup2", u)
        if witness is not None:
            assert witness.pose.yaw == pytest.approx(0.125 * 2 * math.pi)
            tcp = cell.world.tcp_pose("left", witness.place_configuration)
            held = picked.placement("cup2")
            assert isinstance(held, HeldPlacement)
            expected = witness.pose.to_pose() * held.tcp_in_object
            assert quaternion_angle(tcp.orientation, expected.orientation) <= 0.02
            return
    raise AssertionError("no place with heading 45 degrees")
