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

Robot-robot (self-collision) pairs are not bounded: on certified stretches they are checked at
the dense states (:meth:`CoalBackend.self_collides`). On the UR10 of the benchmark cell some
checked self pairs stay 1.4 to 1.6 cm apart in every configuration (by the symmetry of their
cylinders, which a motion bound cannot see), so no stretch longer than a few dense steps could be
certified for them.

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

import numpy as np

from arm_commander.planning.arm_spheres import SphereModel

__all__ = ["EdgeCertifier", "MotionBounds", "DISCRETE_BELOW", "MARGINS", "SAFETY"]

#: [m] the clearance margins the certifier asks the backend about (a broad phase each).
MARGINS = tuple(0.01 * 2.0 ** k for k in range(7))  # 0.01 .. 0.64
#: [m] extra clearance a certificate asks for beyond the motion bound (round-off).
SAFETY = 1e-4
#: Stretches of at most this many dense steps are checked state by state.
DISCRETE_BELOW = 4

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

    def link_motion(self, link: str, dq: np.ndarray) -> float:
        """Bound on the displacement of any point of ``link`` along the straight motion ``dq``."""
        return float(self.rho[link] @ np.abs(dq))


_BOUNDS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_CERTIFIERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _motion_bounds(robot) -> MotionBounds | None:
    if robot not in _BOUNDS:
        try:
            _BOUNDS[robot] = MotionBounds(robot)
        except NotImplementedError:
            _BOUNDS[robot] = None
    return _BOUNDS[robot]


class EdgeCertifier:
    """Certification of straight motions in one scene version (see the module docstring).

    Counters: ``edges`` (motions asked about), ``certified`` (motions found free), ``clear_checks``
    (margin checks made), ``exact_states`` (states given to the exact check)."""

    def __init__(self, scene, bounds: MotionBounds, pairs: list[tuple[str, str, str]]) -> None:
        self.scene = scene
        self.version = scene.version
        self.bounds = bounds
        rows = [bounds.rho[a] for a, _, kind in pairs if kind != "robot" and a in bounds.rho]
        #: (pairs, nq): per checked pair, its per-joint motion bound (the certificate takes the max)
        self._rho = np.unique(np.array(rows).reshape(-1, bounds.nq), axis=0)
        self._clear_by = scene.backend.clear_by
        self._self_collides = scene.backend.self_collides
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
        certifier = cls(scene, bounds, backend.checked_pairs())
        _CERTIFIERS[scene] = certifier
        return certifier

    def motion_bound(self, dq: np.ndarray) -> float:
        """Bound [m] on how far any point of a robot link checked against the world moves along
        the straight motion ``dq``."""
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
                if clear_by(a + mid * delta, MARGINS[k]):
                    certified.append(x + (np.arange(1, steps + 1) / steps) * (y - x))
                    continue
            stack.append((mid, y))
            stack.append((x, mid))
        if certified:  # robot-robot pairs: not bounded, checked at the dense states
            states = a + np.concatenate(certified)[:, None] * delta
            self.self_states += len(states)
            if self._self_collides(states) >= 0:
                return False
        self.certified += 1
        return True

    def stats(self) -> dict:
        """The counters, and margin checks and exact states per motion."""
        edges = max(1, self.edges)
        return {"edges": self.edges, "certified": self.certified, "clear_checks": self.clear_checks,
                "exact_states": self.exact_states, "self_states": self.self_states,
                "clear_checks_per_edge": self.clear_checks / edges, "exact_states_per_edge": self.exact_states / edges}
