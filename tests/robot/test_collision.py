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
    held = HeldPlacement("left", "top", tcp_in_object(grasp, 0.3), grasp.finger_width / 2, 0.0, 0.3)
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


# -- the fast path against the reference ------------------------------------------


@pytest.fixture(scope="module")
def tray_cell() -> Workcell:
    from conftest import SCENES, SEED

    cell = Workcell.from_scene_file(SCENES / "p3_tray3.toml", seed=SEED, contact_shapes=True)
    yield cell
    cell.close()


def holding(cell: Workcell, hand: str, obj: str, kind: str) -> GeometricState:
    """`hand` holds `obj` (grasped from above), arms at home."""
    grasp = cell.scene.grasp(kind, "top")
    held = HeldPlacement(hand, "top", tcp_in_object(grasp, 0.3), grasp.finger_width / 2, 0.0, 0.3)
    return cell.initial_state().with_object(obj, held)


class _CountingReference:
    """Counts how often a context's fast path defers to its reference."""

    def __init__(self, context: ArmCollisionContext) -> None:
        self.calls = 0
        self.reference = context.in_collision_reference
        context.in_collision_reference = self  # type: ignore[method-assign]

    def __call__(self, q: tuple[float, ...]) -> bool:
        self.calls += 1
        return self.reference(q)


def near_contact_configurations(
    context: ArmCollisionContext, rng: np.random.Generator, boundaries: int
) -> list[tuple[float, ...]]:
    """Configurations on both sides of contact: bisect segments between a
    free and a colliding configuration (reference verdicts) down to 1e-8 of
    their length, then step off the contact by 1e-7 .. 1e-3 rad."""
    world = context.checker.world
    found: list[tuple[float, ...]] = []
    while len(found) < 4 * boundaries:
        a, b = np.array(world.random_configuration(context.hand, rng)), np.array(world.random_configuration(context.hand, rng))
        if context.in_collision_reference(tuple(a)) == context.in_collision_reference(tuple(b)):
            continue
        if context.in_collision_reference(tuple(a)):
            a, b = b, a
        lo, hi = 0.0, 1.0  # a + lo (b - a) free, a + hi (b - a) colliding
        while hi - lo > 1e-8:
            mid = (lo + hi) / 2.0
            if context.in_collision_reference(tuple(a + mid * (b - a))):
                hi = mid
            else:
                lo = mid
        found += [tuple(a + lo * (b - a)), tuple(a + hi * (b - a))]
        for step in 10.0 ** rng.uniform(-7, -3, 2):
            found.append(tuple(a + (hi + step * rng.choice((-1, 1))) * (b - a)))
    return found


def _contexts(cell: Workcell, obj: str, kind: str) -> list[ArmCollisionContext]:
    free = cell.initial_state()
    return [
        cell.checker.context(free, "left"),
        cell.checker.context(free, "right"),
        cell.checker.context(holding(cell, "left", obj, kind), "left"),
        cell.checker.context(holding(cell, "left", obj, kind), "right"),  # the other arm holds it
    ]


def agree_with_reference(cell: Workcell, obj: str, kind: str, random_count: int, boundaries: int, seed: int) -> None:
    """Random and near-contact configurations for four contexts (each hand,
    with and without a held object): the fast path answers exactly as the
    PyBullet-FK reference, and defers to it only near contact."""
    rng = np.random.default_rng(seed)
    checked = deferred = colliding = near_total = near_deferred = 0
    for context in _contexts(cell, obj, kind):
        random_qs = [cell.world.random_configuration(context.hand, rng) for _ in range(random_count)]
        near_qs = near_contact_configurations(context, rng, boundaries)
        counter = _CountingReference(context)
        try:
            calls_before_near = 0
            for k, q in enumerate(random_qs + near_qs):
                if k == len(random_qs):
                    calls_before_near = counter.calls
                fast = context.in_collision(q)
                assert fast == counter.reference(q), q  # (called directly: not counted)
                colliding += fast
            checked += len(random_qs) + len(near_qs)
            deferred += counter.calls
            near_total += len(near_qs)
            near_deferred += counter.calls - calls_before_near
        finally:
            del context.in_collision_reference
    print(f"\n{cell.scene.name}: {checked} checks agree ({colliding} colliding); {deferred} deferred to the reference, {near_deferred} of them among {near_total} near-contact configurations")
    assert 0.2 * checked < colliding < 0.8 * checked
    assert near_deferred > 0  # the band is exercised: configurations within it exist and are deferred
    assert deferred - near_deferred <= 0.02 * (checked - near_total)  # random configurations rarely are


@pytest.mark.parametrize("scene", ["demo", "tray"])
def test_fast_check_gives_the_reference_verdict(scene: str, demo_cell: Workcell, tray_cell: Workcell) -> None:
    if scene == "demo":
        agree_with_reference(demo_cell, "cup1", "cup", 250, 25, seed=11)
    else:
        agree_with_reference(tray_cell, "can1", "can", 250, 25, seed=11)


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["demo", "tray"])
def test_fast_check_gives_the_reference_verdict_many(scene: str, demo_cell: Workcell, tray_cell: Workcell) -> None:
    if scene == "demo":
        agree_with_reference(demo_cell, "cup1", "cup", 5000, 250, seed=21)
    else:
        agree_with_reference(tray_cell, "can1", "can", 5000, 250, seed=21)


def test_bisection_levels_describe_the_order() -> None:
    """Each level's midpoints follow the order; every row below a level lies
    strictly inside the interval `under` names, no farther from its midpoint
    than `spread` steps; `parents` names the interval each one halves."""
    from attachments.robot.collision import bisection_levels, bisection_order

    for steps in range(1, 70):
        order = bisection_order(steps)
        levels = bisection_levels(steps)
        assert [int(k) for level in levels for k in level.midpoints] == order
        for depth, level in enumerate(levels):
            rows = order[level.first_row :]
            assert len(level.under) == len(rows)
            for k, j in zip(rows, level.under):
                mid = int(level.midpoints[j])
                assert abs(k - mid) <= max(level.spread[j], 0)
            if depth + 1 < len(levels):
                below = levels[depth + 1]
                for j, parent in enumerate(below.parents):
                    assert level.under[below.first_row + j - level.first_row] == parent


def test_segment_collision_matches_single_checks(tray_cell: Workcell) -> None:
    """`segment_collision` finds the configuration that one-by-one checks in
    bisection order find first, on segments of every length up to 200 steps
    from random configurations (long and short, blocked and free)."""
    from attachments.robot.collision import bisection_order

    rng = np.random.default_rng(12)
    outcomes = set()
    for context in _contexts(tray_cell, "can1", "can"):
        for _ in range(12):
            a = np.array(tray_cell.world.random_configuration(context.hand, rng))
            b = a + rng.normal(0.0, 10.0 ** rng.uniform(-2, 0), len(a))
            steps = int(rng.integers(1, 200))
            expected = None
            for row, k in enumerate(bisection_order(steps)):
                q = a + k / steps * (b - a)
                if context.in_collision(tuple(q)):
                    expected = row
                    break
            found = context.segment_collision(a, b, steps)
            assert (found[0] if found else None) == expected
            if found:
                assert np.array_equal(found[1], a + bisection_order(steps)[found[0]] / steps * (b - a))
            outcomes.add(expected is None)
    assert outcomes == {True, False}


def test_segment_collision_near_contact_matches_single_checks(tray_cell: Workcell) -> None:
    """The same on short and long segments that start or end just off
    contact, where bounds meet at many configurations and the narrow phase
    and its distance certificates (`_SegmentWork`) do the work."""
    from attachments.robot.collision import bisection_order

    rng = np.random.default_rng(15)
    outcomes = set()
    for context in _contexts(tray_cell, "can1", "can"):
        for q in near_contact_configurations(context, rng, 4)[::2]:
            a = np.array(q)
            b = a + rng.normal(0.0, 10.0 ** rng.uniform(-2.5, -0.5), len(a))
            if rng.random() < 0.5:
                a, b = b, a
            steps = int(rng.integers(2, 120))
            expected = next((row for row, k in enumerate(bisection_order(steps)) if context.in_collision(tuple(a + k / steps * (b - a)))), None)
            context._segments.clear()
            found = context.segment_collision(a, b, steps)
            assert (found[0] if found else None) == expected
            outcomes.add(expected is None)
    assert outcomes == {True, False}


def test_code_levers_bound_how_far_bodies_move(tray_cell: Workcell) -> None:
    """The premises of the distance certificates: `_separation` is a lower
    bound on a pair's distance (FCL's nearest points give an upper one),
    close to it for bodies near each other; and between two configurations
    the distance changes by at most the pair's code levers times the joint
    differences (grown moving shapes, fixed ones as they are)."""
    from attachments.robot.collision import _separation

    rng = np.random.default_rng(18)
    request = fcl.DistanceRequest(enable_nearest_points=True)
    tested = close = 0
    for context in _contexts(tray_cell, "can1", "can"):
        moving = context._moving
        for _ in range(25):
            q0 = np.array(tray_cell.world.random_configuration(context.hand, rng))
            q1 = q0 + rng.normal(0.0, 10.0 ** rng.uniform(-3, -1), len(q0))
            measured = []
            for q in (q0, q1):
                frames = context.kinematics.link_frames(q, context.finger_opening)
                moving.start()
                row = {}
                for code in range(len(context._code_levers)):
                    body, target = divmod(code, context._width)
                    if target >= context._fixed_count and context._code_levers[code].sum() == 0.0:
                        continue  # moving pairs that never move relative to each other, or none
                    own = moving.get(body, moving.GROWN, frames)
                    other = context.fixed[target].obj if target < context._fixed_count else moving.get(target - context._fixed_count, moving.GROWN, frames)
                    result = fcl.DistanceResult()
                    upper = fcl.distance(own, other, request, result)
                    if upper > 0.0:
                        lower = _separation(result, context._solid(context._fixed_count + body, frames), context._solid(target, frames))
                        assert lower <= upper + 1e-6  # FCL places its nearest points to its tolerance
                        if upper < 0.05:
                            assert upper - lower < 2e-3
                            close += 1
                        row[code] = (lower, upper)
                measured.append(row)
            for code, (lower0, upper0) in measured[0].items():
                if code in measured[1]:
                    lower1, upper1 = measured[1][code]
                    bound = context._code_levers[code].dot(np.abs(q1 - q0)) + 1e-6  # FCL's tolerance on the upper bounds
                    assert lower0 - bound <= upper1 and lower1 - bound <= upper0
                    tested += 1
    assert tested > 1000 and close > 20


def test_entry_levers_bound_how_far_bounds_move(tray_cell: Workcell) -> None:
    """The premise of `first_collision`: between two configurations, the
    distance of each tested pair of bounds changes by at most the entry's
    levers times the joint differences."""
    rng = np.random.default_rng(14)
    tested = 0
    for context in _contexts(tray_cell, "can1", "can"):
        tested_entries = context._reach >= 0.0
        for _ in range(60):
            q0 = np.array(tray_cell.world.random_configuration(context.hand, rng))
            q1 = q0 + rng.normal(0.0, 10.0 ** rng.uniform(-3, 0), len(q0))
            distance = [np.sqrt(np.maximum(context._fill_distances(context.kinematics.link_frames(q, context.finger_opening)), 0.0))
                        for q in (q0, q1)]
            change = np.abs(distance[1] - distance[0])[tested_entries]
            bound = context._entry_levers.dot(np.abs(q1 - q0))[tested_entries]
            assert np.all(change <= bound + 1e-9)
            tested += int(np.count_nonzero(change > 0.5 * bound))
    assert tested > 100  # the bound is not vacuous: often within a factor 2


def test_bounds_never_drop_a_pair_that_may_touch(tray_cell: Workcell) -> None:
    """Every pair whose grown shapes FCL finds in contact is a candidate of
    the numpy bounding test (sphere covers, boxes): the prefilter only ever
    skips pairs that are apart."""
    rng = np.random.default_rng(13)
    tested = 0
    for context in _contexts(tray_cell, "can1", "can"):
        moving = context._moving
        bodies = len(moving.objects)
        pairs = [(i, j) for i, j in tray_cell.checker.self_collision_pairs]
        if context.held is not None:
            pairs += [(i, bodies - 1) for i in context.held_against_links]
        for q in near_contact_configurations(context, rng, 5) + [
            tray_cell.world.random_configuration(context.hand, rng) for _ in range(40)
        ]:
            frames = context.kinematics.link_frames(q, context.finger_opening)
            candidates = set(context._candidates(frames))
            moving.start()
            grown = [moving.get(b, moving.GROWN, frames) for b in range(bodies)]
            for b in range(bodies):
                for f, fixed in enumerate(context.fixed):
                    if context._collide(grown[b], fixed.obj):
                        tested += 1
                        assert b * context._width + f in candidates, (b, fixed.name)
            for i, j in pairs:
                if context._collide(grown[i], grown[j]):
                    tested += 1
                    assert i * context._width + context._fixed_count + j in candidates, (i, j)
    assert tested > 50


def test_sphere_cover_holds_the_hull_and_offsets_bound_it(demo_cell: Workcell) -> None:
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(14)
    for shape in demo_cell.checker.link_shapes:
        hull = shape.hull
        faces = ConvexHull(hull.vertices).equations
        points = rng.uniform(hull.vertices.min(axis=0), hull.vertices.max(axis=0), (4000, 3))
        inside = np.all(points @ faces[:, :3].T + faces[:, 3] <= 0.0, axis=1)
        points = np.vstack([points[inside], hull.vertices])
        for pieces in (1, 2, 3):
            cover = hull.sphere_cover(pieces)
            covered = np.zeros(len(points), dtype=bool)
            for centre, radius in cover:
                covered |= np.linalg.norm(points - centre, axis=1) <= radius + 1e-12
            assert covered.all(), (shape.link_name, pieces)
        # Grown by d: holds every point d from the hull; shrunk by d: inside by d.
        d = 0.002
        grown = ConvexHull(hull.offset(d).vertices)
        directions = rng.normal(size=(len(hull.vertices), 3))
        directions /= np.linalg.norm(directions, axis=1)[:, None]
        pushed = hull.vertices + d * directions
        assert np.all(pushed @ grown.equations[:, :3].T + grown.equations[:, 3] <= 1e-12)
        shrunk = hull.offset(-d).vertices
        original = ConvexHull(hull.vertices)
        assert np.all(shrunk @ original.equations[:, :3].T + original.equations[:, 3] <= -d + 1e-12)


# -- which entities a collision involves --------------------------------------------


def entity_sets(cell: Workcell, context: ArmCollisionContext, q: tuple[float, ...]) -> tuple[set[str], set[str]]:
    """From PyBullet's contact queries: the entities of pairs clearly in
    contact (deeper than NEAR_CONTACT) and of pairs that may touch (closer
    than NEAR_CONTACT), over the pairs the checker checks."""
    world, checker, state, hand = cell.world, cell.checker, context.state, context.hand
    client = world.client
    pybullet_in_collision(cell, context, q)  # places every body for this query
    arm_body = world.arms[hand].body
    held = state.held_object(hand)
    moving = [((arm_body, shape.link_index), {hand}) for shape in checker.link_shapes]
    if held is not None:
        moving.append(((world.object_bodies[held], -1), {hand, held}))
    fixed = [((body, -1), set()) for body in world.box_bodies.values()]
    fixed += [((world.object_bodies[name], -1), {name}) for name, _ in state.resting_objects()]
    for other in world.hands:
        if other != hand:
            fixed += [((world.arms[other].body, shape.link_index), {other}) for shape in checker.link_shapes]
            other_held = state.held_object(other)
            if other_held is not None:
                fixed.append(((world.object_bodies[other_held], -1), {other, other_held}))
    pairs = [(a, b, ea | eb) for a, ea in moving for b, eb in fixed]
    pairs += [((arm_body, checker.link_shapes[i].link_index), (arm_body, checker.link_shapes[j].link_index), {hand})
              for i, j in checker.self_collision_pairs]
    if held is not None:
        pairs += [((world.object_bodies[held], -1), (arm_body, checker.link_shapes[i].link_index), {hand, held})
                  for i in context.held_against_links]
    clear: set[str] = set()
    possible: set[str] = set()
    for (body_a, link_a), (body_b, link_b), entities in pairs:
        points = pybullet.getClosestPoints(body_a, body_b, NEAR_CONTACT, link_a, link_b, physicsClientId=client)
        if points:
            distance = min(point[8] for point in points)
            possible |= entities
            if distance < -NEAR_CONTACT:
                clear |= entities
    return clear, possible


def test_colliding_entities_agree_with_pybullet_contacts(demo_cell: Workcell) -> None:
    cell = demo_cell
    rng = np.random.default_rng(15)
    states = [cell.initial_state(), holding_state(cell), holding(cell, "right", "cup2", "cup")]
    seen: set[frozenset[str]] = set()
    for state in states:
        for hand in cell.world.hands:
            context = cell.checker.context(state, hand)
            for _ in range(60):
                q = cell.world.random_configuration(hand, rng)
                entities = context.colliding_entities(q)
                clear, possible = entity_sets(cell, context, q)
                if not possible:
                    assert entities == frozenset()
                if clear:
                    assert hand in entities
                if entities:
                    assert hand in entities and context.in_collision(q)
                    assert clear <= entities <= possible | {hand}, (sorted(entities), sorted(clear), sorted(possible))
                else:
                    assert not context.in_collision(q) and not clear
                seen.add(entities)
    assert any(len(entities) >= 2 for entities in seen)  # objects and the other hand get named


def test_colliding_candidates_are_the_colliding_pairs(tray_cell: Workcell) -> None:
    """`colliding_candidates` (the fast path's candidates, tested with the
    reference's placement) finds every pair `colliding_pairs` (every pair
    tested) finds, near contact and at random."""
    rng = np.random.default_rng(19)
    found = 0
    for context in _contexts(tray_cell, "can1", "can"):
        for q in near_contact_configurations(context, rng, 10) + [
            tray_cell.world.random_configuration(context.hand, rng) for _ in range(60)
        ]:
            pairs = context.colliding_pairs(q)
            assert sorted(context.colliding_candidates(q)) == sorted(pairs)
            found += len(pairs)
    assert found > 50


def test_colliding_entities_in_made_situations(demo_cell: Workcell) -> None:
    cell, world = demo_cell, demo_cell.world
    rng = np.random.default_rng(0)
    free = cell.initial_state()
    left = cell.checker.context(free, "left")
    assert left.colliding_entities(world.home("left")) == frozenset()
    # The arm into the table: tables are not entities.
    assert left.colliding_entities((0.0, 1.7, 0.0, -0.2, 0.0, 1.6, 0.0)) == {"left"}
    # The hand closing on a resting cup from above, too low: the cup is named.
    cup2 = cell.scene.object("cup2").initial_pose
    down = Pose((cup2.x, cup2.y, cup2.z + 0.06), holding_state(cell).placement("cup1").tcp_in_object.orientation)
    q = world.solve_ik("left", down, world.home("left"), 6, rng)
    assert q is not None
    assert left.colliding_entities(q) == {"left", "cup2"}
    # The held cup into the table: the cup and its hand, not the table.
    holding_left = holding_state(cell)
    context = cell.checker.context(holding_left, "left")
    placement = holding_left.placement("cup1")
    tcp_z = cell.scene.tables[0].top_z - 0.02 + placement.tcp_in_object.position[2]
    q = world.solve_ik("left", Pose((0.5, 0.35, tcp_z), placement.tcp_in_object.orientation), world.home("left"), 6, rng)
    assert q is not None
    assert context.colliding_entities(q) == {"left", "cup1"}
    # The left hand where the right hand is: both hands.
    right_tcp = world.tcp_pose("right", free.arm("right"))
    q = world.solve_ik("left", right_tcp, world.home("left"), 6, rng)
    assert q is not None
    assert left.colliding_entities(q) >= {"left", "right"}
    # The right hand holds cup2 at home; the left hand goes for that cup.
    holding_right = holding(cell, "right", "cup2", "cup")
    context = cell.checker.context(holding_right, "left")
    held_pose = holding_right.placement("cup2").object_pose(world.tcp_pose("right", holding_right.arm("right")))
    target = Pose(held_pose.transform_point((0.0, 0.0, 0.05)), down.orientation)
    q = world.solve_ik("left", target, world.home("left"), 6, rng)
    assert q is not None
    assert {"left", "right", "cup2"} <= context.colliding_entities(q) <= {"left", "right", "cup2"}


# -- segment checks ------------------------------------------------------------------


def test_segment_checker_records_the_last_collision(demo_cell: Workcell) -> None:
    from attachments.robot.motion import SegmentChecker

    world = demo_cell.world
    context = demo_cell.checker.context(demo_cell.initial_state(), "left")
    segments = SegmentChecker(world, context, 0.02)
    home = world.home("left")
    assert segments.last_collision is None
    assert segments.state_free(home) and segments.segment_free(home, tuple(v + 0.1 for v in home))
    assert segments.last_collision is None
    into_table = (0.0, 1.7, 0.0, -0.2, 0.0, 1.6, 0.0)
    assert not segments.state_free(into_table)
    assert segments.last_collision == into_table
    segments.last_collision = None
    checked = segments.states_checked
    assert not segments.segment_free(home, into_table)
    blocked = segments.last_collision
    assert blocked is not None and blocked != into_table  # an interior configuration
    assert context.in_collision(blocked) and context.in_collision_reference(blocked)
    assert context.colliding_entities(blocked) == {"left"}
    # Bisection order: the collision is found after a few checks, all counted.
    assert 1 <= segments.states_checked - checked < segments.steps(home, into_table)


def test_segment_checks_match_one_by_one_reference_checks(tray_cell: Workcell) -> None:
    """Same verdicts, same first colliding configuration and same counts as
    testing the interpolated configurations one at a time with the
    reference (how segments were checked before batching)."""
    from attachments.robot.collision import bisection_order
    from attachments.robot.motion import SegmentChecker

    rng = np.random.default_rng(16)
    world = tray_cell.world
    for context in _contexts(tray_cell, "can1", "can")[:3]:
        segments = SegmentChecker(world, context, 0.02)
        for _ in range(30):
            a = world.random_configuration(context.hand, rng)
            b = tuple(x + d for x, d in zip(a, rng.normal(0.0, 0.4, len(a))))
            n = segments.steps(a, b)
            expected_count, expected_hit = 0, None
            for k in bisection_order(n):
                q = tuple(x + k / n * (y - x) for x, y in zip(a, b))
                expected_count += 1
                if context.in_collision_reference(q):
                    expected_hit = q
                    break
            segments.last_collision = None
            before = segments.states_checked
            assert segments.segment_free(a, b) == (expected_hit is None)
            assert segments.states_checked - before == expected_count
            assert segments.last_collision == expected_hit


def test_pairs_left_out_as_apart_never_come_close(tray_cell: Workcell) -> None:
    """The self-collision pairs the fast path leaves out (`apart_pairs`)
    keep their distance bound at random configurations, far beyond the
    sampled joint angles; and the wrist pair whose spheres always overlap is
    among them."""
    checker, world = tray_cell.checker, tray_cell.world
    rng = np.random.default_rng(17)
    names = [shape.link_name for shape in checker.link_shapes]
    for opening in (world.finger_open, 0.0):
        apart = checker.apart_pairs(opening)
        assert (names.index("panda_link6"), names.index("panda_hand")) in apart
        assert all(pair in checker.self_collision_pairs for pair in apart)
        objects = [fcl.CollisionObject(shape.geometry, fcl.Transform()) for shape in checker.link_shapes]
        for _ in range(200):
            frames = checker.kinematics["left"].link_frames(world.random_configuration("left", rng), opening)
            for obj, shape in zip(objects, checker.link_shapes):
                obj.setRotation(frames[shape.link_index][:3, :3])
                obj.setTranslation(frames[shape.link_index][:3, 3])
            for i, j in apart:
                distance = fcl.distance(objects[i], objects[j], fcl.DistanceRequest(), fcl.DistanceResult())
                assert distance > 1e-3, (names[i], names[j], distance)
    # Closed fingers touch each other: that pair is not left out then.
    left, right = names.index("panda_leftfinger"), names.index("panda_rightfinger")
    assert (left, right) in checker.apart_pairs(world.finger_open)
    assert (left, right) not in checker.apart_pairs(0.0)
