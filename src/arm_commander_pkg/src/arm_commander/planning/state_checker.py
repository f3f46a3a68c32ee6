"""Validity of states and of densely interpolated motions: collisions plus path constraints.

Used by the OMPL search (as its validity checker and motion validator), by the planner's dense
re-check of a path and by Cartesian paths.
"""
from __future__ import annotations

import math
import weakref
from typing import Sequence, Tuple

import numpy as np

from arm_commander.planning.constraints import ConstraintChecker
from arm_commander.planning.edge_certify import EdgeCertifier

__all__ = ["StateChecker", "reach_bounds", "reach_sphere", "collision_phrase"]

#: Segments whose dense results a checker remembers (then it starts afresh): one plan call
#: checks a few hundred.
_SEGMENT_CACHE_SIZE = 4096
#: The coarse pass of :meth:`StateChecker.segment_valid` checks every this many dense states.
_COARSE_STRIDE = 16


class StateChecker:
    """Collision + constraint checks of states and of densely interpolated motions.

    A straight joint-space segment a -> b is checked at ``n`` evenly spaced states with ``n``
    large enough that between consecutive states no joint moves more than the joint step and
    the end-effector moves no more than the end-effector step. The end-effector bound is
    conservative and needs no forward kinematics: a joint's motion moves the end-effector by at
    most |dq| times its reach (the length of the chain from the joint to the end-effector), so
    ``n >= sum_i reach_i |dq_i| / ee_step`` guarantees it. Without path constraints the backend
    interpolates and checks the states in one call (:meth:`PlanningScene.first_collision_on_segment`;
    compiled on coal, :mod:`.collision.edge_batch`).

    With ``certify`` (and no path constraints, on a backend that supports it: coal), motions are
    checked by :class:`~.edge_certify.EdgeCertifier` instead: stretches proven free by clearance
    and motion bounds (free at every instant), the dense states checked only on stretches it
    cannot prove free. A motion it rejects is checked densely again where the first invalid
    state is asked for, so the reported state is the same.
    """

    def __init__(self, scene, constraints: ConstraintChecker, dense_joint_step: float = 0.01,
                 dense_ee_step: float = 0.015, ee_link: str | None = None, certify: bool = False) -> None:
        self.scene = scene
        self.robot = scene.robot
        self.constraints = constraints
        self.joint_step = float(dense_joint_step)
        self.ee_step = float(dense_ee_step)
        self.ee_link = ee_link or self.robot.end_effector_link
        self._reach = _cached_reach(self.robot, self.ee_link)
        self._data = self.robot.new_data()
        self.checks = 0
        #: motions (segments) checked
        self.motions = 0
        self.certifier = EdgeCertifier.for_scene(scene) if certify and constraints.empty else None
        self._certifier_start = self._certifier_counts()
        # Dense results of segments already checked, keyed by their end states' bytes: the
        # simplifier's steps and the final re-check look at the same segments again and again
        # (bench/planning.py). Valid while the scene keeps its version.
        self._segments: dict = {}
        self._segments_version = scene.version

    def _certifier_counts(self) -> Tuple[int, int, int]:
        c = self.certifier
        return (0, 0, 0) if c is None else (c.clear_checks, c.exact_states, c.self_states)

    def stats(self) -> dict:
        """What this checker did: ``validator`` ("certified" or "discrete"), ``motions`` checked,
        ``exact_states`` (states given to the exact collision check), ``clear_checks`` (the
        certifier's margin checks of the world pairs) and ``self_states`` (states of certified
        stretches checked for self-collision only)."""
        clear, exact, own = (now - then for now, then in zip(self._certifier_counts(), self._certifier_start,
                                                              strict=True))
        return {"validator": "discrete" if self.certifier is None else "certified", "motions": self.motions,
                "exact_states": self.checks + exact, "clear_checks": clear, "self_states": own}

    def motion_free(self, a: np.ndarray, b: np.ndarray, joint_step: float | None = None,
                    ee_step: float | None = None) -> bool:
        """Whether the motion a -> b (``a`` taken as checked) is collision free: certified (see the
        class docstring) or every state of :meth:`segment_states` valid."""
        self.motions += 1
        js = self.joint_step if joint_step is None else joint_step
        es = self.ee_step if ee_step is None else ee_step
        if self.certifier is not None:
            return self.certifier.motion_free(a, b, js, es, self._reach)
        if self.constraints.empty:  # interpolated by the backend: one call, no state array
            n = self.segment_count(a, b, js, es)
            self.checks += n
            return self.scene.first_collision_on_segment(a, b, n) < 0
        return self.first_invalid(self.segment_states(a, b, js, es)) < 0

    def valid(self, q: np.ndarray) -> bool:
        """Collision free and within the constraints (``q`` a validated array within limits)."""
        self.checks += 1
        if self.scene.in_collision(q):
            return False
        return self.constraints.empty or self.constraints.satisfied(q, self._data)

    def explain(self, q: np.ndarray) -> str:
        """Why ``q`` is invalid ("" if it is valid), naming objects and constraints."""
        validity = self.scene.is_state_valid(q)
        if validity.limit_violations:
            return "outside joint limits: " + ", ".join(validity.limit_violations)
        if validity.colliding_pairs:
            return collision_phrase(self.scene, validity.colliding_pairs)
        violations = self.constraints.violations(q)
        if violations:
            return "violates path constraint: " + "; ".join(violations)
        return ""

    def segment_states(self, a: np.ndarray, b: np.ndarray, joint_step: float | None = None,
                       ee_step: float | None = None) -> np.ndarray:
        """States strictly after ``a`` up to and including ``b`` (see the class docstring)."""
        n = self.segment_count(a, b, joint_step, ee_step)
        return a + (np.arange(1, n + 1) / n)[:, None] * (b - a)

    def segment_count(self, a: np.ndarray, b: np.ndarray, joint_step: float | None = None,
                      ee_step: float | None = None) -> int:
        """How many states :meth:`segment_states` gives for a -> b."""
        js = self.joint_step if joint_step is None else joint_step
        es = self.ee_step if ee_step is None else ee_step
        size = np.abs(b - a)  # few numpy calls: this runs once per motion the search checks
        return max(1, math.ceil(float(size.max()) / js), math.ceil(float(size @ self._reach) / es))

    def first_invalid(self, states: np.ndarray) -> int:
        """Index of the first invalid state of ``states`` (in order), or -1."""
        self.checks += len(states)
        k = self.scene.first_collision(states)
        if self.constraints.empty:
            return k
        limit = len(states) if k < 0 else k
        for j in range(limit):
            if not self.constraints.satisfied(states[j], self._data):
                return j
        return k

    def first_invalid_on_segment(self, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """The first invalid state of the dense interpolation a -> b (``b`` included), or None."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        key = a.tobytes() + b.tobytes()
        segments = self._remembered()
        if key in segments:
            return segments[key]
        if self.certifier is not None and self.motion_free(a, b):
            segments[key] = None
            return None
        self.motions += 1
        if self.constraints.empty:  # interpolated by the backend; the bad state as numpy gives it
            n = self.segment_count(a, b)
            self.checks += n
            k = self.scene.first_collision_on_segment(a, b, n)
            bad = None if k < 0 else a + ((k + 1) / n) * (b - a)
        else:
            states = self.segment_states(a, b)
            k = self.first_invalid(states)
            bad = None if k < 0 else states[k].copy()
        segments[key] = bad
        return bad

    def _remembered(self) -> dict:
        """The remembered segment results, emptied when the scene changed or they are many."""
        if self.scene.version != self._segments_version or len(self._segments) >= _SEGMENT_CACHE_SIZE:
            self._segments.clear()
            self._segments_version = self.scene.version
        return self._segments

    def segment_valid(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the dense interpolation a -> b (``b`` included) is valid, checked coarse to
        fine: every :data:`_COARSE_STRIDE`-th state first, then the others. An obstacle across
        a segment spans many dense states, so an invalid segment is usually refuted by the coarse
        pass (the straight submerged-to-named-pose moves of the benchmark cell: ~40 states
        instead of ~550); a valid one costs the same states as :meth:`first_invalid_on_segment`."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        key = a.tobytes() + b.tobytes()
        segments = self._remembered()
        if key in segments:
            return segments[key] is None
        if self.certifier is not None:
            free = self.motion_free(a, b)
            if free:
                segments[key] = None
            return free
        self.motions += 1
        states = self.segment_states(a, b)
        if len(states) > 2 * _COARSE_STRIDE:
            coarse = np.arange(_COARSE_STRIDE - 1, len(states), _COARSE_STRIDE)
            if self.first_invalid(states[coarse]) >= 0:
                return False
            states = np.delete(states, coarse, axis=0)
        if self.first_invalid(states) >= 0:
            return False
        segments[key] = None
        return True

    def check_path(self, path: np.ndarray) -> Tuple[int, np.ndarray | None]:
        """(index of the first segment with an invalid dense state, that state) or (-1, None).

        An invalid first waypoint is reported as segment 0.
        """
        if len(path) == 0:
            return -1, None
        if not self.valid(path[0]):
            return 0, path[0]
        for k in range(len(path) - 1):
            bad = self.first_invalid_on_segment(path[k], path[k + 1])
            if bad is not None:
                return k, bad
        return -1, None


_REACH: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _cached_reach(robot, link: str) -> np.ndarray:
    """:func:`reach_bounds`, computed once per robot model and link (a checker is made per plan)."""
    per_link = _REACH.setdefault(robot, {})
    if link not in per_link:
        reach = reach_bounds(robot, link)
        reach.setflags(write=False)
        per_link[link] = reach
    return per_link[link]


def reach_bounds(robot, link: str) -> np.ndarray:
    """Per planning joint, an upper bound on the distance from the joint to ``link``'s origin
    (0 for joints that do not move the link; 1 for prismatic joints: dx = dq)."""
    model = robot.model
    fid = robot.frame_id(link)
    frame = model.frames[fid]
    reach = np.zeros(robot.nq)
    chain = []
    j = frame.parentJoint
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    # chain runs from the link's joint up to the root; accumulate lengths outward-in.
    length = float(np.linalg.norm(frame.placement.translation))
    prismatic_extent = 0.0
    for j in chain:
        joint = model.joints[j]
        iq = joint.idx_q
        if joint.shortname().startswith("JointModelP"):  # PX, PY, PZ, PrismaticUnaligned
            reach[iq] = 1.0
            prismatic_extent += max(abs(model.lowerPositionLimit[iq]), abs(model.upperPositionLimit[iq]))
        else:
            reach[iq] = length + prismatic_extent
        length += float(np.linalg.norm(model.jointPlacements[j].translation))
    return reach


def reach_sphere(robot, link: str) -> Tuple[np.ndarray, float, str]:
    """(centre, radius, joint name): wherever the planning joints are, the origin of ``link`` is
    within ``radius`` of ``centre``, the origin of the first moving joint of its chain (in the base
    frame, which that joint's placement does not depend on). The radius sums the chain's link
    lengths and prismatic travel. A link that no planning joint moves: its own position, 0."""
    model = robot.model
    frame = model.frames[robot.frame_id(link)]
    chain = []
    j = frame.parentJoint
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    if not chain:
        return np.asarray(frame.placement.translation, dtype=float).copy(), 0.0, link
    root = chain[-1]
    radius = float(np.linalg.norm(frame.placement.translation))
    for j in chain:
        if j != root:
            radius += float(np.linalg.norm(model.jointPlacements[j].translation))
        if model.joints[j].shortname().startswith("JointModelP"):  # prismatic: its travel
            iq = model.joints[j].idx_q
            radius += max(abs(model.lowerPositionLimit[iq]), abs(model.upperPositionLimit[iq]))
    return np.asarray(model.jointPlacements[root].translation, dtype=float).copy(), radius, model.names[root]


def collision_phrase(scene, pairs: Sequence[Tuple[str, str]]) -> str:
    """'collision with object X (link with X, ...)' or 'self-collision (a with b)'."""
    objects = [b for _, b in pairs if scene.has_object(b) or b.startswith("workspace_bounds")]
    objects += [a for a, _ in pairs if scene.has_object(a)]
    detail = ", ".join(f"{a} with {b}" for a, b in pairs)
    if objects:
        return f"collision with object {objects[0]} ({detail})"
    return f"self-collision ({detail})"


