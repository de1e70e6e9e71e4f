"""A simulated two-arm robot that generated robot programs run against.

The planner's claim about a plan is geometric: every path is collision-free
and at the end every goal object stands in its region. A generated program
(`program.py`) replays the plan command by command - finger motions, arm
paths, straight TCP lines, grasp, bind, release, as in the paper's Fig. 3 -
on this robot, which builds its own fresh PyBullet world from the scene file
and re-checks every motion densely (1 cm, finer than the planner's 2 cm)
with the FCL models. Nothing the planner computed is trusted: the robot
keeps its own record of where the arms, fingers and objects are, an object
moves only if a hand has gripped and bound it, and a released object must
come to rest on a surface.

Problems are recorded, never raised, so one run lists all of them:
collisions (with the names of the colliding bodies), faults (a path that
starts away from where the arm is, a joint limit, a grasp that misses, an
object let go in mid-air, ...) and unmet goal atoms. `finish` prints the
summary and returns the exit status a program should end with.

Limitation: an empty hand's fingers are modelled as the planner models them
(open) when that arm is not the one moving.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from attachments.robot.collision import ArmCollisionContext, CollisionChecker
from attachments.robot.motion import lever_arms
from attachments.robot.pose import Pose, UprightPose, rotate_vector, yaw_of_quaternion
from attachments.robot.scene import Scene, load_scene
from attachments.robot.state import Configuration, GeometricState, HeldPlacement
from attachments.robot.world import RobotWorld

# No point of the arm or held object moves farther than this between two
# checked configurations (the lever-arm bound of motion.py).
CHECK_RESOLUTION = 0.01  # metres
# A path must start this close (max joint difference) to where the arm is.
CONTINUITY_TOLERANCE = 1e-3  # radians
JOINT_LIMIT_TOLERANCE = 1e-6  # radians
# TCP waypoints of a Cartesian motion must lie this close to the straight line.
LINE_TOLERANCE = 0.005  # metres
# A released object counts as resting if its bottom is this close above a
# surface (the planner puts objects 2 mm above) and it stands upright.
REST_HEIGHT_TOLERANCE = 0.01  # metres
UPRIGHT_TOLERANCE = 0.05  # radians of tilt
# expect_resting: the object is where the plan said, this close.
POSE_TOLERANCE = 0.005  # metres
# Snapshots (for pictures) every this much joint motion (max over joints).
SNAPSHOT_STEP = 0.05  # radians
# Colliding configurations whose body pairs are named, per motion (naming is slow).
NAMED_COLLISIONS_PER_MOTION = 40


@dataclass(frozen=True)
class Collision:
    """One motion that collided: where along it and which bodies touched."""

    action: str  # label of the action being executed
    motion: str  # the command, e.g. "execute_path"
    first: float  # waypoint position of the first colliding configuration (3.5 = halfway from 3 to 4)
    last: float
    configurations: int  # how many checked configurations collided
    pairs: tuple[tuple[str, str], ...]

    def describe(self) -> str:
        if self.last < 0.0:
            where = "where the arm stands"
        elif self.first == self.last:
            where = f"at waypoint {self.first:.2f}"
        else:
            where = f"at waypoints {self.first:.2f}-{self.last:.2f}"
        bodies = ", ".join(f"{a} with {b}" for a, b in self.pairs) or "unnamed bodies"
        return f"{self.action}: {self.motion} {where} ({self.configurations} configurations): {bodies}"


@dataclass(frozen=True)
class Snapshot:
    """Where everything is at one instant, for pictures (`render.py`)."""

    action: int  # number of the action being executed (0 = before the first)
    arms: tuple[tuple[str, Configuration], ...]
    fingers: tuple[tuple[str, float], ...]
    objects: tuple[tuple[str, Pose], ...]  # base-centre frames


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
        else:
            out.append(f"goal: holds ({self.goal_atoms} atoms)")
        return out


@dataclass
class _Grip:
    """An object between a hand's closed fingers; it follows once bound."""

    hand: str
    tcp_in_object: Pose
    opening: float
    yaw: float
    bound: bool = False


@dataclass
class _Motion:
    """Bookkeeping of one checked motion."""

    action: str
    name: str
    first: float = -1.0
    last: float = -1.0
    count: int = 0
    pairs: list[tuple[str, str]] = field(default_factory=list)

    def add(self, where: float, pairs: Iterable[tuple[str, str]] | None) -> None:
        if self.count == 0:
            self.first = where
        self.last = where
        self.count += 1
        for pair in pairs or ():
            if pair not in self.pairs:
                self.pairs.append(pair)


class SimRobot:
    """The robot a generated program drives; see the module docstring."""

    def __init__(self, scene_path: str | Path, check_collisions: bool = True, record: bool = False) -> None:
        self.scene: Scene = load_scene(scene_path)
        self.world = RobotWorld(self.scene)
        self.checker = CollisionChecker(self.world)
        self.check_collisions = check_collisions
        self.record = record
        self._arms: dict[str, Configuration] = {arm.hand: tuple(arm.home) for arm in self.scene.robot.arms}
        self._fingers: dict[str, float] = {hand: self.scene.robot.finger_open for hand in self._arms}
        self._objects: dict[str, UprightPose | _Grip] = {obj.name: obj.initial_pose for obj in self.scene.objects}
        self._action = "before the first action"
        self._action_number = 0
        self._actions = 0
        self._motions = 0
        self._checked = 0
        self._collisions: list[Collision] = []
        self._faults: list[str] = []
        self._goal_failures: list[str] | None = None
        self._goal_atoms = 0
        self.snapshots: list[Snapshot] = []
        self._snapshot()

    # -- lifetime -------------------------------------------------------------

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # -- what the state is ----------------------------------------------------

    def arm(self, hand: str) -> Configuration:
        return self._arms[hand]

    def fingers(self, hand: str) -> float:
        return self._fingers[hand]

    def object_pose(self, obj: str) -> Pose:
        """The object's base-centre frame now (resting or carried)."""
        placement = self._objects[obj]
        if isinstance(placement, UprightPose):
            return placement.to_pose()
        return self._tcp(placement.hand) * placement.tcp_in_object.inverse()

    def resting_pose(self, obj: str) -> UprightPose | None:
        placement = self._objects[obj]
        return placement if isinstance(placement, UprightPose) else None

    def holder(self, obj: str) -> str | None:
        placement = self._objects[obj]
        return placement.hand if isinstance(placement, _Grip) else None

    # -- commands a program calls -------------------------------------------

    def begin_action(self, number: int, action: str, args: Sequence[str]) -> None:
        """Label what follows (collisions and faults name the action)."""
        self._action_number = int(number)
        self._action = f"step {int(number)} {action}({', '.join(args)})"
        self._actions += 1

    def move_hand(self, hand: str, fingers: float) -> None:
        """Move the fingers of `hand` to the joint value `fingers` (per finger)."""
        self._known_hand(hand)
        if not 0.0 <= fingers <= self.scene.robot.finger_open + 1e-9:
            self._fault(f"fingers of {hand} to {fingers:.4f}: outside [0, {self.scene.robot.finger_open}]")
            fingers = min(max(fingers, 0.0), self.scene.robot.finger_open)
        gripped = self._gripped_by(hand)
        if gripped is not None:
            self._fault(f"fingers of {hand} moved while gripping {gripped} (use release)")
            return
        self._fingers[hand] = float(fingers)
        self._check_here(hand, "move_hand")
        self._snapshot()

    def execute_path(self, hand: str, path: Sequence[Sequence[float]], shorten: bool = True) -> None:
        """Follow a joint-space path (e.g. from RRT-Connect).

        The path as given is checked densely, so a collision the planner
        missed is reported; with `shorten` (and collision checking on) the
        robot then runs a shortcut version of it whose every shortcut is
        collision-free, as the paper's executor smooths RRT paths.
        """
        waypoints = self._start_motion(hand, path, "execute_path")
        if waypoints is None:
            return
        if shorten and self.check_collisions:
            waypoints = self._shortened(hand, waypoints)
        self._finish_motion(hand, waypoints)

    def move_cartesian(self, hand: str, path: Sequence[Sequence[float]]) -> None:
        """Follow joint waypoints of a straight TCP line, as given (no shortening:
        a shortcut in joint space would leave the line)."""
        waypoints = self._start_motion(hand, path, "move_cartesian")
        if waypoints is None:
            return
        start = self.world.tcp_pose(hand, waypoints[0]).position
        end = self.world.tcp_pose(hand, waypoints[-1]).position
        worst = max(_distance_to_segment(self.world.tcp_pose(hand, q).position, start, end) for q in waypoints)
        if worst > LINE_TOLERANCE:
            self._fault(f"move_cartesian of {hand}: the TCP leaves the straight line by {worst * 1000:.1f} mm")
        self._finish_motion(hand, waypoints)

    def grasp(self, hand: str, obj: str, fingers: float) -> None:
        """Close the fingers of `hand` to `fingers` around `obj`.

        The object must stand between the fingers (the TCP inside its
        cylinder) and the closed gap must fit its diameter; from now on the
        hand may touch it. It moves with the hand only after `bind`.
        """
        self._known_hand(hand)
        self._known_object(obj)
        if self._gripped_by(hand) is not None:
            self._fault(f"grasp {obj} with {hand}: the hand already grips {self._gripped_by(hand)}")
            return
        placement = self._objects[obj]
        if not isinstance(placement, UprightPose):
            self._fault(f"grasp {obj} with {hand}: it is gripped by {placement.hand}")
            return
        spec = self.scene.object(obj)
        tcp = self._tcp(hand)
        object_frame = placement.to_pose()
        tcp_in_object = object_frame.inverse() * tcp
        x, y, z = tcp_in_object.position
        if math.hypot(x, y) > spec.radius or not 0.0 <= z <= spec.height:
            self._fault(f"grasp {obj} with {hand}: the hand is not around it "
                        f"(TCP {math.hypot(x, y) * 1000:.0f} mm off its axis, {z * 1000:.0f} mm above its base)")
            return
        gap = 2.0 * fingers
        if not 2.0 * spec.radius - 0.01 <= gap <= 2.0 * spec.radius + 0.005:
            self._fault(f"grasp {obj} with {hand}: fingers close to a {gap * 1000:.0f} mm gap, "
                        f"the object is {2 * spec.radius * 1000:.0f} mm wide")
            return
        self._objects[obj] = _Grip(hand, tcp_in_object, float(fingers), placement.yaw)
        self._fingers[hand] = float(fingers)
        self._check_here(hand, "grasp")
        self._snapshot()

    def bind(self, hand: str, obj: str) -> None:
        """Make the gripped object follow the hand."""
        grip = self._objects.get(obj)
        if not isinstance(grip, _Grip) or grip.hand != hand:
            self._fault(f"bind {obj} to {hand}: {hand} does not grip it")
            return
        grip.bound = True

    def release(self, hand: str, obj: str, fingers: float | None = None) -> None:
        """Open the fingers (fully unless `fingers` is given) and let go of
        `obj`, which must then stand upright on a table or obstacle."""
        grip = self._objects.get(obj)
        if not isinstance(grip, _Grip) or grip.hand != hand:
            self._fault(f"release {obj} from {hand}: {hand} does not grip it")
            return
        pose = self.object_pose(obj)
        resting = UprightPose(*pose.position, yaw_of_quaternion(pose.orientation))
        tilt = math.acos(max(-1.0, min(1.0, rotate_vector(pose.orientation, (0.0, 0.0, 1.0))[2])))
        if tilt > UPRIGHT_TOLERANCE:
            self._fault(f"release {obj}: it is tilted by {math.degrees(tilt):.1f} degrees")
        support = self._support_under(resting)
        if support is None:
            self._fault(f"release {obj}: nothing supports it at ({resting.x:.3f}, {resting.y:.3f}, {resting.z:.3f})")
        self._objects[obj] = resting
        self._check_resting_overlap(obj)
        opening = self.scene.robot.finger_open if fingers is None else float(fingers)
        self._fingers[hand] = opening
        self._check_here(hand, "release")
        self._snapshot()

    def expect_resting(self, obj: str, x: float, y: float, z: float) -> None:
        """Guard: `obj` rests where the plan put it (POSE_TOLERANCE)."""
        resting = self.resting_pose(obj)
        if resting is None:
            self._fault(f"expected {obj} resting at ({x:.3f}, {y:.3f}, {z:.3f}); it is held by {self.holder(obj)}")
        elif math.dist((resting.x, resting.y, resting.z), (x, y, z)) > POSE_TOLERANCE:
            self._fault(f"expected {obj} resting at ({x:.3f}, {y:.3f}, {z:.3f}); it is at "
                        f"({resting.x:.3f}, {resting.y:.3f}, {resting.z:.3f})")

    # -- the result -----------------------------------------------------------

    def check_goal(self, goal_atoms: Iterable[Sequence[str]]) -> list[str]:
        """Which goal atoms fail; ("in", obj, region) holds if obj rests upright
        at the region's surface height with its footprint inside the rectangle."""
        failures = []
        atoms = list(goal_atoms)
        for atom in atoms:
            problem = self._goal_problem(tuple(atom))
            if problem is not None:
                failures.append(problem)
        self._goal_failures = failures
        self._goal_atoms = len(atoms)
        return failures

    def report(self) -> SimReport:
        return SimReport(
            actions=self._actions,
            motions=self._motions,
            configurations_checked=self._checked,
            collisions=tuple(self._collisions),
            faults=tuple(self._faults),
            goal_failures=None if self._goal_failures is None else tuple(self._goal_failures),
            goal_atoms=self._goal_atoms,
        )

    def finish(self, goal_atoms: Iterable[Sequence[str]]) -> int:
        """Check the goal, print the summary; 0 only without any problem."""
        self.check_goal(goal_atoms)
        report = self.report()
        for line in report.lines():
            print(line)
        return 0 if report.ok else 1

    # -- motions --------------------------------------------------------------

    def _start_motion(self, hand: str, path: Sequence[Sequence[float]], name: str) -> list[Configuration] | None:
        """Validate a path; returns it with the current configuration first."""
        self._known_hand(hand)
        waypoints = [tuple(float(v) for v in q) for q in path]
        if not waypoints or any(len(q) != len(self._arms[hand]) for q in waypoints):
            self._fault(f"{name} of {hand}: a path needs waypoints of {len(self._arms[hand])} joint values")
            return None
        if not all(math.isfinite(v) for q in waypoints for v in q):
            self._fault(f"{name} of {hand}: the path holds a non-finite number")
            return None
        grip = self._gripped_by(hand)
        if grip is not None and not self._grip(grip).bound:
            self._fault(f"{name} of {hand}: it grips {grip} without binding it; binding it now")
            self._grip(grip).bound = True
        here = self._arms[hand]
        jump = max(abs(a - b) for a, b in zip(here, waypoints[0]))
        if jump > CONTINUITY_TOLERANCE:
            self._fault(f"{name} of {hand}: the path starts {jump:.3f} rad away from the arm's configuration")
        waypoints[0:0] = [here]
        lower, upper = self.world.joint_limits(hand)
        for index, q in enumerate(waypoints[1:]):
            if not all(lo - JOINT_LIMIT_TOLERANCE <= v <= hi + JOINT_LIMIT_TOLERANCE for lo, v, hi in zip(lower, q, upper)):
                self._fault(f"{name} of {hand}: waypoint {index} is outside the joint limits")
                break
        self._motions += 1
        if self.check_collisions:
            self._check_path(hand, waypoints, name)
        return waypoints

    def _finish_motion(self, hand: str, waypoints: list[Configuration]) -> None:
        if self.record:
            for a, b in zip(waypoints, waypoints[1:]):
                steps = max(1, math.ceil(max(abs(x - y) for x, y in zip(a, b)) / SNAPSHOT_STEP))
                for k in range(1, steps + 1):
                    self._arms[hand] = _lerp(a, b, k / steps)
                    self._snapshot()
        self._arms[hand] = waypoints[-1]

    def _check_path(self, hand: str, waypoints: list[Configuration], name: str) -> None:
        """Check every configuration along the path at CHECK_RESOLUTION; the
        first waypoint is the arm's current configuration (the index offset
        makes reported waypoint positions those of the program's path)."""
        context = self._context(hand)
        reach = lever_arms(self.world, context)
        motion = _Motion(self._action, name)
        for index, (a, b) in enumerate(zip(waypoints, waypoints[1:])):
            steps = _steps(reach, a, b)
            for k in range(0 if index == 0 else 1, steps + 1):
                q = _lerp(a, b, k / steps)
                self._checked += 1
                if context.in_collision(q):
                    named = motion.count < NAMED_COLLISIONS_PER_MOTION
                    motion.add(index - 1 + k / steps, context.colliding_pairs(q) if named else None)
        self._record(motion)

    def _shortened(self, hand: str, waypoints: list[Configuration]) -> list[Configuration]:
        """Greedy shortcuts: from each kept waypoint jump to the farthest later
        one that a collision-free straight segment reaches (deterministic)."""
        context = self._context(hand)
        reach = lever_arms(self.world, context)

        def free(a: Configuration, b: Configuration) -> bool:
            steps = _steps(reach, a, b)
            for k in range(1, steps):
                self._checked += 1
                if context.in_collision(_lerp(a, b, k / steps)):
                    return False
            return True

        kept = [waypoints[0]]
        i = 0
        while i < len(waypoints) - 1:
            j = len(waypoints) - 1
            while j > i + 1 and not free(waypoints[i], waypoints[j]):
                j -= 1
            kept.append(waypoints[j])
            i = j
        return kept

    def _check_here(self, hand: str, name: str) -> None:
        """Check the arm where it stands (after a finger motion or a grasp)."""
        if not self.check_collisions:
            return
        context = self._context(hand)
        motion = _Motion(self._action, name)
        self._checked += 1
        q = self._arms[hand]
        if context.in_collision(q):
            motion.add(-1.0, context.colliding_pairs(q))
        self._record(motion)

    def _check_resting_overlap(self, obj: str) -> None:
        """A put-down object must not stand inside another resting one."""
        spec, pose = self.scene.object(obj), self._objects[obj]
        assert isinstance(pose, UprightPose)
        for other, placement in self._objects.items():
            if other == obj or not isinstance(placement, UprightPose):
                continue
            other_spec = self.scene.object(other)
            apart = math.hypot(pose.x - placement.x, pose.y - placement.y) >= spec.radius + other_spec.radius
            stacked = pose.z >= placement.z + other_spec.height or placement.z >= pose.z + spec.height
            if not (apart or stacked):
                self._collisions.append(Collision(self._action, "release", -1.0, -1.0, 1, ((obj, other),)))

    def _record(self, motion: _Motion) -> None:
        if motion.count:
            self._collisions.append(
                Collision(motion.action, motion.name, motion.first, motion.last, motion.count, tuple(motion.pairs))
            )

    def _context(self, hand: str) -> ArmCollisionContext:
        context = ArmCollisionContext(self.checker, self._geometric_state(), hand)
        context.finger_opening = self._fingers[hand]
        return context

    def _geometric_state(self) -> GeometricState:
        """The robot's own record in the planner's state type, for the checker."""
        objects = []
        for name, placement in sorted(self._objects.items()):
            if isinstance(placement, _Grip):
                placement = HeldPlacement(placement.hand, "sim", placement.tcp_in_object, placement.opening, placement.yaw)
            objects.append((name, placement))
        return GeometricState(arms=tuple(sorted(self._arms.items())), objects=tuple(objects))

    # -- goal -----------------------------------------------------------------

    def _goal_problem(self, atom: tuple[str, ...]) -> str | None:
        if len(atom) != 3 or atom[0] != "in":
            return f"({' '.join(atom)}): only (in object region) goals can be checked"
        _, obj, region_name = atom
        shown = f"(in {obj} {region_name})"
        names = {spec.name for spec in self.scene.objects}
        regions = {spec.name for spec in self.scene.regions}
        if obj not in names or region_name not in regions:
            return f"{shown}: the scene has no such object or region"
        pose = self.resting_pose(obj)
        if pose is None:
            return f"{shown}: {obj} is held by {self.holder(obj)}"
        region, spec = self.scene.region(region_name), self.scene.object(obj)
        if not region.contains_disc(pose.x, pose.y, spec.radius - 1e-4):
            return f"{shown}: {obj} stands at ({pose.x:.3f}, {pose.y:.3f}), its footprint is not inside the region"
        height = pose.z - region.z
        if not -1e-3 <= height <= REST_HEIGHT_TOLERANCE:
            return f"{shown}: {obj}'s base is {height * 1000:.0f} mm above the region's surface"
        return None

    # -- helpers --------------------------------------------------------------

    def _support_under(self, pose: UprightPose) -> str | None:
        for box in self.scene.static_boxes:
            (cx, cy, _), (hx, hy, _) = box.center, box.half_extents
            height = pose.z - box.top_z
            if abs(pose.x - cx) <= hx and abs(pose.y - cy) <= hy and -1e-3 <= height <= REST_HEIGHT_TOLERANCE:
                return box.name
        return None

    def _tcp(self, hand: str) -> Pose:
        return self.world.tcp_pose(hand, self._arms[hand])

    def _gripped_by(self, hand: str) -> str | None:
        for name, placement in self._objects.items():
            if isinstance(placement, _Grip) and placement.hand == hand:
                return name
        return None

    def _grip(self, obj: str) -> _Grip:
        grip = self._objects[obj]
        assert isinstance(grip, _Grip)
        return grip

    def _known_hand(self, hand: str) -> None:
        if hand not in self._arms:
            raise KeyError(f"no hand {hand!r}; the scene's hands are {sorted(self._arms)}")

    def _known_object(self, obj: str) -> None:
        if obj not in self._objects:
            raise KeyError(f"no object {obj!r} in the scene")

    def _fault(self, message: str) -> None:
        self._faults.append(f"{self._action}: {message}")

    def _snapshot(self) -> None:
        if not self.record:
            return
        objects = tuple((name, self.object_pose(name)) for name in sorted(self._objects))
        self.snapshots.append(
            Snapshot(self._action_number, tuple(sorted(self._arms.items())), tuple(sorted(self._fingers.items())), objects)
        )

    def show(self, snapshot: Snapshot) -> None:
        """Put the PyBullet bodies where `snapshot` says (before a picture)."""
        fingers = dict(snapshot.fingers)
        for hand, q in snapshot.arms:
            self.world.set_arm(hand, q, fingers[hand])
        for name, pose in snapshot.objects:
            self.world.set_object_pose(name, pose)


def _lerp(a: Configuration, b: Configuration, t: float) -> Configuration:
    return tuple(x + t * (y - x) for x, y in zip(a, b))


def _steps(reach: Sequence[float], a: Configuration, b: Configuration) -> int:
    sweep = sum(r * abs(y - x) for r, x, y in zip(reach, a, b))
    return max(1, math.ceil(sweep / CHECK_RESOLUTION))


def _distance_to_segment(p: Sequence[float], a: Sequence[float], b: Sequence[float]) -> float:
    ab = [y - x for x, y in zip(a, b)]
    length2 = sum(c * c for c in ab)
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, sum((pc - ac) * c for pc, ac, c in zip(p, a, ab)) / length2))
    return math.dist(p, [ac + t * c for ac, c in zip(a, ab)])
