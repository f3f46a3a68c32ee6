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
solver of ik_numeric (seed first, then random restarts). Inputs are validated once, at this
API; the closed-form path after that runs on plain floats (ik_fast), since at ~50 us a query
numpy's per-call overhead on tiny arrays was most of its cost. Results: ik_result.

A ``validity_fn(q)`` returns ``True``/``False``, or ``(valid, detail)`` where detail is a string
or a sequence of names (e.g. the colliding bodies), or an object with ``valid`` and
``contacts``/``reason`` attributes.
"""
from __future__ import annotations

import math
import threading
import weakref
from dataclasses import replace

import numpy as np
import pinocchio as pin

from arm_commander.planning.errors import InvalidInputError, UnsupportedKinematicsError
from arm_commander.planning.ik_fast import pose_errors, quick_pose, quick_vector, ranked_candidates
from arm_commander.planning.ik_numeric import (
    IkMode,
    NumericIkAttempt,
    NumericIkOptions,
    attempts,
    rotation_from,
    solve_from,
)
from arm_commander.planning.ik_result import (
    IkResult,
    IkStatus,
    Tally,
    ValidityFn,
    check_validity,
    collision_message,
)
from arm_commander.planning.ik_ur import URKinematics, nearest_equivalents
from arm_commander.planning.robot_model import RobotModel, check_pose
from arm_commander.validation.checks import finite_vector

#: Newton iterations allowed to polish a closed-form solution (it is exact for a nominal UR, so
#: this matters only for URDFs that deviate slightly from the ideal UR geometry).
REFINE_ITERATIONS = 10

#: Unconstrained attempts made after the numerical solver failed within limits, to tell
#: "joint limits" from "unreachable".
LIMIT_PROBE_ATTEMPTS = 8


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
        self._lower, self._upper = robot.lower.tolist(), robot.upper.tolist()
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
        # Validated once here; nothing below re-checks (the closed form is the hot path).
        robot = self.robot
        if mode is not IkMode.POSE:
            mode = _mode(mode)
        T = _target(target_pose)
        frame = robot.end_effector_link if frame is None else frame
        fid = robot.frame_id(frame)
        seed = self._seed(seed)
        opts = self.options if options is None else options
        data = robot.workspace(data)
        if mode is IkMode.POSE and self.ur is not None and self.ur.supports_frame(frame):
            return self._solve_ur(self.ur, T, frame, fid, seed, validity_fn, data, opts)
        return self._solve_numeric(_se3(T), frame, fid, seed, validity_fn, mode, rng, data, opts)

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
        T = _target(target_pose)
        frame = robot.end_effector_link if frame is None else frame
        fid = robot.frame_id(frame)
        seed = self._seed(seed)
        opts = self.options if options is None else options
        data = robot.workspace(data)
        out: list[np.ndarray] = []
        if self.ur is not None and self.ur.supports_frame(frame):
            rows = T.tolist()
            target = _LazySE3(T)
            for q in self._ur_candidates(self.ur, T, frame, seed, Tally()):
                a = self._closed_form(q, rows, target, fid, data, opts)
                if a.converged and check_validity(validity_fn, a.q)[0] and \
                        not any(np.max(np.abs(a.q - o)) < 1e-6 for o in out):
                    out.append(a.q)
            return out[:max_solutions]
        target = _se3(T)
        rng = _rng(rng)
        for a in attempts(robot, target, fid, seed, data, rng, IkMode.POSE, opts):
            if a.converged and check_validity(validity_fn, a.q)[0] and \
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
        quick = quick_vector(seed, robot.nq)
        return quick if quick is not None else robot.check_configuration(seed, "seed")

    def _ur_candidates(self, ur: URKinematics, T: np.ndarray, frame: str, seed: np.ndarray,
                       tally: Tally) -> list[list[float]]:
        """Closed-form solutions mapped to their equivalent nearest the seed within limits,
        sorted by distance to the seed (plain float lists: see ik_fast)."""
        seed_l = seed.tolist()
        raw = ur.solve_dh(ur.dh_target(T, frame), seed_l[5])
        tally.candidates = len(raw)
        if not raw:
            return []
        good, rejected = ranked_candidates(raw, seed_l, self._lower, self._upper)
        tally.rejected_by_limits = len(rejected)
        if rejected and not good:  # the limits named in the message (rare: skip otherwise)
            robot = self.robot
            shifted, _ = nearest_equivalents(np.array([raw[i] for i in rejected]), seed,
                                             robot.lower, robot.upper)
            for q in shifted:
                text = ", ".join(str(v) for v in robot.limit_violations(q))
                if text not in tally.details and len(tally.details) < 3:
                    tally.details.append(text)
        return good

    def _closed_form(self, q: list[float], rows: list, target: _LazySE3, fid: int, data: pin.Data,
                     opts: NumericIkOptions) -> NumericIkAttempt:
        """A closed-form candidate checked by FK; refined by Newton steps only if it misses the
        tolerances (URDFs off the ideal UR geometry)."""
        robot = self.robot
        qa = np.array(q)
        pos_err, rot_err = pose_errors(robot.model, data, qa, fid, rows)
        if pos_err <= opts.position_tolerance and rot_err <= opts.orientation_tolerance:
            return NumericIkAttempt(qa, True, pos_err, rot_err, 0, "analytic")
        ropts = self._refine if opts is self.options else _refine_options(opts)
        return solve_from(robot, qa, target.get(), fid, data, IkMode.POSE, ropts, True, "analytic")

    def _solve_ur(self, ur: URKinematics, T, frame, fid, seed, validity_fn, data, opts) -> IkResult:
        tally = Tally()
        cands = self._ur_candidates(ur, T, frame, seed, tally)
        rows = T.tolist()
        target = _LazySE3(T)
        for q in cands:
            a = self._closed_form(q, rows, target, fid, data, opts)
            tally.attempts += 1 if a.iterations else 0
            if not a.converged:
                continue
            ok, detail = check_validity(validity_fn, a.q)
            if not ok:
                tally.rejected_by_validity += 1
                tally.add_contacts(detail)
                continue
            # Built directly (not by replace() of a base result): the common return of the hot path.
            return IkResult(True, a.q, IkStatus.SUCCESS, "", frame, IkMode.POSE, "ur_analytic",
                            tally.candidates, tally.rejected_by_limits, tally.rejected_by_validity,
                            tally.attempts, tuple(tally.contacts), a.position_error,
                            a.orientation_error)
        # Every failure of this query carries these labels; each return fills in the rest.
        base = IkResult(False, None, IkStatus.UNREACHABLE, "", frame=frame, mode=IkMode.POSE,
                        solver="ur_analytic")
        if tally.candidates == 0:
            return replace(base, message=f"pose of {frame!r} out of reach (no closed-form solution): "
                                         f"position {T[:3, 3].tolist()} in {self.robot.base_frame!r}")
        if not cands:
            return replace(base, reason=IkStatus.JOINT_LIMITS,
                           message=f"all {tally.candidates} closed-form solutions for {frame!r} are "
                                   f"outside the joint limits (e.g. {'; '.join(tally.details)})",
                           candidates=tally.candidates, rejected_by_limits=tally.rejected_by_limits)
        if tally.rejected_by_validity:
            return replace(tally.counts(base), reason=IkStatus.COLLISION,
                           message=collision_message(frame, tally))
        # Only reachable for URDFs far from the ideal UR geometry: hand over to the numeric
        # solver, seeded as usual.
        return self._solve_numeric(target.get(), frame, fid, seed, validity_fn, IkMode.POSE, None,
                                   data, opts)

    def _solve_numeric(self, target, frame, fid, seed, validity_fn, mode, rng, data,
                       opts) -> IkResult:
        robot = self.robot
        rng = _rng(rng)
        tally = Tally()
        base = IkResult(False, None, IkStatus.UNREACHABLE, "", frame=frame, mode=mode, solver="numeric")
        best_err = (math.inf, math.inf)
        for a in attempts(robot, target, fid, seed, data, rng, mode, opts):
            tally.attempts += 1
            if not a.converged:
                if a.position_error + a.orientation_error < sum(best_err):
                    best_err = (a.position_error, a.orientation_error)
                continue
            tally.candidates += 1
            ok, detail = check_validity(validity_fn, a.q)
            if not ok:
                tally.rejected_by_validity += 1
                tally.add_contacts(detail)
                continue
            return replace(tally.counts(base), success=True, q=a.q, reason=IkStatus.SUCCESS,
                           position_error=a.position_error, orientation_error=a.orientation_error)
        if tally.rejected_by_validity:
            return replace(tally.counts(base), reason=IkStatus.COLLISION,
                           message=collision_message(frame, tally))
        probed = self._probe_without_limits(base, tally, target, fid, seed, validity_fn, rng, data, opts)
        if probed is not None:
            return probed
        if tally.rejected_by_validity:
            return replace(tally.counts(base), reason=IkStatus.COLLISION,
                           message=collision_message(frame, tally))
        return replace(base, attempts=tally.attempts,
                       message=f"no {mode.value} solution for {frame!r} in {tally.attempts} attempts "
                               f"(smallest error reached: {best_err[0]:.3g} m, {best_err[1]:.3g} rad)")

    def _probe_without_limits(self, base: IkResult, tally: Tally, target, fid, seed, validity_fn,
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
            ok, detail = check_validity(validity_fn, a.q)
            if ok:
                return replace(base, success=True, q=a.q, reason=IkStatus.SUCCESS,
                               candidates=tally.candidates, attempts=tally.attempts,
                               position_error=a.position_error, orientation_error=a.orientation_error)
            tally.rejected_by_validity += 1
            tally.add_contacts(detail)
        return None


def _refine_options(opts: NumericIkOptions) -> NumericIkOptions:
    return NumericIkOptions(max_iterations=REFINE_ITERATIONS, max_attempts=1,
                            position_tolerance=opts.position_tolerance,
                            orientation_tolerance=opts.orientation_tolerance,
                            min_damping=opts.min_damping, max_step=opts.max_step,
                            stall_iterations=REFINE_ITERATIONS)


def _target(target_pose) -> np.ndarray:
    """The validated target: the caller's array as is when it passes the quick scalar checks
    (never modified here), else check_pose's copy (or its error)."""
    T = quick_pose(target_pose)
    return T if T is not None else check_pose(target_pose, "target_pose")


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(T[:3, :3], T[:3, 3])


class _LazySE3:
    """The target as a pin.SE3, built only when a refinement or the numeric solver needs it."""

    __slots__ = ("_T", "_se3")

    def __init__(self, T: np.ndarray):
        self._T, self._se3 = T, None

    def get(self) -> pin.SE3:
        if self._se3 is None:
            self._se3 = _se3(self._T)
        return self._se3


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
