"""A simulated two-arm robot that generated robot programs run against.

The planner's claim about a plan is geometric: every path is collision-free and at the
end every goal object stands in its region. A generated program (`program.py`) replays
the plan command by command - finger motions, arm paths, straight TCP lines, grasp, bind,
release, as in the paper's Fig. 3 - on this robot, which judges it independently of the
planner:

- its world is its own (`sim_world.py`): a fresh PyBullet client built from the scene
  file, the arms loaded from the URDF, boxes and cylinders as PyBullet shapes;
- its record of where the arms, fingers and objects are is its own (`sim_state.py`): an
  object moves only while a hand has gripped and bound it, and a released object must
  come to rest on a surface;
- collisions are PyBullet's contact queries with the judge's own allowed-contact rules and
  a 1 mm penetration tolerance (`sim_contacts.py`), not the planner's FCL model;
- every motion is checked densely (`sim_motion.py`): no point of the arm or of the held
  object moves more than CHECK_RESOLUTION (1 cm, finer than the planner's 2 cm) between
  checked configurations, by the replayer's own lever-arm bound.

Problems are recorded, never raised, so one run lists all of them (`sim_report.py`);
`finish` prints the summary and returns the exit status a program should end with: 0 only
without any collision or fault and with the goal holding.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

from attachments.robot.pose import Pose, UprightPose, rotate_vector, yaw_of_quaternion
from attachments.robot.scene import Scene, StationSpec, load_scene_file
from attachments.robot.sim_contacts import ContactJudge
from attachments.robot.sim_motion import CHECK_RESOLUTION, MotionChecker, lerp
from attachments.robot.sim_report import Collision, MotionLog, SimReport, Snapshot
from attachments.robot.sim_state import REST_HEIGHT_TOLERANCE, Grip, RobotRecord
from attachments.robot.sim_world import Configuration, SimWorld

__all__ = ["CHECK_RESOLUTION", "Collision", "SimReport", "SimRobot", "Snapshot"]

# A path must start this close (max joint difference) to where the arm is.
CONTINUITY_TOLERANCE = 1e-3  # radians
JOINT_LIMIT_TOLERANCE = 1e-6  # radians
# TCP waypoints of a Cartesian motion must lie this close to the straight line.
LINE_TOLERANCE = 0.005  # metres
UPRIGHT_TOLERANCE = 0.05  # radians of tilt of a released object
# expect_resting: the object is where the plan said, this close.
POSE_TOLERANCE = 0.005  # metres
# Snapshots (for pictures) every this much joint motion (max over joints).
SNAPSHOT_STEP = 0.05  # radians
DRIVE_CHECK_STEP = 0.01  # metres of base travel, or radians of turn, between judged poses of a drive


class SimRobot:
    """The robot a generated program drives; see the module docstring."""

    def __init__(self, scene_path: str | Path, check_collisions: bool = True, record: bool = False) -> None:
        self.scene: Scene = load_scene_file(scene_path)
        self.world = SimWorld(self.scene)
        self.judge = ContactJudge(self.world)
        self.state = RobotRecord(self.scene, self.world)
        self.checker = MotionChecker(self.state, self.judge)
        self.check_collisions = check_collisions
        self.record = record
        self._action = "before the first action"
        self._action_number = 0
        self._actions = 0
        self._motions = 0
        self._collisions: list[Collision] = []
        self._faults: list[str] = []
        self._goal_failures: list[str] | None = None
        self._goal_atoms = 0
        self.snapshots: list[Snapshot] = []
        if check_collisions:  # the scene as given must be free too
            self.state.place_all()
            log = MotionLog("initial state", "scene")
            found = self.judge.everything(self.state.holding())
            self.checker.checked += 1
            if found:
                log.add(-1.0, found)
            self._record(log)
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
        return self.state.arms[hand]

    def fingers(self, hand: str) -> float:
        return self.state.fingers[hand]

    def object_pose(self, obj: str):
        """The object's base-centre frame now (resting or carried)."""
        return self.state.object_pose(obj)

    def resting_pose(self, obj: str) -> UprightPose | None:
        return self.state.resting_pose(obj)

    def holder(self, obj: str) -> str | None:
        return self.state.holder(obj)

    # -- commands a program calls -------------------------------------------

    def begin_action(self, number: int, action: str, args: Sequence[str]) -> None:
        """Label what follows (collisions and faults name the action)."""
        self._action_number = int(number)
        self._action = f"step {int(number)} {action}({', '.join(args)})"
        self._actions += 1

    def move_hand(self, hand: str, fingers: float) -> None:
        """Move the fingers of `hand` to the joint value `fingers` (per finger)."""
        self._known_hand(hand)
        finger_open = self.scene.robot.finger_open
        if not 0.0 <= fingers <= finger_open + 1e-9:
            self._fault(f"fingers of {hand} to {fingers:.4f}: outside [0, {finger_open}]")
            fingers = min(max(fingers, 0.0), finger_open)
        gripped = self.state.gripped_by(hand)
        if gripped is not None:
            self._fault(f"fingers of {hand} moved while gripping {gripped} (use release)")
            return
        self.state.fingers[hand] = float(fingers)
        self._check_here(hand, "move_hand")
        self._snapshot()

    def execute_path(self, hand: str, path: Sequence[Sequence[float]], shorten: bool = True) -> None:
        """Follow a joint-space path (e.g. from RRT-Connect).

        The path as given is checked densely, so a collision the planner missed is
        reported; with `shorten` (and collision checking on) the robot then runs a
        shortcut version of it whose every shortcut is collision-free, as the paper's
        executor smooths RRT paths.
        """
        waypoints = self._start_motion(hand, path, "execute_path")
        if waypoints is None:
            return
        if shorten and self.check_collisions:
            waypoints = self.checker.shortened(hand, waypoints)
        self._finish_motion(hand, waypoints)

    def drive(self, station: str, path: Sequence[Sequence[float]]) -> None:
        """Drive the base along `path` (x, y and heading of the middle of the arms' bases)
        to `station`, both arms at home: the arms and what they hold are judged against the
        world every DRIVE_CHECK_STEP metres or radians of the way."""
        index = next((k for k, spec in enumerate(self.scene.stations) if spec.name == station), None)
        if index is None:
            self._fault(f"drive to {station!r}: the scene has no such station")
            return
        start, end = self.scene.stations[self.state.station], self.scene.stations[index]
        for arm in start.arms:
            away = max(abs(a - b) for a, b in zip(self.state.arms[arm.hand], arm.home))
            if away > CONTINUITY_TOLERANCE:
                self._fault(f"drive to {station}: the {arm.hand} arm is {away:.3f} rad from home")
        poses = [tuple(float(v) for v in pose) for pose in path]
        if len(poses) < 2 or any(len(pose) != 3 or not all(map(math.isfinite, pose)) for pose in poses):
            self._fault(f"drive to {station}: a base path needs two or more (x, y, heading) waypoints")
            return
        for which, pose, spec in (("starts", poses[0], start), ("ends", poses[-1], end)):
            if _base_gap(pose, spec) > POSE_TOLERANCE:
                self._fault(f"drive to {station}: the path {which} {_base_gap(pose, spec):.3f} away from "
                            f"{spec.name}")
        frame = _base_frame(_station_pose(start))
        offsets = {arm.hand: frame.inverse() * self.state.bases[arm.hand] for arm in start.arms}
        log = MotionLog(self._action, "drive")
        self.state.place_all()
        holding = self.state.holding()
        for number, (a, b) in enumerate(zip(poses, poses[1:])):
            turn = math.remainder(b[2] - a[2], math.tau)
            steps = max(1, math.ceil(max(math.dist(a[:2], b[:2]), abs(turn)) / DRIVE_CHECK_STEP))
            for k in range(0 if number == 0 else 1, steps + 1):
                t = k / steps
                here = _base_frame((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * turn))
                for hand, offset in offsets.items():
                    self.state.bases[hand] = here * offset
                self._place_bases()
                if self.check_collisions:
                    for hand in offsets:
                        found = self.checker.at(hand, self.state.arms[hand], holding)
                        if found:
                            log.add(number - 1 + t, found)
                self._snapshot()
        self._record(log)
        self._motions += 1
        for arm in end.arms:
            self.state.bases[arm.hand] = arm.base
        self.state.station = index
        self._place_bases()
        self._snapshot()

    def _place_bases(self) -> None:
        for hand, base in self.state.bases.items():
            self.world.set_base(hand, base)
        for name in self.state.objects:
            self.world.set_object_pose(name, self.state.object_pose(name))

    def move_cartesian(self, hand: str, path: Sequence[Sequence[float]]) -> None:
        """Follow joint waypoints of a straight TCP line, as given (no shortening: a
        shortcut in joint space would leave the line)."""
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

        The object must stand between the fingers (the TCP inside its cylinder) and the
        closed gap must fit its diameter; from now on the hand may touch it. It moves with
        the hand only after `bind`.
        """
        self._known_hand(hand)
        self._known_object(obj)
        if self.state.gripped_by(hand) is not None:
            self._fault(f"grasp {obj} with {hand}: the hand already grips {self.state.gripped_by(hand)}")
            return
        resting = self.state.resting_pose(obj)
        if resting is None:
            self._fault(f"grasp {obj} with {hand}: it is gripped by {self.state.holder(obj)}")
            return
        spec = self.scene.object(obj)
        tcp_in_object = resting.to_pose().inverse() * self.state.tcp(hand)
        x, y, z = tcp_in_object.position
        if math.hypot(x, y) > spec.radius or not 0.0 <= z <= spec.height:
            self._fault(f"grasp {obj} with {hand}: the hand is not around it "
                        f"(TCP {math.hypot(x, y) * 1000:.0f} mm off its axis, {z * 1000:.0f} mm above its base)")
            return
        gap = 2.0 * (fingers + self.scene.robot.finger_offset)
        # A cylinder is its diameter wide; a mesh as wide as one of its grasps says.
        widths = [2.0 * spec.radius] if spec.mesh_path is None else \
            [grasp.finger_width for grasp in self.scene.grasps_for(spec.kind)]
        if not any(width - 0.01 <= gap <= width + 0.005 for width in widths):
            self._fault(f"grasp {obj} with {hand}: fingers close to a {gap * 1000:.0f} mm gap, "
                        f"the object is {min(widths) * 1000:.0f} mm wide")
            return
        self.state.objects[obj] = Grip(hand, tcp_in_object, float(fingers))
        self.state.fingers[hand] = float(fingers)
        self._check_here(hand, "grasp")
        self._snapshot()

    def bind(self, hand: str, obj: str) -> None:
        """Make the gripped object follow the hand."""
        grip = self.state.grip(obj)
        if grip is None or grip.hand != hand:
            self._fault(f"bind {obj} to {hand}: {hand} does not grip it")
            return
        grip.bound = True

    def release(self, hand: str, obj: str, fingers: float | None = None) -> None:
        """Open the fingers (fully unless `fingers` is given) and let go of `obj`, which
        must then stand upright on a table or obstacle."""
        grip = self.state.grip(obj)
        if grip is None or grip.hand != hand:
            self._fault(f"release {obj} from {hand}: {hand} does not grip it")
            return
        pose = self.state.object_pose(obj)
        resting = UprightPose(*pose.position, yaw_of_quaternion(pose.orientation))
        tilt = math.acos(max(-1.0, min(1.0, rotate_vector(pose.orientation, (0.0, 0.0, 1.0))[2])))
        if tilt > UPRIGHT_TOLERANCE:
            self._fault(f"release {obj}: it is tilted by {math.degrees(tilt):.1f} degrees")
        if self.state.support_under(resting) is None:
            self._fault(f"release {obj}: nothing supports it at ({resting.x:.3f}, {resting.y:.3f}, {resting.z:.3f})")
        self.state.objects[obj] = resting
        self.state.fingers[hand] = self.scene.robot.finger_open if fingers is None else float(fingers)
        if self.check_collisions:  # the object where it stands, and the opened hand around it
            self.state.place_all()
            holding = self.state.holding()
            log = MotionLog(self._action, "release")
            found = self.checker.at(hand, self.state.arms[hand], holding)
            found += self.judge.objects([obj], holding, skip_arms=[hand])
            if found:
                log.add(-1.0, found)
            self._record(log)
        self._snapshot()

    def expect_resting(self, obj: str, x: float, y: float, z: float) -> None:
        """Guard: `obj` rests where the plan put it (POSE_TOLERANCE)."""
        resting = self.state.resting_pose(obj)
        if resting is None:
            self._fault(f"expected {obj} resting at ({x:.3f}, {y:.3f}, {z:.3f}); it is held by "
                        f"{self.state.holder(obj)}")
        elif math.dist((resting.x, resting.y, resting.z), (x, y, z)) > POSE_TOLERANCE:
            self._fault(f"expected {obj} resting at ({x:.3f}, {y:.3f}, {z:.3f}); it is at "
                        f"({resting.x:.3f}, {resting.y:.3f}, {resting.z:.3f})")

    # -- the result -----------------------------------------------------------

    def check_goal(self, goal_atoms: Iterable[Sequence[str]]) -> list[str]:
        """Which goal atoms fail; ("in", obj, region) holds if obj rests upright at the
        region's surface height with its footprint inside the rectangle."""
        atoms = [tuple(atom) for atom in goal_atoms]
        self._goal_failures = [problem for problem in map(self._goal_problem, atoms) if problem is not None]
        self._goal_atoms = len(atoms)
        return list(self._goal_failures)

    def report(self) -> SimReport:
        return SimReport(
            actions=self._actions,
            motions=self._motions,
            configurations_checked=self.checker.checked,
            collisions=tuple(self._collisions),
            faults=tuple(self._faults),
            goal_failures=None if self._goal_failures is None else tuple(self._goal_failures),
            goal_atoms=self._goal_atoms,
        )

    def check_goal_any(self, alternatives: Iterable[Iterable[Sequence[str]]]) -> list[str]:
        """A disjunctive goal: the failures of the first alternative that holds, else of the
        one with the fewest (an empty list when one holds)."""
        best: tuple[list[str], int] | None = None
        for number, atoms in enumerate(alternatives, start=1):
            failures = self.check_goal(atoms)
            if best is None or len(failures) < len(best[0]):
                best = ([f"alternative {number}: {failure}" for failure in failures], self._goal_atoms)
            if not failures:
                break
        if best is None:
            self._goal_failures, self._goal_atoms = None, 0
            return []
        self._goal_failures, self._goal_atoms = best
        return list(best[0])

    def finish_any(self, alternatives: Iterable[Iterable[Sequence[str]]]) -> int:
        """`finish` for a goal that is a disjunction of conjunctions."""
        self.check_goal_any(alternatives)
        return self._print_report()

    def finish(self, goal_atoms: Iterable[Sequence[str]]) -> int:
        """Check the goal, print the summary; 0 only without any problem."""
        self.check_goal(goal_atoms)
        return self._print_report()

    def _print_report(self) -> int:
        report = self.report()
        for line in report.lines():
            print(line)
        return 0 if report.ok else 1

    # -- motions --------------------------------------------------------------

    def _start_motion(self, hand: str, path: Sequence[Sequence[float]], name: str) -> list[Configuration] | None:
        """Validate a path; returns it with the current configuration first."""
        self._known_hand(hand)
        here = self.state.arms[hand]
        waypoints = [tuple(float(v) for v in q) for q in path]
        if not waypoints or any(len(q) != len(here) for q in waypoints):
            self._fault(f"{name} of {hand}: a path needs waypoints of {len(here)} joint values")
            return None
        if not all(math.isfinite(v) for q in waypoints for v in q):
            self._fault(f"{name} of {hand}: the path holds a non-finite number")
            return None
        held = self.state.gripped_by(hand)
        if held is not None and not self.state.grip(held).bound:
            self._fault(f"{name} of {hand}: it grips {held} without binding it; binding it now")
            self.state.grip(held).bound = True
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
            log = MotionLog(self._action, name)
            self.checker.path(hand, waypoints, log)
            self._record(log)
        return waypoints

    def _finish_motion(self, hand: str, waypoints: list[Configuration]) -> None:
        if self.record:
            for a, b in zip(waypoints, waypoints[1:]):
                steps = max(1, math.ceil(max(abs(x - y) for x, y in zip(a, b)) / SNAPSHOT_STEP))
                for k in range(1, steps + 1):
                    self.state.arms[hand] = lerp(a, b, k / steps)
                    self._snapshot()
        self.state.arms[hand] = waypoints[-1]

    def _check_here(self, hand: str, name: str) -> None:
        """Check the arm where it stands (after a finger motion or a grasp)."""
        if self.check_collisions:
            log = MotionLog(self._action, name)
            self.checker.here(hand, log)
            self._record(log)

    def _record(self, log: MotionLog) -> None:
        collision = log.collision()
        if collision is not None:
            self._collisions.append(collision)

    # -- goal -----------------------------------------------------------------

    def _goal_problem(self, atom: tuple[str, ...]) -> str | None:
        if len(atom) == 3 and atom[0] == "on":
            return self._on_problem(atom[1], atom[2])
        if len(atom) != 3 or atom[0] != "in":
            return f"({' '.join(atom)}): only (in object region) and (on object support) goals can be checked"
        _, obj, region_name = atom
        shown = f"(in {obj} {region_name})"
        if obj not in {spec.name for spec in self.scene.objects} or region_name not in {
                spec.name for spec in self.scene.regions}:
            return f"{shown}: the scene has no such object or region"
        pose = self.state.resting_pose(obj)
        if pose is None:
            return f"{shown}: {obj} is held by {self.state.holder(obj)}"
        region, spec = self.scene.region(region_name), self.scene.object(obj)
        if not region.contains_disc(pose.x, pose.y, spec.radius - 1e-4):
            return f"{shown}: {obj} stands at ({pose.x:.3f}, {pose.y:.3f}), its footprint is not inside the region"
        height = pose.z - region.z
        if not -1e-3 <= height <= REST_HEIGHT_TOLERANCE:
            return f"{shown}: {obj}'s base is {height * 1000:.0f} mm above the region's surface"
        return None

    def _on_problem(self, obj: str, support: str) -> str | None:
        """(on obj support): obj rests on a support region of `support` (benchmark scenes)."""
        shown = f"(on {obj} {support})"
        if obj not in {spec.name for spec in self.scene.objects} or not self.scene.supports_of(support):
            return f"{shown}: the scene has no such object or support"
        pose = self.state.resting_pose(obj)
        if pose is None:
            return f"{shown}: {obj} is held by {self.state.holder(obj)}"
        if not self.state.rests_on(pose, support):
            return f"{shown}: {obj} stands at ({pose.x:.3f}, {pose.y:.3f}, {pose.z:.3f}), not on {support}"
        return None

    # -- helpers --------------------------------------------------------------

    def _known_hand(self, hand: str) -> None:
        if hand not in self.state.arms:
            raise KeyError(f"no hand {hand!r}; the scene's hands are {sorted(self.state.arms)}")

    def _known_object(self, obj: str) -> None:
        if obj not in self.state.objects:
            raise KeyError(f"no object {obj!r} in the scene")

    def _fault(self, message: str) -> None:
        self._faults.append(f"{self._action}: {message}")

    def _snapshot(self) -> None:
        if self.record:
            self.snapshots.append(self.state.snapshot(self._action_number))

    def show(self, snapshot: Snapshot) -> None:
        """Put the PyBullet bodies where `snapshot` says (before a picture)."""
        fingers = dict(snapshot.fingers)
        for hand, base in snapshot.bases:
            self.world.set_base(hand, base)
        for hand, q in snapshot.arms:
            self.world.set_arm(hand, q, fingers[hand])
        for name, pose in snapshot.objects:
            self.world.set_object_pose(name, pose)


def _station_pose(station: StationSpec) -> tuple[float, float, float]:
    x, y = station.centre
    return (x, y, yaw_of_quaternion(station.arms[0].base.orientation))


def _base_frame(pose: Sequence[float]) -> Pose:
    return Pose.from_xyz_yaw(pose[0], pose[1], 0.0, pose[2])


def _base_gap(pose: Sequence[float], station: StationSpec) -> float:
    """How far a base pose is from where a station puts the base (metres, or radians)."""
    x, y, yaw = _station_pose(station)
    return max(math.hypot(pose[0] - x, pose[1] - y), abs(math.remainder(pose[2] - yaw, math.tau)))


def _distance_to_segment(p: Sequence[float], a: Sequence[float], b: Sequence[float]) -> float:
    ab = [y - x for x, y in zip(a, b)]
    length2 = sum(c * c for c in ab)
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, sum((pc - ac) * c for pc, ac, c in zip(p, a, ab)) / length2))
    return math.dist(p, [ac + t * c for ac, c in zip(a, ab)])
