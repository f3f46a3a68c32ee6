"""Inverse-kinematics front-end: one call for any robot, any frame and three goal kinds.

:func:`solve_ik` returns an :class:`IkResult` with the valid solution nearest the seed, or the
reason why there is none:

    * ``"unreachable"``: no configuration reaches the target (out of reach / no solution),
    * ``"joint limits"``: solutions exist but all are outside the joint limits,
    * ``"collision"``: solutions within limits exist but ``validity_fn`` rejected all of them
      (``IkResult.contacts`` names what they collide with when validity_fn reports it).

Solvers: for UR-type arms (detected once per RobotModel, see ik_ur) full-pose goals on a frame
rigidly attached to the last joint use the closed form (up to 8 solutions, each shifted by 2π
per joint to the variant nearest the seed within limits), ranked by distance to the seed and
refined by a few Newton steps only as far as needed; every other case uses the numerical
solver of ik_numeric (seed first, then random restarts).

A ``validity_fn(q)`` returns ``True``/``False``, or ``(valid, detail)`` where detail is a string
or a sequence of names (e.g. the colliding bodies), or an object with ``valid`` and
``contacts``/``reason`` attributes.
"""
from __future__ import annotations

import math
import threading
import weakref
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any, Callable

import numpy as np
import pinocchio as pin

from arm_commander.planning.errors import (
    CollisionError,
    InvalidInputError,
    JointLimitError,
    UnreachableError,
    UnsupportedKinematicsError,
)
from arm_commander.planning.ik_numeric import IkMode, NumericIkOptions, attempts, rotation_from, solve_from
from arm_commander.planning.ik_ur import URKinematics, nearest_equivalents
from arm_commander.planning.robot_model import RobotModel, check_pose
from arm_commander.validation.checks import finite_vector

ValidityFn = Callable[[np.ndarray], Any]

#: Newton iterations allowed to polish a closed-form solution (it is exact for a nominal UR, so
#: this matters only for URDFs that deviate slightly from the ideal UR geometry).
REFINE_ITERATIONS = 10

#: Unconstrained attempts made after the numerical solver failed within limits, to tell
#: "joint limits" from "unreachable".
LIMIT_PROBE_ATTEMPTS = 8


class IkStatus(str, Enum):
    """Outcome of an IK query (a str, so ``result.reason == "unreachable"`` works)."""

    SUCCESS = "success"
    UNREACHABLE = "unreachable"
    JOINT_LIMITS = "joint limits"
    COLLISION = "collision"


@dataclass(frozen=True)
class IkResult:
    """Result of an IK query.

    Attributes:
        success: True when ``q`` is a valid solution.
        q: the solution (within limits, accepted by validity_fn), or None.
        reason: an :class:`IkStatus` (str): success / unreachable / joint limits / collision.
        message: human-readable detail (which limits, what collides, the errors reached).
        frame: the IK frame.
        mode: the goal kind (pose / position / orientation).
        solver: "ur_analytic" or "numeric".
        candidates: solutions found before the limit and validity filters (closed form: up to
            8 analytic branches; numeric: converged attempts).
        rejected_by_limits: candidates without an equivalent inside the limits.
        rejected_by_validity: candidates within limits that validity_fn rejected.
        attempts: numerical attempts made (0 for a pure closed-form answer).
        contacts: what validity_fn reported for the rejected candidates (names, de-duplicated).
        position_error, orientation_error: residual of ``q`` [m, rad] (inf without q).
    """

    success: bool
    q: np.ndarray | None
    reason: IkStatus
    message: str = ""
    frame: str = ""
    mode: IkMode = IkMode.POSE
    solver: str = ""
    candidates: int = 0
    rejected_by_limits: int = 0
    rejected_by_validity: int = 0
    attempts: int = 0
    contacts: tuple[str, ...] = ()
    position_error: float = math.inf
    orientation_error: float = math.inf

    def __bool__(self) -> bool:
        return self.success

    def raise_for_status(self) -> np.ndarray:
        """Return ``q`` on success, else raise UnreachableError / JointLimitError /
        CollisionError (with ``contacts``) carrying the message."""
        if self.success and self.q is not None:
            return self.q
        if self.reason is IkStatus.JOINT_LIMITS:
            raise JointLimitError(self.message)
        if self.reason is IkStatus.COLLISION:
            raise CollisionError(self.message, self.contacts)
        raise UnreachableError(self.message)


@dataclass
class _Tally:
    candidates: int = 0
    rejected_by_limits: int = 0
    rejected_by_validity: int = 0
    attempts: int = 0
    contacts: list = field(default_factory=list)
    details: list = field(default_factory=list)

    def add_contacts(self, detail):
        for name in detail:
            if name not in self.contacts:
                self.contacts.append(name)

    def counts(self, result: IkResult) -> IkResult:
        """``result`` with this tally's counts and contacts."""
        return replace(result, candidates=self.candidates, rejected_by_limits=self.rejected_by_limits,
                       rejected_by_validity=self.rejected_by_validity, attempts=self.attempts,
                       contacts=tuple(self.contacts))


def _check_validity(fn: ValidityFn | None, q: np.ndarray) -> tuple[bool, tuple[str, ...]]:
    if fn is None:
        return True, ()
    out = fn(q.copy())
    detail: Any = ()
    if isinstance(out, tuple):
        ok = out[0]
        detail = out[1] if len(out) > 1 else ()
    elif hasattr(out, "valid"):
        ok = out.valid
        detail = getattr(out, "contacts", None) or getattr(out, "reason", None) or ()
    else:
        ok = out
    if detail is None:
        detail = ()
    if isinstance(detail, str):
        detail = (detail,) if detail else ()
    else:
        detail = tuple(str(d) for d in detail)
    return bool(ok), detail


class KinematicsSolver:
    """IK of one RobotModel: holds the closed-form UR solver when the robot is UR-like.

    Immutable and thread-safe; :func:`solve_ik` keeps one per RobotModel, so most callers never
    build one themselves.
    """

    def __init__(self, robot: RobotModel, use_closed_form: bool | None = None,
                 numeric_options: NumericIkOptions | None = None,
                 structure_tolerance: float = 1e-6):
        """Args:
            robot: the model.
            use_closed_form: None = use the UR closed form if the robot is UR-like; True =
                require it (UnsupportedKinematicsError otherwise); False = numeric only.
            numeric_options: default options of the numerical solver (and tolerances of both);
                None: NumericIkOptions().
            structure_tolerance: see URKinematics.
        """
        self.robot = robot
        numeric_options = numeric_options if numeric_options is not None else NumericIkOptions()
        self.options = numeric_options
        self._refine = _refine_options(numeric_options)
        self.ur: URKinematics | None = None
        self.ur_unsupported_reason = ""
        if use_closed_form is not False:
            try:
                self.ur = URKinematics(robot, structure_tolerance=structure_tolerance)
            except UnsupportedKinematicsError as exc:
                if use_closed_form:
                    raise
                self.ur_unsupported_reason = str(exc)

    # ------------------------------------------------------------------ public queries
    def solve(self, target_pose, frame: str | None = None, seed=None,
              validity_fn: ValidityFn | None = None, *, mode: IkMode | str = IkMode.POSE,
              rng: np.random.Generator | int | None = None, data: pin.Data | None = None,
              options: NumericIkOptions | None = None) -> IkResult:
        """See :func:`solve_ik`."""
        robot = self.robot
        mode = _mode(mode)
        T = check_pose(target_pose, "target_pose")
        frame = robot.end_effector_link if frame is None else frame
        fid = robot.frame_id(frame)
        seed = self._seed(seed)
        opts = self.options if options is None else options
        data = robot.workspace(data)
        target = pin.SE3(T[:3, :3], T[:3, 3])
        if mode is IkMode.POSE and self.ur is not None and self.ur.supports_frame(frame):
            return self._solve_ur(self.ur, target, T, frame, fid, seed, validity_fn, data, opts)
        return self._solve_numeric(target, frame, fid, seed, validity_fn, mode, rng, data, opts)

    def solutions(self, target_pose, frame: str | None = None, seed=None,
                  validity_fn: ValidityFn | None = None, *, max_solutions: int = 8,
                  rng: np.random.Generator | int | None = None, data: pin.Data | None = None,
                  options: NumericIkOptions | None = None) -> list[np.ndarray]:
        """Distinct valid full-pose solutions, nearest the seed first (for goal sampling).

        UR closed form: every analytic branch within limits and accepted by validity_fn. Numeric:
        the distinct solutions of up to ``options.max_attempts`` attempts, at most
        ``max_solutions``.
        """
        robot = self.robot
        T = check_pose(target_pose, "target_pose")
        frame = robot.end_effector_link if frame is None else frame
        fid = robot.frame_id(frame)
        seed = self._seed(seed)
        opts = self.options if options is None else options
        data = robot.workspace(data)
        target = pin.SE3(T[:3, :3], T[:3, 3])
        out: list[np.ndarray] = []
        if self.ur is not None and self.ur.supports_frame(frame):
            for q in self._ur_candidates(self.ur, T, frame, seed, _Tally()):
                a = solve_from(robot, q, target, fid, data, IkMode.POSE,
                               self._refine if opts is self.options else _refine_options(opts),
                               True, "analytic")
                if a.converged and _check_validity(validity_fn, a.q)[0] and \
                        not any(np.max(np.abs(a.q - o)) < 1e-6 for o in out):
                    out.append(a.q)
            return out[:max_solutions]
        rng = _rng(rng)
        for a in attempts(robot, target, fid, seed, data, rng, IkMode.POSE, opts):
            if a.converged and _check_validity(validity_fn, a.q)[0] and \
                    not any(np.max(np.abs(a.q - o)) < 1e-6 for o in out):
                out.append(a.q)
                if len(out) >= max_solutions:
                    break
        out.sort(key=lambda q: float(np.sum((q - seed) ** 2)))
        return out

    # ------------------------------------------------------------------ helpers
    def _seed(self, seed) -> np.ndarray:
        robot = self.robot
        if seed is None:
            # Middle of the limits: the neutral choice for symmetric (UR: 0) ranges.
            return 0.5 * (robot.lower + robot.upper)
        seed = robot.check_configuration(seed, "seed")
        return seed

    def _ur_candidates(self, ur: URKinematics, T: np.ndarray, frame: str, seed: np.ndarray,
                       tally: _Tally) -> list[np.ndarray]:
        """Closed-form solutions mapped to their equivalent nearest the seed within limits,
        sorted by distance to the seed."""
        robot = self.robot
        raw = ur.raw_solutions(T, frame, seed_q6=float(seed[5]))
        tally.candidates = len(raw)
        if not raw:
            return []
        shifted, ok = nearest_equivalents(np.array(raw), seed, robot.lower, robot.upper)
        tally.rejected_by_limits = int(len(raw) - np.count_nonzero(ok))
        for q in shifted[~ok]:
            text = ", ".join(str(v) for v in robot.limit_violations(q))
            if text not in tally.details and len(tally.details) < 3:
                tally.details.append(text)
        good = shifted[ok]
        order = np.argsort(np.sum((good - seed) ** 2, axis=1), kind="stable")
        return list(good[order])

    def _solve_ur(self, ur: URKinematics, target, T, frame, fid, seed, validity_fn, data, opts) -> IkResult:
        robot = self.robot
        tally = _Tally()
        cands = self._ur_candidates(ur, T, frame, seed, tally)
        # Every result of this query carries these labels; each return fills in the rest.
        base = IkResult(False, None, IkStatus.UNREACHABLE, "", frame=frame, mode=IkMode.POSE,
                        solver="ur_analytic")
        if tally.candidates == 0:
            return replace(base, message=f"pose of {frame!r} out of reach (no closed-form solution): "
                                         f"position {T[:3, 3].tolist()} in {robot.base_frame!r}")
        if not cands:
            return replace(base, reason=IkStatus.JOINT_LIMITS,
                           message=f"all {tally.candidates} closed-form solutions for {frame!r} are "
                                   f"outside the joint limits (e.g. {'; '.join(tally.details)})",
                           candidates=tally.candidates, rejected_by_limits=tally.rejected_by_limits)
        ropts = self._refine if opts is self.options else _refine_options(opts)
        for q in cands:
            a = solve_from(robot, q, target, fid, data, IkMode.POSE, ropts, True, "analytic")
            tally.attempts += 1 if a.iterations else 0
            if not a.converged:
                continue
            ok, detail = _check_validity(validity_fn, a.q)
            if not ok:
                tally.rejected_by_validity += 1
                tally.add_contacts(detail)
                continue
            return replace(tally.counts(base), success=True, q=a.q, reason=IkStatus.SUCCESS,
                           position_error=a.position_error, orientation_error=a.orientation_error)
        if tally.rejected_by_validity:
            return replace(tally.counts(base), reason=IkStatus.COLLISION,
                           message=_collision_message(frame, tally))
        # Only reachable for URDFs far from the ideal UR geometry: hand over to the numeric
        # solver, seeded as usual.
        return self._solve_numeric(target, frame, fid, seed, validity_fn, IkMode.POSE, None,
                                   data, opts)

    def _solve_numeric(self, target, frame, fid, seed, validity_fn, mode, rng, data,
                       opts) -> IkResult:
        robot = self.robot
        rng = _rng(rng)
        tally = _Tally()
        base = IkResult(False, None, IkStatus.UNREACHABLE, "", frame=frame, mode=mode, solver="numeric")
        best_err = (math.inf, math.inf)
        for a in attempts(robot, target, fid, seed, data, rng, mode, opts):
            tally.attempts += 1
            if not a.converged:
                if a.position_error + a.orientation_error < sum(best_err):
                    best_err = (a.position_error, a.orientation_error)
                continue
            tally.candidates += 1
            ok, detail = _check_validity(validity_fn, a.q)
            if not ok:
                tally.rejected_by_validity += 1
                tally.add_contacts(detail)
                continue
            return replace(tally.counts(base), success=True, q=a.q, reason=IkStatus.SUCCESS,
                           position_error=a.position_error, orientation_error=a.orientation_error)
        if tally.rejected_by_validity:
            return replace(tally.counts(base), reason=IkStatus.COLLISION,
                           message=_collision_message(frame, tally))
        probed = self._probe_without_limits(base, tally, target, fid, seed, validity_fn, rng, data, opts)
        if probed is not None:
            return probed
        if tally.rejected_by_validity:
            return replace(tally.counts(base), reason=IkStatus.COLLISION,
                           message=_collision_message(frame, tally))
        return replace(base, attempts=tally.attempts,
                       message=f"no {mode.value} solution for {frame!r} in {tally.attempts} attempts "
                               f"(smallest error reached: {best_err[0]:.3g} m, {best_err[1]:.3g} rad)")

    def _probe_without_limits(self, base: IkResult, tally: _Tally, target, fid, seed, validity_fn,
                              rng, data, opts) -> IkResult | None:
        """Nothing converged within the limits: does anything converge without them?

        A solution outside the limits makes the answer "joint limits" (not "unreachable"); one
        inside them (the constrained attempts missed it) is a success after all. None: neither.
        """
        robot = self.robot
        for a in attempts(robot, target, fid, seed, data, rng, base.mode, opts,
                          respect_limits=False, max_attempts=LIMIT_PROBE_ATTEMPTS):
            tally.attempts += 1
            if not a.converged:
                continue
            bad = robot.limit_violations(a.q)
            if bad:
                return replace(base, reason=IkStatus.JOINT_LIMITS,
                               message=f"{base.mode.value} goal of {base.frame!r} is reached only "
                                       f"outside the joint limits (e.g. {', '.join(map(str, bad))})",
                               candidates=tally.candidates + 1, attempts=tally.attempts,
                               rejected_by_limits=1)
            tally.candidates += 1
            ok, detail = _check_validity(validity_fn, a.q)
            if ok:
                return replace(base, success=True, q=a.q, reason=IkStatus.SUCCESS,
                               candidates=tally.candidates, attempts=tally.attempts,
                               position_error=a.position_error, orientation_error=a.orientation_error)
            tally.rejected_by_validity += 1
            tally.add_contacts(detail)
        return None


def _collision_message(frame: str, tally: _Tally) -> str:
    n = tally.rejected_by_validity
    what = f": in collision with {', '.join(tally.contacts)}" if tally.contacts else ""
    return f"all {n} solution(s) for {frame!r} within limits were rejected as invalid{what}"


def _refine_options(opts: NumericIkOptions) -> NumericIkOptions:
    return NumericIkOptions(max_iterations=REFINE_ITERATIONS, max_attempts=1,
                            position_tolerance=opts.position_tolerance,
                            orientation_tolerance=opts.orientation_tolerance,
                            min_damping=opts.min_damping, max_step=opts.max_step,
                            stall_iterations=REFINE_ITERATIONS)


def _rng(rng) -> np.random.Generator:
    # A fixed default seed: the same query gives the same answer (reproducible plans).
    return rng if isinstance(rng, np.random.Generator) else np.random.default_rng(
        0 if rng is None else rng)


def _mode(mode) -> IkMode:
    try:
        return IkMode(mode)
    except ValueError:
        raise InvalidInputError(f"unknown IK mode {mode!r} (known: "
                                f"{', '.join(m.value for m in IkMode)})") from None


_SOLVERS: "weakref.WeakKeyDictionary[RobotModel, KinematicsSolver]" = weakref.WeakKeyDictionary()
_SOLVERS_LOCK = threading.Lock()


def solver_for(robot: RobotModel) -> KinematicsSolver:
    """The cached default KinematicsSolver of ``robot`` (UR detection runs once per model)."""
    s = _SOLVERS.get(robot)
    if s is not None:
        return s
    with _SOLVERS_LOCK:
        s = _SOLVERS.get(robot)
        if s is None:
            s = _SOLVERS[robot] = KinematicsSolver(robot)
        return s


def solve_ik(robot: RobotModel, target_pose, frame: str | None = None, seed=None,
             validity_fn: ValidityFn | None = None, *, mode: IkMode | str = IkMode.POSE,
             rng: np.random.Generator | int | None = None, data: pin.Data | None = None,
             options: NumericIkOptions | None = None,
             solver: KinematicsSolver | None = None) -> IkResult:
    """Inverse kinematics of ``frame`` for ``target_pose``.

    Args:
        robot: the model.
        target_pose: 4x4 pose (or pin.SE3) of ``frame`` in ``robot.base_frame``. With
            ``mode="position"`` only its translation matters, with ``"orientation"`` only its
            rotation (see also solve_position_ik / solve_orientation_ik).
        frame: IK frame (default ``robot.end_effector_link``).
        seed: configuration the solution should be near (default: middle of the limits).
        validity_fn: extra filter, e.g. collision checking (see the module docstring).
        mode: "pose" (default), "position" or "orientation".
        rng: Generator (or seed) for the numerical restarts; default seed 0 (reproducible).
        data: Pinocchio workspace (default: the thread's own).
        options: numerical solver options and tolerances (default 1e-9 m / 1e-9 rad).
        solver: a specific KinematicsSolver (default: the cached one of ``robot``).

    Returns:
        IkResult: the valid solution nearest the seed (closed form: the nearest of all
        branches; numeric: the seed's attempt if it succeeds, else the first random restart
        that does), or reason unreachable / joint limits / collision.

    Raises:
        InvalidInputError: malformed pose (shape, NaN, non-orthonormal rotation), seed or mode.
        UnknownNameError: unknown frame.
    """
    s = solver if solver is not None else solver_for(robot)
    if s.robot is not robot:
        raise InvalidInputError("solve_ik: the solver was built for another RobotModel")
    return s.solve(target_pose, frame, seed, validity_fn, mode=mode, rng=rng, data=data,
                   options=options)


def solve_position_ik(robot: RobotModel, position, frame: str | None = None, seed=None,
                      validity_fn: ValidityFn | None = None, **kwargs) -> IkResult:
    """IK for the position (3-vector, base frame) of ``frame``'s origin, orientation free.
    Keyword arguments as for :func:`solve_ik`."""
    p = _vector(position, 3, "position")
    T = np.eye(4)
    T[:3, 3] = p
    return solve_ik(robot, T, frame, seed, validity_fn, mode=IkMode.POSITION, **kwargs)


def solve_orientation_ik(robot: RobotModel, orientation, frame: str | None = None, seed=None,
                         validity_fn: ValidityFn | None = None, **kwargs) -> IkResult:
    """IK for the orientation of ``frame`` (3x3 rotation matrix or unit quaternion
    [x, y, z, w], base frame), position free. Keyword arguments as for :func:`solve_ik`."""
    R = rotation_from(orientation, "orientation")
    T = np.eye(4)
    T[:3, :3] = R
    return solve_ik(robot, T, frame, seed, validity_fn, mode=IkMode.ORIENTATION, **kwargs)


def ik_solutions(robot: RobotModel, target_pose, frame: str | None = None, seed=None,
                 validity_fn: ValidityFn | None = None, **kwargs) -> list[np.ndarray]:
    """All distinct valid full-pose solutions found, nearest the seed first (see
    KinematicsSolver.solutions)."""
    return solver_for(robot).solutions(target_pose, frame, seed, validity_fn, **kwargs)


def _vector(v, n: int, name: str) -> np.ndarray:
    return finite_vector(v, n, name, error=InvalidInputError)


__all__ = ["IkMode", "IkResult", "IkStatus", "KinematicsSolver", "NumericIkOptions",
           "ValidityFn", "ik_solutions", "rotation_from", "solve_ik", "solve_orientation_ik",
           "solve_position_ik", "solver_for"]
