"""What the new values of the RA-L actions' effects are computed from (`AttachmentPackage.reads`).

A pick-up, a put-on and a disc's move choose their arm by the sample, so they cannot
declare which entities they set, and the planner sees it by comparing the entities.  Each
changed entity then read "anything", so a failure that blamed a carried stick had every
earlier action as a suspect (on the RA-L problem 4, the put of a stick that one pick
before had taken from its pad: all nine earlier actions).  What each new value reads:

* the object picked: held by the hand and at the grasp its sample chose, among the empty
  hands, from where it rested: it reads itself and the objects held before (which hands
  are empty);
* the object put or moved: at the spot its sample chose on the support's region: it reads
  the support, if that is a movable object;
* an arm sent home (after a put, or before a drive): nothing; an arm anywhere else: its
  configuration comes from IK seeded where it was and from collision tests with
  everything, so anything;
* the base: at the station that serves where the object was or goes, so what the object
  reads.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from attachments.robot.robot_state import BASE_ENTITY, RobotState
from attachments.robot.state import HeldPlacement

Reads = Mapping[str, tuple[str, ...] | None]


def picked_up_reads(before: RobotState, after: RobotState, obj: str, changed: Iterable[str]) -> Reads:
    held = tuple(name for name, placement in before.geometry.objects
                 if isinstance(placement, HeldPlacement) and name != obj)
    return _reads(before, after, obj, (obj, *held), changed)


def put_on_reads(before: RobotState, after: RobotState, obj: str, support: str, changed: Iterable[str]) -> Reads:
    movable = {spec.name for spec in before.cell.scene.objects}
    return _reads(before, after, obj, (support,) if support in movable else (), changed)


def _reads(before: RobotState, after: RobotState, obj: str, obj_reads: tuple[str, ...],
           changed: Iterable[str]) -> Reads:
    world = after.here.world
    hands = set(before.cell.scene.robot.hands)
    found: dict[str, tuple[str, ...] | None] = {}
    for name in changed:
        if name == obj or name == BASE_ENTITY:
            found[name] = obj_reads
        elif name in hands:
            found[name] = () if after.geometry.arm(name) == world.home(name) else None
    return found
