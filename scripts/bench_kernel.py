"""Microbenchmark of one configuration check of the robot package.

A configuration check is forward kinematics of one arm plus the collision
test of its links and held object against everything else
(`ArmCollisionContext.in_collision`). This script times it on three kinds of
configurations and, in the same run and on the same configurations, the
reference computation it replaced (`in_collision_reference`: PyBullet link
frames and an FCL broad phase):

* random configurations within the joint limits;
* configurations along real segments near the table: IK solutions for
  gripper-down TCP poses a few centimetres above the table, joined by
  straight joint-space segments cut at the planner's 2 cm resolution;
* the same with an object held in the hand.

Each line gives the median (p10, p90) of single checks timed one by one
with time.perf_counter, and the verdicts are compared. The last two give
the cost per configuration when the same segments are checked whole, as the
planner checks them (`SegmentChecker.segment_free`: bisection order, bounds
that rule out intervals, the first collision ends it).

    python scripts/bench_kernel.py
    python scripts/bench_kernel.py --samples 20000 --scene scenes/p1_box.toml
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from attachments.robot.collision import ArmCollisionContext  # noqa: E402
from attachments.robot.grasping import tcp_in_object  # noqa: E402
from attachments.robot.motion import SegmentChecker  # noqa: E402
from attachments.robot.pose import Pose, quaternion_from_rpy  # noqa: E402
from attachments.robot.state import Configuration, GeometricState, HeldPlacement  # noqa: E402
from attachments.robot.workcell import Workcell  # noqa: E402

DEFAULT_SCENE = ROOT / "scenes" / "p3_tray3.toml"


def percentiles(samples: Sequence[float]) -> tuple[float, float, float]:
    """Median, p10 and p90 in microseconds."""
    values = np.array(samples) * 1e6
    return float(np.median(values)), float(np.percentile(values, 10)), float(np.percentile(values, 90))


def time_each(check: Callable[[Configuration], bool], configurations: Sequence[Configuration]) -> tuple[list[float], list[bool]]:
    """Wall time of each call, and its verdict."""
    clock = time.perf_counter
    times, verdicts = [], []
    for q in configurations:
        start = clock()
        verdict = check(q)
        times.append(clock() - start)
        verdicts.append(verdict)
    return times, verdicts


def holding_state(cell: Workcell, hand: str) -> tuple[GeometricState, str]:
    """The scene's first object held in `hand` with its kind's first grasp."""
    obj = cell.scene.objects[0]
    grasp = cell.scene.grasps_for(obj.kind)[0]
    held = HeldPlacement(hand, grasp.name, tcp_in_object(grasp, 0.0), grasp.finger_width / 2, 0.0)
    return cell.initial_state().with_object(obj.name, held), obj.name


def near_table_segments(cell: Workcell, segments: SegmentChecker, count: int, rng: np.random.Generator,
                        lift: float) -> tuple[list[Configuration], list[tuple[Configuration, Configuration]]]:
    """At least `count` configurations along straight segments between IK
    solutions whose TCP is 2-15 cm (plus `lift`) above the table top,
    gripper down, within the arm's reach; and those segments."""
    world, hand = cell.world, segments.context.hand
    table = cell.scene.tables[0]
    base = world.arms[hand].base.position
    top = table.top_z
    x_range = (table.center[0] - table.size[0] / 2, table.center[0] + table.size[0] / 2)
    y_range = (table.center[1] - table.size[1] / 2, table.center[1] + table.size[1] / 2)
    waypoints: list[Configuration] = []
    configurations: list[Configuration] = []
    attempts = 0
    while len(configurations) < count:
        attempts += 1
        if attempts > 50 * count:
            raise RuntimeError("could not find IK solutions near the table; is the table within reach?")
        x = rng.uniform(max(x_range[0], base[0] + 0.25), min(x_range[1], base[0] + 0.75))
        y = rng.uniform(max(y_range[0], base[1] - 0.45), min(y_range[1], base[1] + 0.45))
        z = top + lift + rng.uniform(0.02, 0.15)
        target = Pose((x, y, z), quaternion_from_rpy(math.pi, 0.0, rng.uniform(-math.pi, math.pi)))
        if not world.may_reach(hand, target):
            continue
        seed = waypoints[-1] if waypoints else world.home(hand)
        q = world.solve_ik(hand, target, seed, 3, rng)
        if q is None:
            continue
        if waypoints:
            a = waypoints[-1]
            n = segments.steps(a, q)
            configurations += [tuple(x + k / n * (y - x) for x, y in zip(a, q)) for k in range(n)]
        waypoints.append(q)
    return configurations[:count], list(zip(waypoints, waypoints[1:]))


def report(label: str, context: ArmCollisionContext, configurations: Sequence[Configuration]) -> None:
    fast_times, fast = time_each(context.in_collision, configurations)
    reference_times, reference = time_each(context.in_collision_reference, configurations)
    median, p10, p90 = percentiles(fast_times)
    ref_median, ref_p10, ref_p90 = percentiles(reference_times)
    same = sum(a == b for a, b in zip(fast, reference))
    print(f"{label}:")
    print(f"  config check: median {median:.1f} us (p10 {p10:.1f}, p90 {p90:.1f}) over {len(configurations)} checks; "
          f"reference: median {ref_median:.1f} us (p10 {ref_p10:.1f}, p90 {ref_p90:.1f}); "
          f"speed-up {ref_median / median:.1f}x")
    print(f"  same verdicts {same}/{len(configurations)}, {sum(reference) / len(reference):.0%} in collision")


def report_segments(label: str, segments: SegmentChecker, pairs: Sequence[tuple[Configuration, Configuration]]) -> None:
    """Cost per configuration of whole segment checks (`segment_free`, as
    the planner calls it: bisection order, stopping at the first collision),
    each segment timed on its own and divided by the configurations it
    counts; the context's answer cache is emptied before each."""
    clock = time.perf_counter
    per_configuration = []
    blocked = 0
    for a, b in pairs:
        segments.context._segments.clear()
        before = segments.states_checked
        began = clock()
        blocked += not segments.segment_free(a, b)
        elapsed = clock() - began
        per_configuration.append(elapsed / max(1, segments.states_checked - before))
    median, p10, p90 = percentiles(per_configuration)
    print(f"{label}:")
    print(f"  segment check: median {median:.1f} us per configuration (p10 {p10:.1f}, p90 {p90:.1f}) over "
          f"{len(pairs)} segments, {blocked} blocked")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split("\n\n", 1)[1])
    parser.add_argument("--samples", type=int, default=5000, metavar="N",
                        help="configurations per case (default: 5000)")
    parser.add_argument("--scene", type=Path, default=DEFAULT_SCENE, metavar="FILE",
                        help=f"scene file (default: {DEFAULT_SCENE.relative_to(ROOT)})")
    parser.add_argument("--hand", default=None, help="the moving arm (default: the scene's first hand)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default: 1)")
    args = parser.parse_args(argv)
    if args.samples < 10:
        parser.error("--samples must be at least 10")
    cell = Workcell.from_scene_file(args.scene, seed=args.seed)
    try:
        rng = np.random.default_rng(args.seed)
        hand = args.hand or cell.world.hands[0]
        if hand not in cell.world.hands:
            parser.error(f"--hand: the scene has hands {', '.join(cell.world.hands)}")
        resolution = cell.settings.motion.check_resolution
        print(f"scene {args.scene}, hand {hand}, {args.samples} configurations per case, seed {args.seed}")

        free = cell.checker.context(cell.initial_state(), hand)
        report("random configurations", free, [cell.world.random_configuration(hand, rng) for _ in range(args.samples)])

        free_segments = SegmentChecker(cell.world, free, resolution)
        near, pairs = near_table_segments(cell, free_segments, args.samples, rng, 0.0)
        report("along segments near the table", free, near)

        state, held = holding_state(cell, hand)
        carrying = cell.checker.context(state, hand)
        height = cell.scene.object(held).height
        carrying_segments = SegmentChecker(cell.world, carrying, resolution)
        near_held, held_pairs = near_table_segments(cell, carrying_segments, args.samples, rng, height)
        report(f"along segments near the table, holding {held}", carrying, near_held)

        report_segments("the same segments near the table, whole (segment_free)", free_segments, pairs)
        report_segments(f"the same segments near the table, whole, holding {held}", carrying_segments, held_pairs)
    finally:
        cell.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
