"""Cartesian (straight-line) paths of a link through a list of waypoint poses.

:func:`compute_cartesian_path` interpolates the link's pose from the start configuration's
pose through each waypoint (positions linearly, orientations by slerp) in steps of at most
``eef_step`` metres and ``rotation_step`` radians, and follows the steps with inverse
kinematics seeded by the previous state (the kinematics engineer's ``solve_ik``, which returns
the solution nearest the seed). The path stops at the first step that

* has no IK solution (``unreachable``) or only outside the joint limits (``joint limit``),
* jumps in joint space by more than ``jump_threshold`` (a branch switch or a singularity),
* collides, along the joint-space motion from the previous state, checked densely
  (``collision``, naming the object),
* violates a path constraint (``path constraint``),

and the result gives the fraction achieved and why it stopped. Every state of the returned
path, and every densely interpolated state between consecutive ones, is valid.

Bounds (``validation/planning_limits.py``), checked before any step is computed: at most
MAX_WAYPOINTS waypoints, ``eef_step`` at least MIN_CARTESIAN_STEP, at most MAX_CARTESIAN_STEPS
interpolation steps in all (counted from the waypoints, :func:`count_interpolation_steps`), so
a waypoint 1e6 m away or a step of 1e-9 m is an InvalidInputError, not minutes of work and
gigabytes of poses. The cancel is polled before every step.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import time
from typing import Any, Callable, Sequence, Tuple

import numpy as np

from arm_commander.planning.constraints import ConstraintChecker, PathConstraints
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.plan_types import CancelSource, cancel_fn
from arm_commander.planning.state_checker import StateChecker, collision_phrase
from arm_commander.validation.checks import finite_float
from arm_commander.validation.planning_limits import MAX_CARTESIAN_STEPS, MAX_WAYPOINTS, MIN_CARTESIAN_STEP

__all__ = ["CartesianStatus", "CartesianResult", "compute_cartesian_path", "interpolate_poses",
           "count_interpolation_steps", "check_step_count", "DEFAULT_ROTATION_STEP"]

#: Default max rotation between IK steps [rad].
DEFAULT_ROTATION_STEP = 0.05


class CartesianStatus(str, enum.Enum):
    """Why a cartesian path ended."""

    COMPLETE = "complete"
    COLLISION = "collision"
    JOINT_LIMIT = "joint limit"
    JUMP = "jump"
    UNREACHABLE = "unreachable"
    CONSTRAINT = "path constraint"
    CANCELLED = "cancelled"


@dataclasses.dataclass(frozen=True)
class CartesianResult:
    """Result of :func:`compute_cartesian_path`.

    Attributes:
        path: (N, nq) states from the start configuration to the last state reached.
        fraction: share of the interpolation steps achieved, 0..1 (1.0: all waypoints reached).
        status: why it ended (COMPLETE when fraction is 1).
        stop_reason: "" when complete, else e.g. "collision with object box_wall_east
            (camera_housing with box_wall_east) at step 12 of 40".
        colliding: the bodies that collided when status is COLLISION.
        waypoints_reached: how many of the given waypoints were reached.
        joint_names: order of the columns of ``path``.
        planning_time: wall time [s].
    """

    path: np.ndarray
    fraction: float
    status: CartesianStatus
    stop_reason: str = ""
    colliding: Tuple[str, ...] = ()
    waypoints_reached: int = 0
    joint_names: Tuple[str, ...] = ()
    planning_time: float = 0.0

    @property
    def success(self) -> bool:
        return self.status is CartesianStatus.COMPLETE

    def __bool__(self) -> bool:
        return self.success


def _slerp(R0: np.ndarray, R1: np.ndarray, t: float) -> np.ndarray:
    import pinocchio as pin

    return R0 @ pin.exp3(t * pin.log3(R0.T @ R1))


def _segment_steps(T0: np.ndarray, T1: np.ndarray, eef_step: float, rotation_step: float) -> int:
    """Steps of the segment from ``T0`` to ``T1`` (at least 1)."""
    import pinocchio as pin

    distance = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]))
    angle = float(np.linalg.norm(pin.log3(T0[:3, :3].T @ T1[:3, :3])))
    return max(1, int(math.ceil(distance / eef_step)), int(math.ceil(angle / rotation_step)))


def count_interpolation_steps(start_pose: np.ndarray, targets: Sequence[np.ndarray], eef_step: float,
                              rotation_step: float = DEFAULT_ROTATION_STEP) -> int:
    """How many interpolation steps a path from ``start_pose`` through ``targets`` (4x4 each)
    takes, without making them."""
    total, previous = 0, start_pose
    for T in targets:
        total += _segment_steps(previous, T, eef_step, rotation_step)
        previous = T
    return total


def check_step_count(start_pose: np.ndarray, targets: Sequence[np.ndarray], eef_step: float,
                     rotation_step: float = DEFAULT_ROTATION_STEP, *, error=InvalidInputError) -> int:
    """The step count of the path, or ``error`` when it exceeds MAX_CARTESIAN_STEPS (naming the
    count, the step and the bound)."""
    steps = count_interpolation_steps(start_pose, targets, eef_step, rotation_step)
    if steps > MAX_CARTESIAN_STEPS:
        raise error(f"cartesian path: {steps} interpolation steps (eef_step {eef_step:g} m, rotation_step "
                    f"{rotation_step:g} rad), more than the maximum of {MAX_CARTESIAN_STEPS}: shorten the "
                    "path or use a larger step")
    return steps


def _pose_between(T0: np.ndarray, T1: np.ndarray, t: float) -> np.ndarray:
    """The pose a fraction ``t`` of the way from ``T0`` to ``T1`` (straight line, slerp)."""
    T = np.eye(4)
    T[:3, 3] = (1 - t) * T0[:3, 3] + t * T1[:3, 3]
    T[:3, :3] = _slerp(T0[:3, :3], T1[:3, :3], t)
    return T


def interpolate_poses(T0: np.ndarray, T1: np.ndarray, eef_step: float, rotation_step: float) -> list[np.ndarray]:
    """Poses after ``T0`` up to and including ``T1``: straight translation, slerp rotation, each
    step moving at most ``eef_step`` [m] and rotating at most ``rotation_step`` [rad]."""
    n = _segment_steps(T0, T1, eef_step, rotation_step)
    return [_pose_between(T0, T1, k / n) for k in range(1, n + 1)]


def _positive(value, name: str) -> float:
    return finite_float(value, name, error=InvalidInputError, positive=True)


def compute_cartesian_path(scene, start, waypoints: Sequence, *, link: str | None = None,
                           eef_step: float = 0.01, rotation_step: float = DEFAULT_ROTATION_STEP,
                           jump_threshold: float | None = 0.5,
                           constraints: PathConstraints | None = None,
                           dense_joint_step: float = 0.01, cancel: CancelSource = None) -> CartesianResult:
    """Follow straight lines of ``link``'s pose from the start through ``waypoints``.

    Args:
        scene: the planning scene (collision checking, robot model).
        start: start configuration.
        waypoints: poses of ``link`` in the scene frame (4x4, xyzrpy or xyz+qxyzw), at least one.
        link: the moving link (default: the end-effector link).
        eef_step: max translation between IK steps [m], at least MIN_CARTESIAN_STEP.
        rotation_step: max rotation between IK steps [rad].
        jump_threshold: max change of any joint between consecutive steps [rad]; None disables.
        constraints: path constraints each state must satisfy.
        dense_joint_step: joint step of the collision/constraint check between IK steps [rad].
        cancel: Event or callable; when set the path stops with status CANCELLED.

    Raises:
        InvalidInputError / UnknownNameError: malformed start, waypoint, step or link; more
            than MAX_WAYPOINTS waypoints or MAX_CARTESIAN_STEPS steps.
    """
    t0 = time.perf_counter()
    robot = scene.robot
    q = robot.check_configuration(start, "start")
    link = robot.end_effector_link if link is None else link
    robot.frame_id(link)
    eef_step = finite_float(eef_step, "eef_step", error=InvalidInputError, minimum=MIN_CARTESIAN_STEP)
    rotation_step = _positive(rotation_step, "rotation_step")
    jump_threshold = None if jump_threshold is None else _positive(jump_threshold, "jump_threshold")
    dense_joint_step = _positive(dense_joint_step, "dense_joint_step")
    targets = _waypoint_poses(waypoints)
    checker = ConstraintChecker(robot, constraints)
    walk = _Walk(scene, link, checker, StateChecker(scene, checker, dense_joint_step, eef_step, ee_link=link),
                 jump_threshold, [q])
    start_pose = robot.frame_pose(q, link)
    check_step_count(start_pose, targets, eef_step, rotation_step)  # before a single pose is made
    segments = _segments(start_pose, targets, eef_step, rotation_step)
    total = sum(n for _, _, _, n in segments)
    stop = walk.start_problem()
    done = 0
    if stop is None:
        stop, done = walk.follow(segments, total, cancel_fn(cancel))
    status = CartesianStatus.COMPLETE if stop is None else stop.status
    fraction = 1.0 if stop is None else (done / total if total else 0.0)
    return CartesianResult(np.array(walk.path, dtype=float).reshape(-1, robot.nq), float(fraction), status,
                           stop.reason if stop else "", stop.colliding if stop else (), walk.reached,
                           tuple(robot.joint_names), time.perf_counter() - t0)


def _waypoint_poses(waypoints) -> list[np.ndarray]:
    """The waypoints as 4x4 poses (a single 4x4 array is one waypoint); at least one."""
    from arm_commander.planning.scene import pose_matrix

    if isinstance(waypoints, np.ndarray) and waypoints.shape == (4, 4):
        waypoints = [waypoints]
    if len(waypoints) > MAX_WAYPOINTS:
        raise InvalidInputError(f"waypoints: {len(waypoints)} waypoints, more than the maximum of {MAX_WAYPOINTS}")
    targets = [pose_matrix(w, f"waypoints[{i}]") for i, w in enumerate(waypoints)]
    if not targets:
        raise InvalidInputError("waypoints: at least one waypoint pose is needed")
    return targets


#: (waypoint index, segment start pose, waypoint pose, steps) of one segment of a path.
_Segment = Tuple[int, np.ndarray, np.ndarray, int]


def _segments(start_pose: np.ndarray, targets: Sequence[np.ndarray], eef_step: float,
              rotation_step: float) -> list[_Segment]:
    """The segments from the start pose through the targets; their poses are made one step at a
    time while the path is followed (a cancel is never behind the making of every pose)."""
    segments: list[_Segment] = []
    previous = start_pose
    for i, T in enumerate(targets):
        segments.append((i, previous, T, _segment_steps(previous, T, eef_step, rotation_step)))
        previous = T
    return segments


@dataclasses.dataclass(frozen=True)
class _Stop:
    """Why a Cartesian path ended before its last step."""

    status: CartesianStatus
    reason: str
    colliding: Tuple[str, ...] = ()


@dataclasses.dataclass
class _Walk:
    """One compute_cartesian_path call stepping along its lines: the path so far and its checks."""

    scene: Any
    link: str
    checker: ConstraintChecker
    states: StateChecker
    jump_threshold: float | None
    path: list[np.ndarray]
    reached: int = 0  # waypoints reached so far

    def start_problem(self) -> _Stop | None:
        """Why the path cannot leave its start state (limits, collision, constraint), or None."""
        q = self.path[0]
        validity = self.scene.is_state_valid(q)
        if not validity:
            status = CartesianStatus.JOINT_LIMIT if validity.limit_violations else CartesianStatus.COLLISION
            return _Stop(status, "start state " + self.states.explain(q), tuple(validity.colliding_objects))
        bad = self.checker.violations(q)
        if bad:
            return _Stop(CartesianStatus.CONSTRAINT, "start state violates path constraint: " + "; ".join(bad))
        return None

    def follow(self, segments: Sequence[_Segment], total: int, cancelled: Callable[[], bool],
               ) -> Tuple[_Stop | None, int]:
        """Takes the steps in turn until one fails: (why it stopped or None, steps achieved)."""
        rng = np.random.default_rng(0)
        k = 0
        for wp, T0, T1, n in segments:
            for j in range(1, n + 1):
                if cancelled():
                    return _Stop(CartesianStatus.CANCELLED, "cancelled"), k
                stop = self._step(_pose_between(T0, T1, j / n), f"at step {k + 1} of {total} (towards waypoint {wp})",
                                  rng)
                if stop is not None:
                    return stop, k
                k += 1
            self.reached = wp + 1
        return None, total

    def _step(self, T: np.ndarray, where: str, rng: np.random.Generator) -> _Stop | None:
        """IK of the next pose seeded by the last state, then the jump and segment checks; the
        new state joins the path only when all pass."""
        from arm_commander.planning import kinematics

        robot = self.scene.robot
        q = self.path[-1]
        ik = kinematics.solve_ik(robot, T, self.link, q, None, rng=rng)
        if not ik.success or ik.q is None:
            status = CartesianStatus.JOINT_LIMIT if str(ik.reason) == "joint limits" else CartesianStatus.UNREACHABLE
            return _Stop(status, f"{status.value} {where}: {ik.message}")
        q_next = np.clip(ik.q, robot.lower, robot.upper)
        jump = float(np.max(np.abs(q_next - q)))
        if self.jump_threshold is not None and jump > self.jump_threshold:
            joint = robot.joint_names[int(np.argmax(np.abs(q_next - q)))]
            return _Stop(CartesianStatus.JUMP,
                         f"jump {where}: {joint} would move {jump:.3f} rad > jump_threshold {self.jump_threshold}")
        bad_state = self.states.first_invalid_on_segment(q, q_next)
        if bad_state is not None:
            validity = self.scene.is_state_valid(bad_state)
            if validity.colliding_pairs:
                return _Stop(CartesianStatus.COLLISION,
                             f"{collision_phrase(self.scene, validity.colliding_pairs)} {where}",
                             tuple(validity.colliding_objects))
            return _Stop(CartesianStatus.CONSTRAINT,
                         f"violates path constraint {where}: " + "; ".join(self.checker.violations(bad_state)))
        self.path.append(q_next)
        return None
