"""Allowed-collision matrix (ACM) of a robot, and its computation by sampling.

There is no SRDF in this project: the pairs of robot links whose collisions are not checked are
found the way MoveIt's setup assistant finds them (``compute_default_collisions``):

1. ``adjacent``: links joined by a joint in the kinematic tree (links without collision
   geometry are skipped over, so a link and its nearest geometric ancestor count as adjacent);
2. ``always``: pairs in collision in at least ``always_fraction`` of the random samples (they
   overlap by construction, e.g. a housing inside its neighbour);
3. ``never``: pairs never in collision over all random samples (they cannot reach each other,
   so checking them only costs time).

Each disabled pair keeps its reason so the generated robot config documents itself. Entries
may also name scene objects (``allow("pedestal", "floor", "user")``).
"""
from __future__ import annotations

import dataclasses
from typing import Iterable, Iterator, Mapping, Sequence, Tuple

import numpy as np

from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.urdf_model import joint_link

__all__ = ["AllowedCollisionMatrix", "AcmSamplingReport", "REASONS", "adjacent_link_pairs",
           "sample_allowed_collisions"]

#: The reasons a pair may be disabled for (``user`` for entries added by hand).
REASONS = ("adjacent", "always", "never", "default", "user")


def _key(a: str, b: str) -> frozenset[str]:
    if not isinstance(a, str) or not isinstance(b, str) or not a or not b:
        raise InvalidInputError(f"allowed collision pair ({a!r}, {b!r}): names must be non-empty strings")
    if a == b:
        raise InvalidInputError(f"allowed collision pair ({a!r}, {b!r}): a body is never checked against itself")
    return frozenset((a, b))


def _ordered(pair: frozenset[str]) -> tuple[str, str]:
    """The two names of a pair, sorted (entries are written in a stable order)."""
    a, b = sorted(pair)
    return a, b


class AllowedCollisionMatrix:
    """Unordered pairs of body names whose collisions are not checked, each with a reason."""

    def __init__(self, entries: Iterable[Tuple[str, str, str]] = ()) -> None:
        self._entries: dict[frozenset[str], str] = {}
        for entry in entries:
            if len(entry) != 3:
                raise InvalidInputError(f"allowed collision entry {entry!r}: expected (body_a, body_b, reason)")
            self.allow(*entry)

    def allow(self, a: str, b: str, reason: str = "user") -> None:
        """Disable collision checking between ``a`` and ``b``."""
        key = _key(a, b)
        if reason not in REASONS:
            raise InvalidInputError(f"allowed collision pair ({a!r}, {b!r}): unknown reason {reason!r} "
                                    f"(known: {', '.join(REASONS)})")
        self._entries[key] = reason

    def disallow(self, a: str, b: str) -> None:
        """Check collisions between ``a`` and ``b`` again (no-op if they were checked)."""
        self._entries.pop(_key(a, b), None)

    def is_allowed(self, a: str, b: str) -> bool:
        """Whether the pair is exempt from collision checking."""
        return frozenset((a, b)) in self._entries

    def reason(self, a: str, b: str) -> str | None:
        """Why the pair is disabled, or None if it is checked."""
        return self._entries.get(frozenset((a, b)))

    def entries(self) -> list[Tuple[str, str, str]]:
        """Every disabled pair as (a, b, reason), sorted for stable output."""
        return sorted((*_ordered(k), r) for k, r in self._entries.items())

    def names(self) -> set[str]:
        """Every body name mentioned."""
        return {n for k in self._entries for n in k}

    def copy(self) -> "AllowedCollisionMatrix":
        return AllowedCollisionMatrix(self.entries())

    def to_list(self) -> list[dict]:
        """Plain data for YAML/pickling: ``[{link1, link2, reason}, ...]``."""
        return [{"link1": a, "link2": b, "reason": r} for a, b, r in self.entries()]

    @classmethod
    def from_list(cls, items: Sequence[Mapping], where: str = "allowed collisions") -> "AllowedCollisionMatrix":
        """Inverse of :meth:`to_list`; errors name ``where`` and the item index."""
        acm = cls()
        for i, item in enumerate(items or ()):
            if not isinstance(item, Mapping) or not {"link1", "link2", "reason"} <= set(item):
                raise InvalidInputError(f"{where}[{i}]: expected a mapping with link1, link2, reason; got {item!r}")
            try:
                acm.allow(item["link1"], item["link2"], item["reason"])
            except InvalidInputError as exc:
                raise InvalidInputError(f"{where}[{i}]: {exc}") from None
        return acm

    def __len__(self) -> int:
        return len(self._entries)

    def __iter__(self) -> Iterator[Tuple[str, str, str]]:
        return iter(self.entries())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, AllowedCollisionMatrix) and self._entries == other._entries

    def __repr__(self) -> str:
        return f"AllowedCollisionMatrix({len(self)} pairs)"


def adjacent_link_pairs(robot, links_with_geometry: Sequence[str]) -> set[frozenset[str]]:
    """Pairs (parent, child) of geometric links adjacent in the kinematic tree.

    Walks the URDF tree; a link without geometry passes its nearest geometric ancestor down to
    its children, so e.g. ``wrist_3_link`` and a camera housing behind an empty ``tool0`` frame
    are adjacent.
    """
    import xml.etree.ElementTree as ET

    root = ET.parse(robot.urdf_path).getroot()
    parent_of = {joint_link(j, "child"): joint_link(j, "parent") for j in root.findall("joint")}
    geometric = set(links_with_geometry)
    pairs = set()
    for link in geometric:
        ancestor = parent_of.get(link)
        while ancestor is not None and ancestor not in geometric:
            ancestor = parent_of.get(ancestor)
        if ancestor is not None:
            pairs.add(frozenset((link, ancestor)))
    return pairs


@dataclasses.dataclass(frozen=True)
class AcmSamplingReport:
    """How the sampled ACM came about: sample count and per-pair collision frequencies."""

    samples: int
    seed: int
    collision_counts: Mapping[frozenset[str], int]
    checked_pairs: int


def sample_allowed_collisions(robot, backend=None, *, samples: int = 10000, seed: int = 0,
                              always_fraction: float = 0.95, include_default: bool = False,
                              ) -> Tuple[AllowedCollisionMatrix, AcmSamplingReport]:
    """Compute the robot's ACM by sampling (see the module docstring for the rules).

    Args:
        robot: a ``RobotModel``.
        backend: a collision backend of that robot (default: a new ``CoalBackend``).
        samples: random configurations drawn uniformly within the joint limits.
        seed: seed of the sampler, so a config can be regenerated identically.
        always_fraction: a pair colliding in at least this fraction of samples is "always".
        include_default: also disable pairs colliding at the all-zeros (clipped) configuration,
            as MoveIt does ("default"); off by default because it can hide real collisions.
    """
    if not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InvalidInputError(f"samples: {samples!r} must be a positive integer")
    if not 0.0 < float(always_fraction) <= 1.0:
        raise InvalidInputError(f"always_fraction: {always_fraction!r} must be in (0, 1]")
    if backend is None:
        from arm_commander.planning.collision import CoalBackend

        backend = CoalBackend(robot)
    links = backend.robot_links
    candidates = {frozenset(p) for p in backend.link_pair_candidates()}
    acm = AllowedCollisionMatrix()
    for pair in adjacent_link_pairs(robot, links):
        if pair in candidates:
            acm.allow(*_ordered(pair), "adjacent")
    remaining = {p for p in candidates if not acm.is_allowed(*p)}
    if include_default:
        zero = np.clip(np.zeros(robot.nq), robot.lower, robot.upper)
        for pair in backend.self_collision_link_pairs(zero) & remaining:
            acm.allow(*_ordered(pair), "default")
        remaining = {p for p in remaining if not acm.is_allowed(*p)}
    rng = np.random.default_rng(seed)
    counts = {p: 0 for p in remaining}
    for _ in range(int(samples)):
        q = robot.random_configuration(rng)
        for pair in backend.self_collision_link_pairs(q):
            if pair in counts:
                counts[pair] += 1
    for pair, n in counts.items():
        if n >= always_fraction * samples:
            acm.allow(*_ordered(pair), "always")
        elif n == 0:
            acm.allow(*_ordered(pair), "never")
    return acm, AcmSamplingReport(int(samples), int(seed), counts, len(candidates))
