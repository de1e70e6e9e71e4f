"""The geometric component of a planning state (the paper's gamma_s).

It holds what changes as actions are applied: where the robot's base stands,
each arm's joint configuration (relative to the base), and for each movable
object either where it rests or which hand holds it and how. It is an immutable, hashable value made of tuples, so
a search can keep thousands of states, share unchanged parts between them
and use them as dictionary keys. The object shapes stay in the `Scene`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Iterator

from attachments.robot.pose import Pose, UprightPose
from attachments.robot.scene import Scene

Configuration = tuple[float, ...]


@dataclass(frozen=True)
class HeldPlacement:
    """An object that follows a hand through a fixed grasp transform.

    `tcp_in_object` is the TCP frame in the object's frame at the moment of
    grasping; `finger_opening` is the finger joint value while holding it;
    `resting_yaw` is the object's heading when it was picked up, reused when
    a place does not sample a new heading; `grasp_yaw` is the grasp's turn about
    the object's vertical axis.
    """

    hand: str
    grasp_name: str
    tcp_in_object: Pose
    finger_opening: float
    resting_yaw: float
    grasp_yaw: float

    def object_pose(self, tcp: Pose) -> Pose:
        """Where the object is when the TCP is at `tcp`."""
        return tcp * self.tcp_in_object.inverse()


ObjectPlacement = UprightPose | HeldPlacement


@dataclass(frozen=True)
class GeometricState:
    """Arm configurations and object placements, each sorted by name.

    The planner hashes states for every memoised check, so the hash is computed once.
    """

    arms: tuple[tuple[str, Configuration], ...]
    objects: tuple[tuple[str, ObjectPlacement], ...]
    station: int = 0  # where the base stands (`Scene.stations`; always 0 for a base that never moves)
    _hash: int = field(init=False, compare=False, repr=False, default=0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash((self.arms, self.objects, self.station)))

    def __hash__(self) -> int:
        return self._hash

    def arm(self, hand: str) -> Configuration:
        for name, q in self.arms:
            if name == hand:
                return q
        raise KeyError(f"no arm {hand!r} in the geometric state")

    def placement(self, obj: str) -> ObjectPlacement:
        for name, placement in self.objects:
            if name == obj:
                return placement
        raise KeyError(f"no object {obj!r} in the geometric state")

    def held_object(self, hand: str) -> str | None:
        for name, placement in self.objects:
            if isinstance(placement, HeldPlacement) and placement.hand == hand:
                return name
        return None

    def resting_objects(self) -> Iterator[tuple[str, UprightPose]]:
        for name, placement in self.objects:
            if isinstance(placement, UprightPose):
                yield name, placement

    def with_arm(self, hand: str, q: Configuration) -> GeometricState:
        self.arm(hand)  # raises for an unknown hand
        arms = tuple((name, tuple(q) if name == hand else old) for name, old in self.arms)
        return replace(self, arms=arms)

    def with_object(self, obj: str, placement: ObjectPlacement) -> GeometricState:
        self.placement(obj)  # raises for an unknown object
        objects = tuple((name, placement if name == obj else old) for name, old in self.objects)
        return replace(self, objects=objects)


def initial_state(scene: Scene) -> GeometricState:
    """Arms at their home configurations, objects where the scene puts them."""
    arms = tuple(sorted((arm.hand, tuple(arm.home)) for arm in scene.robot.arms))
    objects = tuple(sorted(((obj.name, obj.initial_pose) for obj in scene.objects), key=lambda item: item[0]))
    return GeometricState(arms=arms, objects=objects)
