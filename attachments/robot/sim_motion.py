"""Dense collision checking of the replayed motions, with the replayer's own bound.

Along a straight joint-space segment every configuration is checked so densely that no
point of the moving arm, or of the object it holds, moves more than CHECK_RESOLUTION
between two checked configurations: the joints' lever arms come from the replay's own
PyBullet world (`SimWorld.lever_arms`), the verdicts from the contact judge
(`sim_contacts.py`). What does not move during a motion (the other arm, resting objects,
the boxes) is placed once from the robot's record before the motion is checked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from attachments.robot.sim_contacts import Contact, ContactJudge, Holding
from attachments.robot.sim_report import MotionLog
from attachments.robot.sim_state import RobotRecord
from attachments.robot.sim_world import Configuration

CHECK_RESOLUTION = 0.01  # metres; the planner checks at 2 cm


class MotionChecker:
    """Checks configurations, segments and paths of one arm against everything else."""

    def __init__(self, record: RobotRecord, judge: ContactJudge) -> None:
        self.record = record
        self.judge = judge
        self.checked = 0  # configurations checked so far

    def lever_arms(self, hand: str) -> tuple[float, ...]:
        """The joints' lever arms of `hand`, the object it grips included."""
        record = self.record
        held = record.gripped_by(hand)
        reach = 0.0
        if held is not None:
            spec = record.scene.object(held)
            offset = math.dist(record.grip(held).tcp_in_object.position, (0.0, 0.0, spec.height / 2.0))
            reach = offset + math.hypot(spec.radius, spec.height / 2.0)
        return record.world.lever_arms(hand, record.scene.robot.arm(hand).home, reach)

    def at(self, hand: str, q: Configuration, holding: Holding) -> list[Contact]:
        """Collisions with arm `hand` (and what it holds) at q; the rest placed beforehand."""
        self.checked += 1
        self.record.place_arm(hand, q)
        return self.judge.moving(hand, self.record.gripped_by(hand), holding)

    def here(self, hand: str, log: MotionLog) -> None:
        """The arm where the record has it (after a finger motion, say)."""
        self.record.place_all()
        found = self.at(hand, self.record.arms[hand], self.record.holding())
        if found:
            log.add(-1.0, found)

    def path(self, hand: str, waypoints: Sequence[Configuration], log: MotionLog) -> None:
        """Every segment of `waypoints`, their first being where the arm is now (so the
        positions in `log` count the program's own waypoints from 0)."""
        reach = self.lever_arms(hand)
        self.record.place_all()
        holding = self.record.holding()
        for index, (a, b) in enumerate(zip(waypoints, waypoints[1:])):
            steps = _steps(reach, a, b)
            for k in range(0 if index == 0 else 1, steps + 1):
                found = self.at(hand, lerp(a, b, k / steps), holding)
                if found:
                    log.add(index - 1 + k / steps, found)

    def shortened(self, hand: str, waypoints: list[Configuration]) -> list[Configuration]:
        """Greedy shortcuts: from each kept waypoint jump to the farthest later one that a
        collision-free straight segment reaches (deterministic)."""
        reach = self.lever_arms(hand)
        self.record.place_all()
        holding = self.record.holding()

        def free(a: Configuration, b: Configuration) -> bool:
            steps = _steps(reach, a, b)
            return not any(self.at(hand, lerp(a, b, k / steps), holding) for k in range(1, steps))

        kept = [waypoints[0]]
        i = 0
        while i < len(waypoints) - 1:
            j = len(waypoints) - 1
            while j > i + 1 and not free(waypoints[i], waypoints[j]):
                j -= 1
            kept.append(waypoints[j])
            i = j
        return kept


def lerp(a: Configuration, b: Configuration, t: float) -> Configuration:
    return tuple(x + t * (y - x) for x, y in zip(a, b))


def _steps(reach: Sequence[float], a: Configuration, b: Configuration) -> int:
    sweep = sum(r * abs(y - x) for r, x, y in zip(reach, a, b))
    return max(1, math.ceil(sweep / CHECK_RESOLUTION))
