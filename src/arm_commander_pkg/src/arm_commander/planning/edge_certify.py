"""Conservative certification of straight joint-space motions by clearance and motion bounds.

A discretised motion check tests states a fixed step apart. :class:`EdgeCertifier` instead
proves whole stretches of a motion free of robot-world contact (Quinlan's "free bubbles"): if at
the midpoint of a stretch every checked pair of a robot body and a world body (or the workspace
bounds) is farther apart than any point of the robot can move between that midpoint and either
end, those pairs stay apart over the whole stretch, at every instant and not only at sampled
states. The clearance test is the backend's boolean check of those pairs with their security
margin grown by the motion bound (:meth:`CoalBackend.clear_by`), one broad-phase call per
stretch, at a few fixed margins (:data:`MARGINS`). A stretch it cannot certify is halved; a
stretch of at most :data:`DISCRETE_BELOW` dense steps is checked the discrete way (the exact
check of its dense states), which keeps the discrete check's own guarantee where the robot
passes close to something.

Robot-robot (self-collision) pairs are bounded the same way (by their motion relative to each
other, through the joints not common to their chains), except the *close* pairs: those at less
than :data:`CLOSE_PAIR_DISTANCE` in a tenth of random configurations (on the UR10 of the
benchmark cell five pairs stay 1.4 to 3 cm apart, by the symmetry of their cylinders, which a
motion bound cannot see). On certified stretches the close pairs alone are checked exactly at
the dense states (:meth:`CoalBackend.first_collision_of`). Checking the pairs' states only as
densely as their own joints move would not help: two of them depend on the shoulder joints,
which move the most; and a check of the 26 geometry pairs of the close links costs as much as
the whole broad-phase check (their bounding boxes always overlap: the narrow phase is the cost).

The motion bound: a revolute joint turning by ``dq`` moves a point by at most ``|dq|`` times its
distance from the joint's axis, which is at most the chain length from the joint to the point
(link offsets, prismatic travel, the point's distance from its own joint); a prismatic joint
moves it by ``|dq|``. Along a straight segment of joint space the joints move simultaneously;
the point's speed is at most the sum of the joints' contributions, so its displacement is at most
``rho @ |dq|`` with ``rho[i]`` the bound for joint i. The points are those of the spheres of
:class:`~.arm_spheres.SphereModel`, which cover the collision geometry.

Available for the coal backend on robots of revolute / prismatic one-dof joints without
attached objects; :meth:`EdgeCertifier.for_scene` returns None otherwise (the discrete check runs).
Measured on the benchmark cell (bench/planning.py) it checks about as many states per motion as
the discrete check and is slower, hence off by default (``PlannerOptions.certify_edges``).
"""
from __future__ import annotations

import bisect
import math
import weakref
from typing import Tuple

import numpy as np

from arm_commander.planning.arm_spheres import SphereModel
from arm_commander.planning.collision.coal_backend import SELF_COLLISION_MARGIN

__all__ = ["EdgeCertifier", "MotionBounds", "DISCRETE_BELOW", "MARGINS", "SAFETY"]

#: [m] the clearance margins the certifier asks the backend about (a broad phase each).
MARGINS = tuple(0.01 * 2.0 ** k for k in range(7))  # 0.01 .. 0.64
#: [m] extra clearance a certificate asks for beyond the motion bound (round-off).
SAFETY = 1e-4
#: Stretches of at most this many dense steps are checked state by state.
DISCRETE_BELOW = 4
#: [m] robot-robot pairs nearer than this in a tenth of random configurations are "close".
CLOSE_PAIR_DISTANCE = 0.1

_ONE_DOF = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
            "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


class MotionBounds:
    """Per robot link with collision geometry, bounds on how far its points move per unit motion
    of each planning joint: ``rho[link]`` (nq,), and ``chain[link]`` (nq,) which joints move it.
    Raises NotImplementedError for joints other than one-dof revolute or prismatic ones."""

    def __init__(self, robot) -> None:
        model = robot.model
        self.nq = robot.nq
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.shortname() not in _ONE_DOF or joint.nq != 1 or joint.nv != 1:
                raise NotImplementedError(joint.shortname())
        spheres = SphereModel.from_robot(robot, margin=0.0)
        travel = np.maximum(np.abs(robot.lower), np.abs(robot.upper))
        self.rho: dict[str, np.ndarray] = {}
        self.chain: dict[str, np.ndarray] = {}
        for joint_id, local, radius, link in zip(spheres._joints, spheres._local, spheres.radii, spheres.links,
                                                 strict=True):
            rho, chain = np.zeros(self.nq), np.zeros(self.nq, dtype=bool)
            acc = float(np.linalg.norm(local[:3])) + float(radius)  # farthest point of the sphere
            j = int(joint_id)
            while j > 0:
                iq = int(model.joints[j].idx_q)
                chain[iq] = True
                if model.joints[j].shortname().startswith("JointModelP"):
                    rho[iq] = 1.0
                    acc += float(travel[iq])
                else:
                    rho[iq] = acc
                acc += float(np.linalg.norm(model.jointPlacements[j].translation))
                j = int(model.parents[j])
            self.rho[link] = np.maximum(self.rho.get(link, rho), rho)
            self.chain[link] = self.chain.get(link, chain) | chain

    def relative_rho(self, a: str, b: str) -> np.ndarray:
        """Per-joint bound on the motion of links ``a`` and ``b`` relative to each other: the
        joints common to their chains move both rigidly."""
        return self.rho[a] * (self.chain[a] & ~self.chain[b]) + self.rho[b] * (self.chain[b] & ~self.chain[a])

    def link_motion(self, link: str, dq: np.ndarray) -> float:
        """Bound on the displacement of any point of ``link`` along the straight motion ``dq``."""
        return float(self.rho[link] @ np.abs(dq))


_BOUNDS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_CLOSE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_CERTIFIERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _motion_bounds(robot) -> MotionBounds | None:
    if robot not in _BOUNDS:
        try:
            _BOUNDS[robot] = MotionBounds(robot)
        except NotImplementedError:
            _BOUNDS[robot] = None
    return _BOUNDS[robot]


def close_pairs(robot, backend, pairs: Tuple[Tuple[str, str], ...], samples: int = 60) -> Tuple[Tuple[str, str], ...]:
    """The robot-robot ``pairs`` at less than :data:`CLOSE_PAIR_DISTANCE` in a tenth of ``samples``
    seeded random configurations free of self-collision (once per robot and pair set)."""
    per_robot = _CLOSE.setdefault(robot, {})
    if pairs not in per_robot:
        rng = np.random.default_rng(0)
        found: dict = {pair: [] for pair in pairs}
        kept = 0
        for _ in range(10 * samples):
            distances = backend.self_pair_distances(robot.random_configuration(rng))
            if min(distances.values(), default=1.0) <= SELF_COLLISION_MARGIN:
                continue  # in self-collision: every state the planner keeps is free of it
            for pair, d in distances.items():
                if pair in found:
                    found[pair].append(d)
            kept += 1
            if kept >= samples:
                break
        per_robot[pairs] = tuple(pair for pair, d in found.items()
                                 if not d or float(np.percentile(d, 10)) < CLOSE_PAIR_DISTANCE)
    return per_robot[pairs]


class EdgeCertifier:
    """Certification of straight motions in one scene version (see the module docstring).

    Counters: ``edges`` (motions asked about), ``certified`` (motions found free), ``clear_checks``
    (margin checks made), ``exact_states`` (states given to the exact check of every pair) and
    ``self_states`` (states of certified stretches given to the exact check of the close pairs)."""

    def __init__(self, scene, bounds: MotionBounds, pairs: list[tuple[str, str, str]]) -> None:
        self.scene = scene
        self.version = scene.version
        self.bounds = bounds
        own = tuple(sorted({(a, b) for a, b, kind in pairs if kind == "robot"}))
        #: robot-robot pairs checked exactly on certified stretches (see the module docstring)
        self.close = close_pairs(scene.robot, scene.backend, own)
        bodies = {a for a, _, _ in pairs} | {b for _, b, kind in pairs if kind == "robot"}
        unknown = sorted(body for body in bodies if body not in bounds.rho)
        if unknown:  # a body the motion bound does not cover (the caller falls back to dense checks)
            raise NotImplementedError(f"no motion bound for {unknown}")
        rows = [bounds.rho[a] for a, _, kind in pairs if kind != "robot"]
        rows += [bounds.relative_rho(a, b) for a, b in own if (a, b) not in self.close]
        #: (pairs, nq): per checked pair, its per-joint motion bound (the certificate takes the max)
        self._rho = np.unique(np.array(rows).reshape(-1, bounds.nq), axis=0)
        self._clear_by = scene.backend.clear_by
        self._close_collide = scene.backend.first_collision_of
        self.edges = self.certified = self.clear_checks = self.exact_states = self.self_states = 0

    @classmethod
    def for_scene(cls, scene) -> "EdgeCertifier | None":
        """The certifier of the scene's current version (made once per version), or None when
        the scene cannot be certified: not the coal backend, attached objects, other joints."""
        backend = scene.backend
        if not hasattr(backend, "clear_by") or scene.attached_objects:
            return None
        cached = _CERTIFIERS.get(scene)
        if cached is not None and cached.version == scene.version:
            return cached
        bounds = _motion_bounds(scene.robot)
        if bounds is None:
            return None
        try:
            certifier = cls(scene, bounds, backend.checked_pairs())
        except NotImplementedError:
            return None
        _CERTIFIERS[scene] = certifier
        return certifier

    def motion_bound(self, dq: np.ndarray) -> float:
        """Bound [m] on how far any point of a robot link checked against the world moves, or the
        links of a bounded robot-robot pair move relative to each other, along the straight
        motion ``dq``."""
        return float((self._rho @ np.abs(dq)).max()) if len(self._rho) else 0.0

    def motion_free(self, a: np.ndarray, b: np.ndarray, joint_step: float, ee_step: float,
                    reach: np.ndarray) -> bool:
        """Whether the straight motion a -> b is free (``a`` is taken as checked): certified
        stretch by stretch, or, on stretches of at most :data:`DISCRETE_BELOW` dense steps (no
        joint moving more than ``joint_step`` and the end-effector, whose per-joint reach is
        ``reach``, no more than ``ee_step`` between states), by the exact check of their dense
        states. Stretches are taken in order from ``a``, so a collision is found early."""
        self.edges += 1
        delta = b - a
        size = np.abs(delta)
        rate = max(float(size.max()) / joint_step, float(size @ reach) / ee_step)  # dense steps over [0, 1]
        full = self.motion_bound(delta)
        clear_by, first_collision = self._clear_by, self.scene.first_collision
        stack = [(0.0, 1.0)]
        certified: list[np.ndarray] = []  # the dense states of the certified stretches
        while stack:
            x, y = stack.pop()
            steps = math.ceil((y - x) * rate - 1e-9)
            if steps <= DISCRETE_BELOW:
                n = max(steps, 1)
                states = a + (x + (np.arange(1, n + 1) / n) * (y - x))[:, None] * delta
                self.exact_states += n
                if first_collision(states) >= 0:
                    return False
                continue
            mid = (x + y) / 2.0
            need = (y - x) / 2.0 * full + SAFETY  # every point of [x, y] is this near the midpoint
            k = bisect.bisect_left(MARGINS, need)
            if k < len(MARGINS):
                self.clear_checks += 1
                if clear_by(a + mid * delta, MARGINS[k], self.close):
                    if self.close:
                        certified.append(x + (np.arange(1, steps + 1) / steps) * (y - x))
                    continue
            stack.append((mid, y))
            stack.append((x, mid))
        if certified:  # the close robot-robot pairs: not bounded, checked at the dense states
            states = a + np.concatenate(certified)[:, None] * delta
            self.self_states += len(states)
            if self._close_collide(states, self.close) >= 0:
                return False
        self.certified += 1
        return True

    def stats(self) -> dict:
        """The counters, and margin checks and exact states per motion."""
        edges = max(1, self.edges)
        return {"edges": self.edges, "certified": self.certified, "clear_checks": self.clear_checks,
                "exact_states": self.exact_states, "self_states": self.self_states,
                "clear_checks_per_edge": self.clear_checks / edges, "exact_states_per_edge": self.exact_states / edges}
