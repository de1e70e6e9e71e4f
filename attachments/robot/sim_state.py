"""The simulated robot's own record of the world: where the arms, fingers and objects are.

Nothing the planner computed is trusted: the record starts from the scene file, changes
only through the robot's commands (`sim_robot.py`), and an object moves only while a hand
has gripped and bound it. `place_all` puts the PyBullet bodies of the replay's world
(`sim_world.py`) where the record says, before the contact judge looks at them.
"""

from __future__ import annotations

from dataclasses import dataclass

from attachments.robot.pose import Pose, UprightPose
from attachments.robot.scene import Scene, SupportSpec
from attachments.robot.sim_contacts import Holding
from attachments.robot.sim_report import Snapshot
from attachments.robot.sim_world import Configuration, SimWorld

# A released object counts as resting if its base is this close above a surface (the
# planner puts objects 2 mm above; 1 mm below is allowed for round-off).
REST_HEIGHT_TOLERANCE = 0.01  # metres
# How far off a support point (or outside a support region) a released object may stand:
# the arm's joint values put it there, within IK's tolerance.
REST_ACROSS_TOLERANCE = 0.005  # metres


@dataclass
class Grip:
    """An object between a hand's closed fingers; it follows the hand once bound."""

    hand: str
    tcp_in_object: Pose
    opening: float
    bound: bool = False


class RobotRecord:
    """Arms, fingers and objects as the simulated robot knows them."""

    def __init__(self, scene: Scene, world: SimWorld) -> None:
        self.scene = scene
        self.world = world
        self.arms: dict[str, Configuration] = {arm.hand: tuple(arm.home) for arm in scene.robot.arms}
        self.fingers: dict[str, float] = {hand: scene.robot.finger_open for hand in self.arms}
        self.objects: dict[str, UprightPose | Grip] = {obj.name: obj.initial_pose for obj in scene.objects}
        self.bases: dict[str, Pose] = {arm.hand: arm.base for arm in scene.robot.arms}
        self.station = 0  # where the base stands (`Scene.stations`)

    def tcp(self, hand: str) -> Pose:
        return self.world.tcp_pose(hand, self.arms[hand])

    def object_pose(self, obj: str) -> Pose:
        """The object's base-centre frame now (resting or carried)."""
        placement = self.objects[obj]
        if isinstance(placement, UprightPose):
            return placement.to_pose()
        return self.tcp(placement.hand) * placement.tcp_in_object.inverse()

    def resting_pose(self, obj: str) -> UprightPose | None:
        placement = self.objects[obj]
        return placement if isinstance(placement, UprightPose) else None

    def holder(self, obj: str) -> str | None:
        placement = self.objects[obj]
        return placement.hand if isinstance(placement, Grip) else None

    def gripped_by(self, hand: str) -> str | None:
        return next((name for name, placement in self.objects.items()
                     if isinstance(placement, Grip) and placement.hand == hand), None)

    def grip(self, obj: str) -> Grip | None:
        placement = self.objects.get(obj)
        return placement if isinstance(placement, Grip) else None

    def support_under(self, pose: UprightPose) -> str | None:
        """The table or obstacle whose top the base of an object at `pose` rests on, or
        the body (a static mesh, a resting object) on whose support region it rests."""
        for box in self.scene.static_boxes:
            (cx, cy, _), (hx, hy, _) = box.center, box.half_extents
            height = pose.z - box.top_z
            if abs(pose.x - cx) <= hx and abs(pose.y - cy) <= hy and -1e-3 <= height <= REST_HEIGHT_TOLERANCE:
                return box.name
        return next((support.owner for support in self.scene.supports if self._on(pose, support)), None)

    def rests_on(self, pose: UprightPose, owner: str) -> bool:
        """Whether an object at `pose` rests on a support region of `owner`."""
        return any(self._on(pose, support) for support in self.scene.supports_of(owner))

    def _on(self, pose: UprightPose, support: SupportSpec) -> bool:
        owner = self._support_pose(support.owner)
        return (owner is not None and not (support.owner in self.objects and owner == pose.to_pose())
                and support.holds(owner.inverse().transform_point((pose.x, pose.y, pose.z)), REST_HEIGHT_TOLERANCE,
                                  REST_ACROSS_TOLERANCE))

    def _support_pose(self, owner: str) -> Pose | None:
        if owner in self.objects:
            resting = self.resting_pose(owner)
            return resting.to_pose() if resting is not None else None
        return self.scene.fixed_mesh(owner).pose

    def holding(self) -> Holding:
        """Who grips what, and what each resting object stands on (the judge's rules 3 and 4)."""
        grips, supports = [], []
        for name, placement in sorted(self.objects.items()):
            if isinstance(placement, Grip):
                grips.append((name, placement.hand))
            else:
                support = self.support_under(placement)
                if support is not None:
                    supports.append((name, support))
        return Holding(tuple(grips), tuple(supports))

    def place_all(self) -> None:
        """Put every PyBullet body where the record says."""
        for hand, base in self.bases.items():
            self.world.set_base(hand, base)
        for hand, q in self.arms.items():
            self.world.set_arm(hand, q, self.fingers[hand])
        for name in self.objects:
            self.world.set_object_pose(name, self.object_pose(name))

    def place_arm(self, hand: str, q: Configuration) -> None:
        """Arm `hand` at q (its fingers as recorded) and the object it holds with it."""
        self.world.set_arm(hand, q, self.fingers[hand])
        held = self.gripped_by(hand)
        if held is not None:
            grip = self.grip(held)
            tcp = self.world.tcp_pose(hand, q)
            self.world.set_object_pose(held, tcp * grip.tcp_in_object.inverse())

    def snapshot(self, action: int) -> Snapshot:
        objects = tuple((name, self.object_pose(name)) for name in sorted(self.objects))
        return Snapshot(action, tuple(sorted(self.arms.items())), tuple(sorted(self.fingers.items())), objects,
                        tuple(sorted(self.bases.items())) if self.scene.stations else ())
