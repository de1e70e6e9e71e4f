"""FCL's verdicts agree with PyBullet's own contact queries."""

from __future__ import annotations

import math

import fcl
import numpy as np
import pybullet
import pytest

from attachments.robot.collision import ArmCollisionContext
from attachments.robot.grasping import tcp_in_object
from attachments.robot.pose import Pose, UprightPose
from attachments.robot.state import GeometricState, HeldPlacement
from attachments.robot.workcell import Workcell

# Distances closer than this count as "touching" for both checkers: the hulls
# are the same, but PyBullet pads convex hulls by a 1 mm collision margin.
NEAR_CONTACT = 0.002


def pybullet_in_collision(cell: Workcell, context: ArmCollisionContext, q: tuple[float, ...]) -> bool:
    """PyBullet's verdict for the same pairs FCL checks, via getClosestPoints."""
    world, checker, state, hand = cell.world, cell.checker, context.state, context.hand
    client = world.client
    arm_at = {h: (q if h == hand else state.arm(h)) for h in world.hands}
    for name, placement in state.objects:
        if isinstance(placement, UprightPose):
            world.set_object_pose(name, placement.to_pose())
        else:  # follows its hand, wherever that hand is in this query
            world.set_object_pose(name, placement.object_pose(world.tcp_pose(placement.hand, arm_at[placement.hand])))
    for h in world.hands:
        world.set_arm(h, arm_at[h], checker.finger_opening(state, h))
    moving_body = world.arms[hand].body
    links = sorted({shape.link_index for shape in checker.link_shapes})

    def touching(body_a: int, body_b: int, link_a: int = -1, link_b: int = -1) -> bool:
        points = pybullet.getClosestPoints(body_a, body_b, 0.0, link_a, link_b, physicsClientId=client)
        return any(point[8] <= 0.0 for point in points)

    held_name = state.held_object(hand)
    fixed: list[tuple[int, int]] = [(body, -1) for body in world.box_bodies.values()]
    fixed += [(world.object_bodies[name], -1) for name, _ in state.resting_objects()]
    for other in world.hands:
        if other != hand:
            fixed += [(world.arms[other].body, link) for link in links]
            other_held = state.held_object(other)
            if other_held is not None:
                fixed.append((world.object_bodies[other_held], -1))
    moving: list[tuple[int, int]] = [(moving_body, link) for link in links]
    if held_name is not None:
        moving.append((world.object_bodies[held_name], -1))
    for body_a, link_a in moving:
        for body_b, link_b in fixed:
            if touching(body_a, body_b, link_a, link_b):
                return True
    for i, j in checker.self_collision_pairs:
        if touching(moving_body, moving_body, checker.link_shapes[i].link_index, checker.link_shapes[j].link_index):
            return True
    if held_name is not None:
        for i in context.held_against_links:
            if touching(world.object_bodies[held_name], moving_body, -1, checker.link_shapes[i].link_index):
                return True
    return False


def fcl_min_distance(context: ArmCollisionContext, q: tuple[float, ...]) -> float:
    """Smallest FCL distance over the checked pairs (for near-contact cases)."""
    context.place_moving(q)
    moving = list(context.link_objects) + ([context.held[2]] if context.held else [])
    pairs = [(a, b) for a in moving for b in context.fixed_objects]
    pairs += [(context.link_objects[i], context.link_objects[j]) for i, j in context.checker.self_collision_pairs]
    if context.held:
        pairs += [(context.held[2], context.link_objects[i]) for i in context.held_against_links]
    best = math.inf
    for a, b in pairs:
        result = fcl.DistanceResult()
        best = min(best, fcl.distance(a, b, fcl.DistanceRequest(), result))
    return best


def holding_state(cell: Workcell) -> GeometricState:
    """Left hand holds cup1 (grasped from above), arm at home."""
    state = cell.initial_state()
    grasp = cell.scene.grasp("cup", "top")
    held = HeldPlacement("left", "top", tcp_in_object(grasp, 0.3), grasp.finger_width / 2, 0.0)
    return state.with_object("cup1", held)


def test_fcl_agrees_with_pybullet_on_random_configurations(demo_cell: Workcell) -> None:
    cell = demo_cell
    rng = np.random.default_rng(2012)
    cases = [(cell.initial_state(), "left", 200), (holding_state(cell), "left", 150), (holding_state(cell), "right", 50)]
    total = agree = colliding = near_contact_disagreements = 0
    for state, hand, count in cases:
        context = cell.checker.context(state, hand)
        for _ in range(count):
            q = cell.world.random_configuration(hand, rng)
            fcl_verdict = context.in_collision(q)
            bullet_verdict = pybullet_in_collision(cell, context, q)
            total += 1
            colliding += bullet_verdict
            if fcl_verdict == bullet_verdict:
                agree += 1
            elif abs(fcl_min_distance(context, q)) < NEAR_CONTACT:
                near_contact_disagreements += 1
    rate = agree / total
    print(
        f"\nFCL/PyBullet agreement: {agree}/{total} = {rate:.1%} "
        f"({colliding} colliding per PyBullet; {total - agree - near_contact_disagreements} disagreements "
        f"farther than {NEAR_CONTACT * 1000:.0f} mm from contact)"
    )
    assert total >= 200
    assert 0.2 * total < colliding < 0.8 * total  # both verdicts well represented
    assert rate > 0.95
    assert total - agree - near_contact_disagreements <= 0.01 * total


def test_home_is_collision_free_and_table_is_hit(demo_cell: Workcell) -> None:
    state = demo_cell.initial_state()
    for hand in demo_cell.world.hands:
        assert not demo_cell.checker.in_collision(state, hand, demo_cell.world.home(hand))
    # Shoulder pitched forward with a stretched elbow: the hand goes into the table.
    down = (0.0, 1.7, 0.0, -0.2, 0.0, 1.6, 0.0)
    assert demo_cell.checker.in_collision(state, "left", down)
    names = demo_cell.checker.colliding_pairs(state, "left", down)
    assert any(fixed == "table" for _, fixed in names)


def test_held_object_and_other_arm_are_obstacles(demo_cell: Workcell) -> None:
    """The held cup hangs below the hand: lowered onto the table, the cup
    touches the table before the hand does. The other arm is an obstacle."""
    cell = demo_cell
    world = cell.world
    state = holding_state(cell)
    context = cell.checker.context(state, "left")
    held = state.placement("cup1")
    assert isinstance(held, HeldPlacement)
    table_top = cell.scene.tables[0].top_z
    # TCP height that puts the cup's bottom 2 cm into the table.
    tcp_z = table_top - 0.02 + held.tcp_in_object.position[2]
    target = Pose((0.5, 0.35, tcp_z), held.tcp_in_object.orientation)
    q = world.solve_ik("left", target, world.home("left"), 6, np.random.default_rng(0))
    assert q is not None
    pairs = context.colliding_pairs(q)
    assert ("cup1", "table") in pairs
    assert not any(a.startswith("left/") and b == "table" for a, b in pairs)
    assert context.in_collision(q)
    # The left hand where the right hand is: arm against arm.
    right_tcp = world.tcp_pose("right", state.arm("right"))
    q = world.solve_ik("left", right_tcp, world.home("left"), 6, np.random.default_rng(0))
    assert q is not None
    assert any(a.startswith("left/") and b.startswith("right/") for a, b in context.colliding_pairs(q))


def test_context_cache_returns_the_same_context(demo_cell: Workcell) -> None:
    state = demo_cell.initial_state()
    assert demo_cell.checker.context(state, "left") is demo_cell.checker.context(state, "left")
    assert demo_cell.checker.context(state, "left") is not demo_cell.checker.context(state, "right")


@pytest.mark.parametrize("hand", ["left", "right"])
def test_self_collision_is_detected(demo_cell: Workcell, hand: str) -> None:
    # Elbow folded fully with the wrist turned back: the hand meets the upper arm.
    rng = np.random.default_rng(4)
    context = demo_cell.checker.context(demo_cell.initial_state(), hand)
    found = False
    for _ in range(400):
        q = demo_cell.world.random_configuration(hand, rng)
        if any(a.startswith(f"{hand}/") and b.startswith(f"{hand}/") for a, b in context.colliding_pairs(q)):
            found = True
            assert context.in_collision(q)
            break
    assert found
