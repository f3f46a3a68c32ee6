"""The interface every collision backend implements (:class:`CollisionBackend`)."""
from __future__ import annotations

import abc
from typing import Sequence, Tuple

import numpy as np

from arm_commander.planning.collision.shapes import AttachedBody, Contact, DistanceResult, WorkspaceBounds, WorldBody

__all__ = ["CollisionBackend", "allowed"]


def allowed(acm, a: str, b: str) -> bool:
    return acm is not None and acm.is_allowed(a, b)


class CollisionBackend(abc.ABC):
    """Collision checking of one robot model against a set of bodies.

    Construct with the robot model (``RobotModel`` of :mod:`.robot_model`) and the
    allowed-collision matrix; call :meth:`rebuild` with the scene's bodies whenever they change.
    ``q`` arguments are planning-joint vectors (``robot.joint_names`` order), already validated
    by the caller (the scene).
    """

    #: registry name, e.g. "coal"
    name: str = ""

    def __init__(self, robot, acm=None) -> None:
        self.robot = robot
        self.acm = acm

    @property
    @abc.abstractmethod
    def robot_links(self) -> Tuple[str, ...]:
        """Names of the robot links that carry collision geometry."""

    @property
    @abc.abstractmethod
    def moving_links(self) -> Tuple[str, ...]:
        """Robot links with geometry that some planning joint moves."""

    @abc.abstractmethod
    def rebuild(self, world: Sequence[WorldBody], attached: Sequence[AttachedBody],
                bounds: WorkspaceBounds | None, acm=None) -> None:
        """Replace every non-robot body (and the ACM) by the given ones."""

    @abc.abstractmethod
    def in_collision(self, q: np.ndarray) -> bool:
        """Whether any checked pair collides at ``q`` (stops at the first collision)."""

    def first_collision(self, states: np.ndarray) -> int:
        """Index of the first of ``states`` (N x nq, in order) that collides, or -1.

        The dense path checks' primitive; backends override it with a batched version.
        """
        for k, q in enumerate(states):
            if self.in_collision(q):
                return k
        return -1

    def first_collision_on_segment(self, a: np.ndarray, b: np.ndarray, n: int) -> int:
        """:meth:`first_collision` of the ``n`` states ``a + (k / n) (b - a)``, k = 1 .. n (a motion's
        dense states); backends override it to interpolate on their side."""
        return self.first_collision(a + (np.arange(1, n + 1) / n)[:, None] * (b - a))

    @abc.abstractmethod
    def colliding_pairs(self, q: np.ndarray) -> list[Tuple[str, str]]:
        """Every checked pair that collides at ``q``, as (robot-side body, other body) names."""

    @abc.abstractmethod
    def contacts(self, q: np.ndarray, max_per_pair: int = 4) -> list[Contact]:
        """Contact points of the colliding pairs at ``q``."""

    @abc.abstractmethod
    def distance_to_world(self, q: np.ndarray) -> DistanceResult:
        """Signed distance from the robot and its attached objects to the nearest world body."""

    @abc.abstractmethod
    def self_collision_link_pairs(self, q: np.ndarray) -> set[frozenset]:
        """Pairs of robot links (any two with geometry, ACM ignored) colliding at ``q``.

        The ACM sampler's primitive: it needs every pair's status, not only the checked ones.
        """

    def link_pair_candidates(self) -> list[Tuple[str, str]]:
        """Every unordered pair of distinct robot links with geometry (the ACM's domain)."""
        links = self.robot_links
        return [(a, b) for i, a in enumerate(links) for b in links[i + 1:]]


