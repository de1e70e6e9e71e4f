"""The replayer's contact judge: PyBullet's own contact queries and this module's rules.

The judge does not ask the planner's collision model (python-fcl on convex hulls, with
its own exclusions); it asks PyBullet, in the replay's own client (`sim_world.py`),
``getClosestPoints`` between the shapes PyBullet built from the URDF's collision meshes,
the tables and obstacles (boxes) and the movable objects (cylinders; for benchmark scenes
static meshes and V-HACD compounds). Two shapes collide when they truly interpenetrate by
more than PENETRATION_TOLERANCE (1 mm): touching and the sub-millimetre overlaps of
numerical contact do not count, deeper overlaps always do, except for the allowed
contacts below.

True depth: PyBullet reports the distance between shapes padded by Bullet's collision
margin, 1 mm out of every convex mesh (each Panda link, each V-HACD part) and of a concave
triangle mesh, none for boxes and cylinders: two arm links that truly clear each other by
0.6 mm are reported 1.4 mm deep in each other. Taken as it stands, that would make the
judge call pairs up to 1-2 mm apart collisions, by the kinds of shape involved rather than
by their geometry. So every reported distance is corrected by the margins of the two
shapes involved, as the world measured them when it was built (`SimWorld.margin`, see
`sim_world`), and the tolerance applies to the true depth. The allowed contacts:

1. Links of one arm that are adjacent in its kinematic tree (parent and child, looking
   through links without a collision shape, such as the Panda's link8): they meet at their
   joint by construction.
2. The fingers of one hand (the links the prismatic joints move) with each other: they
   close onto each other.
3. The hand holding an object - the TCP's parent link (the palm) and every link on it
   (the fingers) - with that object: a grasp is a contact.
4. An object resting on a table or obstacle with that support (the box under its base),
   or on another object's support region with that object (a Hanoi disc on a disc).
5. Tables and obstacles with each other: they are the fixed scene (a tray's rims stand on
   its plate), nothing in a plan moves them.

Everything else is checked: every arm link against every other arm's links, every box
and every object; an arm against itself (all non-adjacent link pairs); every object,
held or resting, against every arm, box and other object.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from attachments.robot.quiet import pybullet
from attachments.robot.sim_world import BASE, SimArm, SimWorld

PENETRATION_TOLERANCE = 0.001  # metres: deeper interpenetration is a collision


@dataclass(frozen=True)
class Contact:
    """Two named bodies (``hand/link`` for arm links) interpenetrating by `depth` metres."""

    a: str
    b: str
    depth: float


@dataclass(frozen=True)
class Holding:
    """Who holds what and what rests on what, for rules 3 and 4."""

    grips: tuple[tuple[str, str], ...] = ()  # (object, hand)
    supports: tuple[tuple[str, str], ...] = ()  # (object, box)


class ContactJudge:
    """Collision queries on a `SimWorld` whose bodies are already where they should be."""

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self._self_pairs = {hand: self._checked_self_pairs(arm) for hand, arm in world.arms.items()}
        self._gripper_links = {hand: frozenset(link for link in arm.shaped if link != BASE
                                               and arm.descends_from(link, arm.parents[arm.tcp_link]))
                               for hand, arm in world.arms.items()}

    @staticmethod
    def _checked_self_pairs(arm: SimArm) -> tuple[tuple[int, int], ...]:
        """Rules 1 and 2: the link pairs of one arm that may not touch."""
        shaped = set(arm.shaped)

        def shaped_parent(link: int) -> int:
            parent = arm.parents[link] if link != BASE else None
            while parent is not None and parent != BASE and parent not in shaped:
                parent = arm.parents[parent]
            return parent if parent is not None else -2

        fingers = set(arm.finger_joints)
        pairs = []
        links = sorted(shaped)
        for i, a in enumerate(links):
            for b in links[i + 1:]:
                adjacent = shaped_parent(a) == b or shaped_parent(b) == a
                if not adjacent and not (a in fingers and b in fingers):
                    pairs.append((a, b))
        return tuple(pairs)

    # -- the queries ------------------------------------------------------------

    def moving(self, hand: str, held: str | None, holding: Holding) -> list[Contact]:
        """Collisions of arm `hand` (and the object it holds, if any) with everything, the
        arm with itself; what is not moving is assumed already checked."""
        found = self._arm_against_world(hand, holding, skip_arm=None)
        found += self._arm_against_itself(hand)
        if held is not None:
            found += self._object_against_world(held, holding, skip_arms={hand})  # its arm: just checked
        return found

    def objects(self, names: Iterable[str], holding: Holding, skip_arms: Iterable[str] = ()) -> list[Contact]:
        """Collisions of the given objects with everything but the arms `skip_arms`."""
        found: list[Contact] = []
        for name in names:
            found += self._object_against_world(name, holding, skip_arms=set(skip_arms))
        return found

    def everything(self, holding: Holding) -> list[Contact]:
        """Every pair in the world (the start of a replay)."""
        found: list[Contact] = []
        hands = list(self.world.arms)
        for index, hand in enumerate(hands):
            found += self._arm_against_itself(hand)
            found += self._arm_against_world(hand, holding, skip_arm=set(hands[:index]))
        names = sorted(self.world.object_bodies)
        for index, name in enumerate(names):
            found += self._object_against_world(name, holding, skip_arms=set(hands), skip_objects=set(names[:index]))
        return found

    # -- pieces ---------------------------------------------------------------

    def _arm_against_world(self, hand: str, holding: Holding, skip_arm: set[str] | None) -> list[Contact]:
        arm = self.world.arms[hand]
        grips = dict(holding.grips)
        found = []
        for other_hand, other in self.world.arms.items():
            if other_hand == hand or (skip_arm is not None and other_hand in skip_arm):
                continue
            for point, depth in self._points(arm.body, other.body):
                found.append(Contact(arm.name(point[3]), other.name(point[4]), depth))
        for name, body in self.world.box_bodies.items():
            for point, depth in self._points(arm.body, body):
                found.append(Contact(arm.name(point[3]), name, depth))
        for name, body in self.world.object_bodies.items():
            allowed = self._gripper_links[hand] if grips.get(name) == hand else frozenset()
            for point, depth in self._points(arm.body, body):
                if point[3] not in allowed:
                    found.append(Contact(arm.name(point[3]), name, depth))
        return _deepest_per_pair(found)

    def _arm_against_itself(self, hand: str) -> list[Contact]:
        arm = self.world.arms[hand]
        found = []
        for a, b in self._self_pairs[hand]:
            for _, depth in self._points(arm.body, arm.body, a, b):
                found.append(Contact(arm.name(a), arm.name(b), depth))
        return _deepest_per_pair(found)

    def _object_against_world(self, name: str, holding: Holding, skip_arms: set[str],
                              skip_objects: set[str] | None = None) -> list[Contact]:
        body = self.world.object_bodies[name]
        holder = dict(holding.grips).get(name)
        support = dict(holding.supports).get(name)
        found = []
        for hand, arm in self.world.arms.items():
            if hand in skip_arms:
                continue
            allowed = self._gripper_links[hand] if hand == holder else frozenset()
            for point, depth in self._points(body, arm.body):
                if point[4] not in allowed:
                    found.append(Contact(name, arm.name(point[4]), depth))
        for box, box_body in self.world.box_bodies.items():
            if box != support:
                found += [Contact(name, box, depth) for _, depth in self._points(body, box_body)]
        supports = dict(holding.supports)
        for other, other_body in self.world.object_bodies.items():
            resting_pair = support == other or supports.get(other) == name  # rule 4, one on the other
            if other != name and other not in (skip_objects or ()) and not resting_pair:
                found += [Contact(name, other, depth) for _, depth in self._points(body, other_body)]
        return _deepest_per_pair(found)

    def _points(self, body_a: int, body_b: int, link_a: int | None = None,
                link_b: int | None = None) -> list[tuple[tuple, float]]:
        """PyBullet's closest points of two bodies (of two links, if given) that truly
        interpenetrate beyond the tolerance, each with its true depth (module docstring)."""
        world = self.world
        links = {} if link_a is None else {"linkIndexA": link_a, "linkIndexB": link_b}
        points = pybullet.getClosestPoints(body_a, body_b, world.query_distance, physicsClientId=world.client,
                                           **links)
        found = []
        for point in points:
            depth = -(point[8] + world.margin(body_a, point[3], body_b, point[4]))
            if depth > PENETRATION_TOLERANCE:
                found.append((point, depth))
        return found


def _deepest_per_pair(contacts: list[Contact]) -> list[Contact]:
    deepest: dict[tuple[str, str], Contact] = {}
    for contact in contacts:
        key = (contact.a, contact.b)
        if key not in deepest or contact.depth > deepest[key].depth:
            deepest[key] = contact
    return list(deepest.values())
