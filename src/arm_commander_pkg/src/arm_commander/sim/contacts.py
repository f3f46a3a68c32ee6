"""Contact detection for the protective stop.

Counted: contact of a moving robot link with any other body of the world (the cell's objects:
table, fixture, floor, ...), and contact between two robot links that are not adjacent.

Adjacency is judged on *rigid groups*: links joined by fixed joints move as one (wrist_3_link,
tool0 and the camera housing; world, pedestal and base_link). Two links are adjacent when they
are in the same group or in groups joined by one movable joint; those pairs overlap at their
joints by design and are filtered out of Bullet's collision pairs altogether. The group fixed
to the world cannot move, so its contacts with the cell (the pedestal standing on the floor)
are not collisions either.

Plug-ins may exempt contacts of a robot link with another body (``contact_allowed`` hooks, see
`arm_commander.sim.plugins`): a suction cup pressing on the object it picks or holds.

After a reset the arm may still touch what it hit. `tolerate_current()` records those pairs
with their depth; they are ignored while they get no deeper (plus a margin), so the arm can
back out, and forgotten once they separate.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Callable, Dict, FrozenSet, Iterable, List, Sequence, Set, Tuple

from arm_commander.sim.world import SimWorld

Pair = Tuple[str, str]


@dataclass(frozen=True)
class Contact:
    """Deepest contact between two named things; distance < 0 is penetration (m)."""

    a: str
    b: str
    distance: float

    def describe(self) -> str:
        depth = -self.distance * 1000.0
        return f"{self.a} touched {self.b} ({depth:.1f} mm deep)" if depth >= 0.05 else f"{self.a} touched {self.b}"


def describe_contacts(contacts: Sequence[Contact], limit: int = 4) -> str:
    """One line naming the contacts (deepest first)."""
    ordered = sorted(contacts, key=lambda c: c.distance)
    text = "; ".join(c.describe() for c in ordered[:limit])
    if len(ordered) > limit:
        text += f"; and {len(ordered) - limit} more"
    return text


def rigid_groups(world: SimWorld) -> Dict[int, int]:
    """Link index -> index of the topmost link of its rigid group (-1 for the base's group)."""
    group: Dict[int, int] = {-1: -1}
    for link in sorted(world.parent_index):  # PyBullet numbers a child after its parent
        parent = world.parent_index[link]
        group[link] = group[parent] if world.fixed_joint_child[link] else link
    return group


class ContactMonitor:
    """Finds the contacts that must trigger a protective stop, after each physics step."""

    def __init__(self, world: SimWorld, contact_distance: float = 0.0,
                 allowed_pairs: Iterable[Sequence[str]] = (), check_self_collision: bool = True,
                 reset_depth_margin: float = 0.002,
                 exemptions: Sequence[Callable[[str, int], bool]] = ()):
        self.world = world
        self.exemptions = tuple(exemptions)
        self.contact_distance = float(contact_distance)
        self.reset_depth_margin = float(reset_depth_margin)
        c, robot = world.client, world.robot
        links = sorted(world.link_name)
        unknown = [n for pair in allowed_pairs for n in pair
                   if n not in world.link_index and n not in world.body_names.values()]
        if unknown:
            raise ValueError(f"safety.allowed_contacts names unknown link(s) or body(ies) {sorted(set(unknown))}")
        self.allowed: Set[FrozenSet[str]] = {frozenset(p) for p in allowed_pairs}
        group = rigid_groups(world)
        self.static_links = {link for link in links if group[link] == group[-1]}
        collision_links = [link for link in links if c.getCollisionShapeData(robot, link)]
        self.checked_self_pairs: List[Pair] = []
        for a, b in combinations(collision_links, 2):
            ga, gb = group[a], group[b]
            joined = ga == gb or self._joined_by_movable_joint(world, group, ga, gb)
            names = (world.link_name[a], world.link_name[b])
            if joined or not check_self_collision or frozenset(names) in self.allowed:
                c.setCollisionFilterPair(robot, robot, a, b, 0)
            else:
                self.checked_self_pairs.append(names)
        # The fixed part of the robot stands on the cell (pedestal on the floor): no contacts.
        for body in world.body_names:
            for link in self.static_links:
                if link in collision_links:
                    c.setCollisionFilterPair(robot, body, link, -1, 0)
                    for body_link in range(c.getNumJoints(body)):
                        c.setCollisionFilterPair(robot, body, link, body_link, 0)
        self._tolerated: Dict[FrozenSet[str], float] = {}

    @staticmethod
    def _joined_by_movable_joint(world: SimWorld, group: Dict[int, int], ga: int, gb: int) -> bool:
        # A group's top link hangs from its parent by a movable joint (or is the base group).
        for top, other in ((ga, gb), (gb, ga)):
            if top >= 0 and not world.fixed_joint_child[top] and group[world.parent_index[top]] == other:
                return True
        return False

    def current_contacts(self) -> List[Contact]:
        """Every counted contact after the last step, deepest point per pair."""
        w = self.world
        robot = w.robot
        deepest: Dict[FrozenSet[str], Contact] = {}
        for point in w.contact_points(bodyA=robot):
            body_a, body_b, link_a, link_b, distance = point[1], point[2], point[3], point[4], point[8]
            if distance > self.contact_distance:
                continue
            if body_a != robot:  # keep the robot first
                body_a, body_b, link_a, link_b = body_b, body_a, link_b, link_a
            if body_b != robot and (link_a in self.static_links or self._exempt(link_a, body_b)):
                continue
            a, b = w.body_label(body_a, link_a), w.body_label(body_b, link_b)
            key = frozenset((a, b))
            if key in self.allowed or len(key) == 1:
                continue
            if key not in deepest or distance < deepest[key].distance:
                deepest[key] = Contact(a, b, distance)
        return list(deepest.values())

    def _exempt(self, link: int, body: int) -> bool:
        name = self.world.link_name.get(link, "")
        return any(allowed(name, body) for allowed in self.exemptions)

    def check(self) -> List[Contact]:
        """Contacts that call for a protective stop (tolerated pairs excluded)."""
        contacts = self.current_contacts()
        present = set()
        offending = []
        for contact in contacts:
            key = frozenset((contact.a, contact.b))
            present.add(key)
            tolerated = self._tolerated.get(key)
            if tolerated is not None and contact.distance >= tolerated - self.reset_depth_margin:
                continue
            offending.append(contact)
        for key in list(self._tolerated):
            if key not in present:
                del self._tolerated[key]  # separated: the next touch counts again
        return offending

    def tolerate_current(self) -> List[Contact]:
        """Tolerate the contacts present now (called on reset); returns them."""
        contacts = self.current_contacts()
        self._tolerated = {frozenset((c.a, c.b)): c.distance for c in contacts}
        return contacts
