"""What a replay found, as values and as the lines a robot program prints.

`SimRobot` (``sim_robot.py``) records problems instead of raising them, so one run lists
all of them: collisions (per motion, with the bodies that met and how deep), faults (a
path that starts away from the arm, a joint limit, a grasp that misses, an object let go in
mid-air, ...) and unmet goal atoms; `SimReport.ok` is what the program's exit status says.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from attachments.robot.pose import Pose

Configuration = tuple[float, ...]


@dataclass(frozen=True)
class Collision:
    """One motion (or one moment) that collided: where along it and which bodies met."""

    action: str  # label of the action being executed
    motion: str  # the command, e.g. "execute_path"
    first: float  # waypoint position of the first colliding configuration (3.5 = halfway from 3 to 4)
    last: float
    configurations: int  # how many checked configurations collided
    pairs: tuple[tuple[str, str], ...]
    depth: float = 0.0  # the deepest interpenetration seen, metres

    def describe(self) -> str:
        if self.last < 0.0:
            where = "where it stands"
        elif self.first == self.last:
            where = f"at waypoint {self.first:.2f}"
        else:
            where = f"at waypoints {self.first:.2f}-{self.last:.2f}"
        bodies = ", ".join(f"{a} with {b}" for a, b in self.pairs) or "unnamed bodies"
        return (f"{self.action}: {self.motion} {where} ({self.configurations} configurations, "
                f"up to {self.depth * 1000:.1f} mm deep): {bodies}")


@dataclass(frozen=True)
class Snapshot:
    """Where everything is at one instant, for pictures (`render.py`)."""

    action: int  # number of the action being executed (0 = before the first)
    arms: tuple[tuple[str, Configuration], ...]
    fingers: tuple[tuple[str, float], ...]
    objects: tuple[tuple[str, Pose], ...]  # base-centre frames
    bases: tuple[tuple[str, Pose], ...] = ()  # where each arm's base stands, if the robot drives


@dataclass(frozen=True)
class SimReport:
    """What a run found; `ok` is what the program's exit status says."""

    actions: int
    motions: int
    configurations_checked: int
    collisions: tuple[Collision, ...]
    faults: tuple[str, ...]
    goal_failures: tuple[str, ...] | None  # None: the goal was not checked
    goal_atoms: int = 0

    @property
    def ok(self) -> bool:
        return not self.collisions and not self.faults and self.goal_failures == ()

    def lines(self) -> list[str]:
        out = [f"executed {self.actions} actions, {self.motions} motions, "
               f"{self.configurations_checked} configurations checked"]
        if self.collisions:
            out.append(f"collisions: {len(self.collisions)}")
            out.extend(f"  {collision.describe()}" for collision in self.collisions)
        else:
            out.append("collisions: none")
        if self.faults:
            out.append(f"faults: {len(self.faults)}")
            out.extend(f"  {fault}" for fault in self.faults)
        else:
            out.append("faults: none")
        if self.goal_failures is None:
            out.append("goal: not checked")
        elif self.goal_failures:
            out.append("goal: FAILS " + "; ".join(self.goal_failures))
        elif self.goal_atoms == 0:
            out.append("goal: not checked (no geometric atom in it)")
        else:
            out.append(f"goal: holds ({self.goal_atoms} atoms)")
        return out


# Colliding configurations whose body pairs are kept, per motion (the rest are counted).
NAMED_COLLISIONS_PER_MOTION = 40


@dataclass
class MotionLog:
    """The collisions of one checked motion, gathered into one `Collision`."""

    action: str
    name: str
    first: float = -1.0
    last: float = -1.0
    count: int = 0
    depth: float = 0.0
    pairs: list[tuple[str, str]] = field(default_factory=list)

    def add(self, where: float, contacts: Iterable) -> None:
        """Record a colliding configuration at waypoint position `where` (-1: no motion)."""
        if self.count == 0:
            self.first = where
        self.last = where
        self.count += 1
        for contact in contacts:
            self.depth = max(self.depth, contact.depth)
            pair = (contact.a, contact.b)
            if self.count <= NAMED_COLLISIONS_PER_MOTION and pair not in self.pairs:
                self.pairs.append(pair)

    def collision(self) -> Collision | None:
        if not self.count:
            return None
        return Collision(self.action, self.name, self.first, self.last, self.count, tuple(self.pairs), self.depth)
