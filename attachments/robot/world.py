"""The kinematic world: one private PyBullet DIRECT client holding the two
arms, the static boxes and a body per movable object.

PyBullet is used here as a kinematics library (forward kinematics and the
damped-least-squares IK solver) and as an independent contact oracle for
tests; nothing is simulated dynamically. Every call passes the client id
explicitly, so several worlds can live in one process, and the bodies are a
scratch model: methods set the joints they need before they read anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from attachments.robot import quiet
from attachments.robot.panda_ik import AnalyticArmIk
from attachments.robot.pose import Pose, UprightPose, quaternion_angle
from attachments.robot.quiet import pybullet  # imported with its C-level build-time line silenced
from attachments.robot.scene import ARM_DOF, ArmSpec, BoxSpec, ObjectSpec, Scene

Configuration = tuple[float, ...]

# An IK answer counts only if forward kinematics puts the TCP this close.
IK_POSITION_TOLERANCE = 1e-3  # metres
IK_ORIENTATION_TOLERANCE = 1e-2  # radians
# Each restart feeds PyBullet's answer back as its start this many times:
# calculateInverseKinematics stops short of the target on far-away starts.
IK_REFINEMENTS = 5
IK_ITERATIONS_PER_CALL = 60
# Closed-form answers offered to a query's `accept` test at most, and how far (radians, on
# every joint) an answer must be from a rejected one to be offered: the answers come as
# branches swept finely, and neighbours of a configuration in collision mostly collide too.
IK_ANSWERS_CHECKED = 12
IK_REJECTED_RADIUS = 0.3


@dataclass(frozen=True)
class ArmModel:
    """Where one arm lives in the PyBullet client and its joint structure."""

    hand: str
    body: int
    arm_joints: tuple[int, ...]
    finger_joints: tuple[int, ...]
    tcp_link: int
    link_names: tuple[str, ...]  # index i is PyBullet link i (the base is not listed)
    lower: Configuration
    upper: Configuration
    home: Configuration
    base: Pose
    # Per link: its parent link (-1 = base) and the distance between the two
    # link-frame origins, which no revolute joint changes (measured with the
    # fingers fully open, their farthest).
    parent_links: tuple[int, ...] = ()
    origin_offsets: tuple[float, ...] = ()
    reach: ReachModel | None = None

    def chain_length(self, ancestor: int, link: int) -> float:
        """Summed origin offsets from link `ancestor` out to `link` (an upper
        bound on their distance); raises if `link` does not descend from it."""
        total = 0.0
        while link != ancestor:
            if link == -1:
                raise ValueError(f"link {ancestor} is not an ancestor")
            total += self.origin_offsets[link]
            link = self.parent_links[link]
        return total

    def descends_from(self, link: int, ancestor: int) -> bool:
        while link != -1:
            if link == ancestor:
                return True
            link = self.parent_links[link]
        return ancestor == -1


@dataclass(frozen=True)
class ReachModel:
    """A necessary condition for a TCP pose to be reachable at all.

    The shoulder point (origin of the second joint) is fixed for an arm
    whose second joint sits on the first joint's axis, as on the Panda; the
    wrist (origin of the last joint) is rigidly attached to the TCP; and the
    wrist can be no farther from the shoulder than ``wrist_reach`` (see
    `RobotWorld._elbow_reach`). IK accepts an answer within its tolerances, so
    the wrist of an accepted answer may be that much off the target's: the
    test allows for it. Poses failing this are rejected without IK.
    """

    shoulder: tuple[float, float, float]
    wrist_in_tcp: Pose
    wrist_reach: float

    def may_reach(self, tcp: Pose) -> bool:
        wrist = (tcp * self.wrist_in_tcp).position
        slack = IK_POSITION_TOLERANCE + IK_ORIENTATION_TOLERANCE * math.dist((0.0, 0.0, 0.0), self.wrist_in_tcp.position)
        return math.dist(self.shoulder, wrist) <= self.wrist_reach + slack + 1e-3


@dataclass
class IkCounter:
    """Mutable tally a caller may pass to `solve_ik` to count work done."""

    queries: int = 0
    restarts: int = 0
    solver_calls: int = 0


class RobotWorld:
    """Owns one PyBullet DIRECT client with the scene's arms and boxes.

    Planning needs PyBullet only for kinematics (collisions are FCL's), so by default the
    arms are loaded without their visual and collision meshes: a quarter of a second per
    arm saved at start-up, and the same kinematics.  ``contact_shapes=True`` loads them, for
    tests that compare FCL with PyBullet's own contact queries.
    """

    def __init__(self, scene: Scene, contact_shapes: bool = False, analytic_ik: bool = True) -> None:
        self.scene = scene
        self.contact_shapes = contact_shapes
        self.client = pybullet.connect(pybullet.DIRECT)
        self.arms: dict[str, ArmModel] = {}
        # Per hand, the closed-form solver if the arm is a Panda (`panda_ik`), else None:
        # `solve_ik` then restarts PyBullet's numeric solver.
        self.analytic_ik: dict[str, AnalyticArmIk | None] = {}
        for arm_spec in scene.robot.arms:
            arm = self._load_arm(arm_spec)
            self.arms[arm.hand] = arm  # the measurements below move it by name
            arm = replace(arm, **self._measure_links(arm))
            self.arms[arm.hand] = replace(arm, reach=self._reach_model(arm))
            self.analytic_ik[arm.hand] = self._analytic_ik(arm) if analytic_ik else None
        self.box_bodies: dict[str, int] = {box.name: self._load_box(box) for box in scene.static_boxes}
        self.object_bodies: dict[str, int] = {}
        for obj in scene.objects:
            self.object_bodies[obj.name] = self._load_object(obj)
            self.set_object_pose(obj.name, obj.initial_pose.to_pose())

    # -- lifetime -------------------------------------------------------------

    def close(self) -> None:
        if self.client >= 0 and pybullet.isConnected(physicsClientId=self.client):
            pybullet.disconnect(physicsClientId=self.client)
        self.client = -1

    def __enter__(self) -> RobotWorld:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # -- loading --------------------------------------------------------------

    def _load_arm(self, spec: ArmSpec) -> ArmModel:
        c = self.client
        body = quiet.load_urdf(  # silent; a failure is a SceneError naming the scene and the URDF
            self.scene.path,
            self.scene.robot.urdf_path,
            basePosition=spec.base.position,
            baseOrientation=spec.base.orientation,
            useFixedBase=True,
            flags=0 if self.contact_shapes else pybullet.URDF_IGNORE_VISUAL_SHAPES | pybullet.URDF_IGNORE_COLLISION_SHAPES,
            physicsClientId=c,
        )
        arm_joints: list[int] = []
        finger_joints: list[int] = []
        link_names: list[str] = []
        lower: list[float] = []
        upper: list[float] = []
        tcp_link = -1
        for j in range(pybullet.getNumJoints(body, physicsClientId=c)):
            info = pybullet.getJointInfo(body, j, physicsClientId=c)
            joint_type, link_name = info[2], info[12].decode()
            link_names.append(link_name)
            if link_name == self.scene.robot.tcp_link:
                tcp_link = j
            if joint_type == pybullet.JOINT_REVOLUTE and len(arm_joints) < ARM_DOF:
                arm_joints.append(j)
                lower.append(float(info[8]))
                upper.append(float(info[9]))
            elif joint_type == pybullet.JOINT_PRISMATIC:
                finger_joints.append(j)
        if len(arm_joints) != ARM_DOF or tcp_link < 0:
            raise ValueError(
                f"{self.scene.path}: robot: URDF {self.scene.robot.urdf_path.name} needs {ARM_DOF} revolute "
                f"joints and a link {self.scene.robot.tcp_link!r}"
            )
        return ArmModel(
            hand=spec.hand,
            body=body,
            arm_joints=tuple(arm_joints),
            finger_joints=tuple(finger_joints),
            tcp_link=tcp_link,
            link_names=tuple(link_names),
            lower=tuple(lower),
            upper=tuple(upper),
            home=spec.home,
            base=spec.base,
        )

    def _load_box(self, box: BoxSpec) -> int:
        c = self.client
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=box.half_extents, physicsClientId=c)
        return pybullet.createMultiBody(0.0, shape, basePosition=box.center, physicsClientId=c)

    def _load_object(self, obj: ObjectSpec) -> int:
        c = self.client
        shape = pybullet.createCollisionShape(
            pybullet.GEOM_CYLINDER, radius=obj.radius, height=obj.height, physicsClientId=c
        )
        return pybullet.createMultiBody(0.0, shape, physicsClientId=c)

    def _measure_links(self, arm: ArmModel) -> dict[str, tuple]:
        c = self.client
        parents = tuple(
            int(pybullet.getJointInfo(arm.body, index, physicsClientId=c)[16]) for index in range(len(arm.link_names))
        )
        frames = self.link_frames(arm.hand, arm.home, self.finger_open)
        offsets = tuple(
            math.dist(arm.base.position if parent == -1 else frames[parent].position, frames[index].position)
            for index, parent in enumerate(parents)
        )
        return {"parent_links": parents, "origin_offsets": offsets}

    def _reach_model(self, arm: ArmModel) -> ReachModel | None:
        c = self.client
        shoulder_link = arm.arm_joints[1]
        wrist_link = arm.arm_joints[-1]
        samples = [arm.home, tuple(0.5 * (lo + hi) for lo, hi in zip(arm.lower, arm.upper))]
        shoulders = []
        for q in samples:
            self.set_arm(arm.hand, q)
            state = pybullet.getLinkState(arm.body, shoulder_link, computeForwardKinematics=True, physicsClientId=c)
            shoulders.append(tuple(state[4]))
        if math.dist(shoulders[0], shoulders[1]) > 1e-6:
            return None  # not a Panda-like shoulder: skip the shortcut
        wrist_reach = min(arm.chain_length(shoulder_link, wrist_link), self._elbow_reach(arm))
        self.set_arm(arm.hand, arm.home)
        wrist_state = pybullet.getLinkState(arm.body, wrist_link, computeForwardKinematics=True, physicsClientId=c)
        tcp_state = pybullet.getLinkState(arm.body, arm.tcp_link, computeForwardKinematics=True, physicsClientId=c)
        wrist = Pose(tuple(wrist_state[4]), tuple(wrist_state[5]))
        tcp = Pose(tuple(tcp_state[4]), tuple(tcp_state[5]))
        return ReachModel(shoulders[0], tcp.inverse() * wrist, wrist_reach)

    def _analytic_ik(self, arm: ArmModel) -> AnalyticArmIk | None:
        """The closed-form solver if this arm has a Panda's kinematics (checked on random
        configurations from a fixed generator, so every run builds the same)."""
        rng = np.random.default_rng(0)
        solver = AnalyticArmIk.for_arm(arm.base, arm.lower, arm.upper, lambda q: self.tcp_pose(arm.hand, q), rng)
        self.set_arm(arm.hand, arm.home)
        return solver

    def _elbow_reach(self, arm: ArmModel) -> float:
        """The farthest the wrist can be from the shoulder, given the elbow's joint limits.

        On a Panda-like arm the distance from the shoulder (second joint) to the origin of
        the last joint but one depends on the elbow (fourth joint) alone -- the joints
        before it turn about axes through the shoulder, those after it about axes through
        that origin -- and the wrist is a fixed distance farther.  So a sweep of the elbow
        over its limits bounds the reach; between two sweep points the distance cannot
        grow by more than half a step times the forearm's length.  The elbow never quite
        straightens, so this is ~7 cm tighter than the summed link lengths, which reject
        far fewer poses that IK then fails on.  Where the structure is not so (checked on
        random configurations), the summed lengths stand (infinity here).
        """
        c = self.client
        shoulder_link, elbow, before_wrist, wrist_link = (arm.arm_joints[1], arm.arm_joints[3], arm.arm_joints[-2],
                                                         arm.arm_joints[-1])

        def origins(q: Configuration) -> tuple[tuple[float, ...], ...]:
            self.set_arm(arm.hand, q)
            states = pybullet.getLinkStates(arm.body, [shoulder_link, elbow, before_wrist, wrist_link],
                                            computeForwardKinematics=True, physicsClientId=c)
            return tuple(tuple(state[4]) for state in states)

        rng = np.random.default_rng(0)
        lower, upper = np.array(arm.lower), np.array(arm.upper)
        reference = origins(arm.home)
        span, link = math.dist(reference[0], reference[2]), math.dist(reference[2], reference[3])
        forearm = math.dist(reference[1], reference[2])
        for _ in range(8):  # other joints anywhere, elbow as at home: the same two distances
            q = rng.uniform(lower, upper)
            q[3] = arm.home[3]
            moved = origins(tuple(float(v) for v in q))
            if abs(math.dist(moved[0], moved[2]) - span) > 1e-6 or abs(math.dist(moved[2], moved[3]) - link) > 1e-6:
                self.set_arm(arm.hand, arm.home)
                return math.inf
        steps = 400
        q = list(arm.home)
        farthest = 0.0
        for value in np.linspace(arm.lower[3], arm.upper[3], steps + 1):
            q[3] = float(value)
            found = origins(tuple(q))
            farthest = max(farthest, math.dist(found[0], found[2]))
        self.set_arm(arm.hand, arm.home)
        step = (arm.upper[3] - arm.lower[3]) / steps
        return farthest + forearm * step / 2.0 + link

    def may_reach(self, hand: str, tcp: Pose) -> bool:
        """False only if no configuration can put the TCP at `tcp`."""
        reach = self.arms[hand].reach
        return reach is None or reach.may_reach(tcp)

    # -- joint structure ------------------------------------------------------

    @property
    def hands(self) -> tuple[str, ...]:
        return tuple(self.arms)

    def other_hand(self, hand: str) -> str:
        others = [h for h in self.arms if h != hand]
        if len(others) != 1:
            raise ValueError(f"the scene has no unique other hand than {hand!r}")
        return others[0]

    def joint_limits(self, hand: str) -> tuple[Configuration, Configuration]:
        arm = self.arms[hand]
        return arm.lower, arm.upper

    def home(self, hand: str) -> Configuration:
        return self.arms[hand].home

    def within_limits(self, hand: str, q: Configuration) -> bool:
        arm = self.arms[hand]
        return all(lo <= v <= hi for lo, v, hi in zip(arm.lower, q, arm.upper))

    @property
    def finger_open(self) -> float:
        return self.scene.robot.finger_open

    # -- setting the scratch model --------------------------------------------

    def set_arm(self, hand: str, q: Configuration, finger_opening: float | None = None) -> None:
        """Put an arm (and optionally its fingers) at a configuration."""
        arm = self.arms[hand]
        joints = list(arm.arm_joints)
        values = [[value] for value in q]
        if finger_opening is not None:
            joints.extend(arm.finger_joints)
            values.extend([finger_opening] for _ in arm.finger_joints)
        # One call for all joints: per-joint resets cost 5x more, and this
        # runs for every collision check.
        pybullet.resetJointStatesMultiDof(arm.body, joints, values, physicsClientId=self.client)

    def set_fingers(self, hand: str, opening: float) -> None:
        """Finger joint value per finger (0 = closed, finger_open = open)."""
        arm = self.arms[hand]
        for joint in arm.finger_joints:
            pybullet.resetJointState(arm.body, joint, opening, physicsClientId=self.client)

    def set_object_pose(self, name: str, pose: Pose) -> None:
        """Move an object's PyBullet body; `pose` is its base-centre frame."""
        obj = self.scene.object(name)
        centre = pose * Pose((0.0, 0.0, obj.height / 2.0))
        body = self.object_bodies.get(name)
        if body is not None:
            pybullet.resetBasePositionAndOrientation(body, centre.position, centre.orientation, physicsClientId=self.client)

    def set_object_upright(self, name: str, pose: UprightPose) -> None:
        self.set_object_pose(name, pose.to_pose())

    # -- kinematics -----------------------------------------------------------

    def tcp_pose(self, hand: str, q: Configuration) -> Pose:
        """Forward kinematics: the TCP frame for arm configuration q."""
        self.set_arm(hand, q)
        return self._current_tcp(hand)

    def _current_tcp(self, hand: str) -> Pose:
        arm = self.arms[hand]
        state = pybullet.getLinkState(arm.body, arm.tcp_link, computeForwardKinematics=True, physicsClientId=self.client)
        return Pose(tuple(state[4]), tuple(state[5]))

    def link_frames(self, hand: str, q: Configuration, finger_opening: float) -> list[Pose]:
        """URDF link frames (index = PyBullet link index) at configuration q."""
        arm = self.arms[hand]
        self.set_arm(hand, q, finger_opening)
        states = pybullet.getLinkStates(
            arm.body, list(range(len(arm.link_names))), computeForwardKinematics=True, physicsClientId=self.client
        )
        return [Pose(tuple(s[4]), tuple(s[5])) for s in states]

    def random_configuration(self, hand: str, rng: np.random.Generator) -> Configuration:
        arm = self.arms[hand]
        return tuple(float(v) for v in rng.uniform(arm.lower, arm.upper))

    def solve_ik(
        self,
        hand: str,
        target: Pose,
        seed: Configuration,
        restarts: int,
        rng: np.random.Generator | None = None,
        accept: Callable[[Configuration], bool] | None = None,
        counter: IkCounter | None = None,
    ) -> Configuration | None:
        """An arm configuration whose TCP is at `target`, or None.

        A Panda arm first tries PyBullet's solver from `seed` (the answer on the seed's
        branch), then the closed-form answers (`panda_ik`), nearest to `seed` first.
        Those that `accept` (typically "collision-free") rejects rule out their
        neighbours within IK_REJECTED_RADIUS, and at most IK_ANSWERS_CHECKED are offered
        to it. Only if the closed form has no answer at all (it misses some nearly
        straight elbows) do the numeric restarts below run.

        The numeric search (another arm, or the fallback): the first attempt starts from
        `seed` (so answers stay close to where the arm is); the others start from random
        configurations, `restarts` attempts in all. Each answer is verified by forward
        kinematics within IK_POSITION_TOLERANCE / IK_ORIENTATION_TOLERANCE and must lie
        within the joint limits; if `accept` is given it must also pass. `rng` drives the
        restarts and is needed when restarts > 2.
        """
        if counter is not None:
            counter.queries += 1
        analytic = self.analytic_ik.get(hand)
        if analytic is not None:
            # The seed's own branch first, by the numeric solver: a pose 10 cm above a grasp
            # is reached there by a small move, while the closed form's answer nearest to
            # the seed, with the last joint swept in steps, can be a swivel of the arm away.
            if counter is not None:
                counter.restarts += 1
            q = self._solve_from(hand, target, tuple(seed), counter)
            if q is not None and (accept is None or accept(q)):
                return q
            answers = analytic.solutions(target, seed)
            if len(answers):
                rejected = [] if q is None else [np.array(q)]
                return self._first_accepted(hand, target, answers, accept, counter, rejected)
            first_attempt = 1  # the seed was tried
        else:
            first_attempt = 0
        for attempt in range(first_attempt, max(1, restarts)):
            start = self._restart_configuration(hand, seed, attempt, rng)
            if counter is not None:
                counter.restarts += 1
            q = self._solve_from(hand, target, start, counter)
            if q is not None and (accept is None or accept(q)):
                return q
        return None

    def solve_ik_near(self, hand: str, target: Pose, seed: Configuration,
                      counter: IkCounter | None = None) -> Configuration | None:
        """The configuration PyBullet's solver reaches from `seed`, if its TCP is at
        `target`: the answer on the seed's own branch, for the steps of a straight line,
        where a jump to another branch would break the line."""
        if counter is not None:
            counter.queries += 1
            counter.restarts += 1
        return self._solve_from(hand, target, tuple(seed), counter)

    def _first_accepted(self, hand: str, target: Pose, answers: np.ndarray,
                        accept: Callable[[Configuration], bool] | None,
                        counter: IkCounter | None, rejected: list[np.ndarray]) -> Configuration | None:
        for answer in answers:
            if len(rejected) >= IK_ANSWERS_CHECKED:
                return None
            if any(np.abs(answer - r).max() < IK_REJECTED_RADIUS for r in rejected):
                continue
            if counter is not None:
                counter.restarts += 1
            # The closed form is off by up to ~1e-3 rad with the gripper pointing down (near
            # a singularity of the solver): PyBullet's solver, started at the answer, refines
            # it on the same branch, and forward kinematics verifies it.
            q = self._solve_from(hand, target, tuple(float(v) for v in answer), counter)
            if q is None:
                rejected.append(answer)
                continue
            if accept is None or accept(q):
                return q
            rejected.append(answer)
        return None

    def _restart_configuration(
        self, hand: str, seed: Configuration, attempt: int, rng: np.random.Generator | None
    ) -> Configuration:
        """Where IK attempt number `attempt` starts.

        First the seed, then the home configuration, then ever wider random
        perturbations of the seed, then anywhere within the limits. Starting
        near familiar postures keeps answers in the arm's usual IK branch;
        uniformly random starts find far-fetched branches (the arm wrapped
        around itself) that motion planning then struggles to reach.
        """
        arm = self.arms[hand]
        if attempt == 0:
            return tuple(seed)
        if attempt == 1:
            return arm.home
        if rng is None:
            raise ValueError("solve_ik needs an rng for more than two restarts")
        if attempt <= 4:
            noise = rng.normal(0.0, 0.35 * (attempt - 1), ARM_DOF)
            return tuple(float(v) for v in np.clip(np.array(seed) + noise, arm.lower, arm.upper))
        return self.random_configuration(hand, rng)

    def _solve_from(
        self, hand: str, target: Pose, start: Configuration, counter: IkCounter | None
    ) -> Configuration | None:
        arm = self.arms[hand]
        c = self.client
        q = start
        for _ in range(IK_REFINEMENTS):
            self.set_arm(hand, q)
            if counter is not None:
                counter.solver_calls += 1
            solution = pybullet.calculateInverseKinematics(
                arm.body,
                arm.tcp_link,
                target.position,
                target.orientation,
                maxNumIterations=IK_ITERATIONS_PER_CALL,
                residualThreshold=1e-6,
                physicsClientId=c,
            )
            # Wrapped or clipped into the limits; a clipped answer may miss
            # the target and is then just the next refinement's start.
            q = self._into_limits(hand, tuple(float(v) for v in solution[:ARM_DOF]))
            reached = self.tcp_pose(hand, q)
            if (
                math.dist(reached.position, target.position) <= IK_POSITION_TOLERANCE
                and quaternion_angle(reached.orientation, target.orientation) <= IK_ORIENTATION_TOLERANCE
            ):
                return q
        return None

    def _into_limits(self, hand: str, q: Configuration) -> Configuration:
        """Wrap revolute joints by 2*pi into range, else clip to the limits
        (PyBullet's DLS solver ignores limits)."""
        arm = self.arms[hand]
        out = []
        for lo, v, hi in zip(arm.lower, q, arm.upper):
            for candidate in (v, v - 2 * math.pi, v + 2 * math.pi):
                if lo <= candidate <= hi:
                    v = candidate
                    break
            else:
                v = min(max(v, lo), hi)
            out.append(v)
        return tuple(out)
