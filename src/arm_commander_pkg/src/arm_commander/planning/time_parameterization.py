"""Time parameterization of joint-space paths within velocity and acceleration limits.

:func:`time_parameterize` turns waypoints (e.g. a planner's path) into a :class:`Trajectory`
that a FollowJointTrajectory action accepts: points every ``sample_period`` seconds (and at the
end), the first at t = 0 equal to the start, the last at rest on the goal, strictly increasing
times, positions / velocities / accelerations per point.

Methods (``TimingMethod``):
    * ``toppra``: a cubic spline through the waypoints (parameter: cumulative joint-space chord
      length), parameterized close to time-optimally by TOPP-RA (toppra) under
      JointVelocityConstraint + JointAccelerationConstraint, on a grid sized by the path's
      length and turning (:mod:`.toppra_path`). The result is checked on all
      samples and on every TOPP-RA gridpoint; if the discretisation overshoots a limit by a
      hair, time is stretched uniformly by the smallest factor that restores it.
    * ``trapezoidal``: straight segments between the waypoints, each with a synchronized
      trapezoidal (or triangular) profile that stops at every waypoint. Slower but cannot fail
      and never leaves the piecewise-linear path; the fallback of ``auto``.
    * ``single point``: a path that is one configuration (after removing duplicates).

``auto`` (the default) tries toppra and falls back to trapezoidal when toppra fails, when the
spline leaves the joint position limits, or when its limits check fails; the Trajectory says
which method was used and why (``fallback_reason``).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Sequence, TypedDict

import numpy as np

from arm_commander.planning.errors import InvalidInputError, TrajectoryError
from arm_commander.planning.robot_model import RobotModel
from arm_commander.planning.toppra_path import ConstAccelProfile, SplinePath, constraints, gridpoints
from arm_commander.validation.checks import finite_matrix, finite_vector, is_number, is_sequence

#: Consecutive waypoints closer than this (max-abs over joints) are merged.
DUPLICATE_TOLERANCE = 1e-9

#: Waypoints may exceed the position limits by this much (rounding of planner output).
POSITION_LIMIT_TOLERANCE = 1e-9

#: Relative slack in the limit checks (floating point at the switching instants).
LIMIT_CHECK_SLACK = 1e-6


_log = logging.getLogger(__name__)


class TimingMethod(str, Enum):
    """Which method produced a Trajectory (or which one to use)."""

    AUTO = "auto"
    TOPPRA = "toppra"
    TRAPEZOIDAL = "trapezoidal"
    SINGLE_POINT = "single point"


@dataclass(frozen=True)
class Trajectory:
    """A time-parameterized joint trajectory (FollowJointTrajectory-ready samples).

    Attributes:
        joint_names: joint order of the columns.
        times: (N,) strictly increasing, times[0] == 0 [s].
        positions, velocities, accelerations: (N, n) arrays.
        method: the TimingMethod that produced it.
        fallback_reason: why toppra was not used under ``auto`` ("" otherwise).
        velocity_scaling, acceleration_scaling: the factors it was computed with.
        time_stretch: uniform time-scaling factor applied after TOPP-RA to honour the limits
            exactly (1.0 when none was needed).
        effort_stretch: how many times slower than the limits allow it was timed to stay within
            the joints' effort limits (:mod:`.effort_limits`; 1.0 when it did not need to be).
    """

    joint_names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    method: TimingMethod
    fallback_reason: str = ""
    velocity_scaling: float = 1.0
    acceleration_scaling: float = 1.0
    time_stretch: float = 1.0
    effort_stretch: float = 1.0
    waypoint_times: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self):
        n, N = len(self.joint_names), len(self.times)
        for name in ("times", "positions", "velocities", "accelerations", "waypoint_times"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if N < 1 or self.times.ndim != 1:
            raise InvalidInputError(f"Trajectory: times must be a non-empty vector, got "
                                    f"shape {self.times.shape}")
        for name in ("positions", "velocities", "accelerations"):
            if getattr(self, name).shape != (N, n):
                raise InvalidInputError(f"Trajectory: {name} must have shape {(N, n)}, got "
                                        f"{getattr(self, name).shape}")
        if self.times[0] != 0.0 or (N > 1 and np.any(np.diff(self.times) <= 0)):
            raise InvalidInputError("Trajectory: times must start at 0 and strictly increase")

    @property
    def duration(self) -> float:
        """Time of the last point [s]."""
        return float(self.times[-1])

    @property
    def start(self) -> np.ndarray:
        return self.positions[0]

    @property
    def goal(self) -> np.ndarray:
        return self.positions[-1]

    def __len__(self) -> int:
        return len(self.times)

    def points(self):
        """(time_from_start, positions, velocities, accelerations) per point, in order: the
        fields of a trajectory_msgs/JointTrajectoryPoint."""
        for i in range(len(self.times)):
            yield (float(self.times[i]), self.positions[i].tolist(),
                   self.velocities[i].tolist(), self.accelerations[i].tolist())

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration) at time t, by quintic Hermite interpolation of
        the neighbouring points (what a trajectory controller does); clamped to [0, duration]."""
        t = float(t)
        if not math.isfinite(t):
            raise InvalidInputError(f"Trajectory.sample: t = {t} is not finite")
        ts = self.times
        if t <= 0.0 or len(ts) == 1:
            i = 0 if t <= 0.0 else len(ts) - 1
            return self.positions[i].copy(), self.velocities[i].copy(), self.accelerations[i].copy()
        if t >= ts[-1]:
            return (self.positions[-1].copy(), self.velocities[-1].copy(),
                    self.accelerations[-1].copy())
        k = int(np.searchsorted(ts, t, side="right")) - 1
        h = ts[k + 1] - ts[k]
        return _quintic(self.positions[k], self.velocities[k], self.accelerations[k],
                        self.positions[k + 1], self.velocities[k + 1], self.accelerations[k + 1],
                        h, t - ts[k])


def _quintic(p0, v0, a0, p1, v1, a1, h, tau):
    """Quintic Hermite interpolation on [0, h] evaluated at tau (values, 1st, 2nd derivative)."""
    # Coefficients of p(x) = c0 + c1 x + ... + c5 x^5 matching (p, v, a) at both ends.
    c0, c1, c2 = p0, v0, 0.5 * a0
    d = p1 - (c0 + c1 * h + c2 * h * h)
    dv = v1 - (c1 + 2 * c2 * h)
    da = a1 - 2 * c2
    h2, h3 = h * h, h * h * h
    c3 = (10 * d - 4 * dv * h + 0.5 * da * h2) / h3
    c4 = (-15 * d + 7 * dv * h - da * h2) / (h3 * h)
    c5 = (6 * d - 3 * dv * h + 0.5 * da * h2) / (h3 * h2)
    x = tau
    p = c0 + x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * c5))))
    v = c1 + x * (2 * c2 + x * (3 * c3 + x * (4 * c4 + x * 5 * c5)))
    a = 2 * c2 + x * (6 * c3 + x * (12 * c4 + x * 20 * c5))
    return p, v, a


# ---------------------------------------------------------------------- input handling
def _check_scaling(value, name: str) -> float:
    if not is_number(value):
        raise InvalidInputError(f"{name} must be a number in (0, 1], got {value!r}")
    s = float(value)
    if not (math.isfinite(s) and 0.0 < s <= 1.0):
        raise InvalidInputError(f"{name} must be in (0, 1], got {value!r}")
    return s


def _check_limits(limits, n: int, name: str) -> np.ndarray:
    arr = finite_vector(np.reshape(limits, -1) if isinstance(limits, np.ndarray) else limits, n, name,
                        error=InvalidInputError)
    if not np.all(arr > 0):
        raise InvalidInputError(f"{name}: every limit must be finite and > 0: {arr.tolist()}")
    return arr


class _Scaling(TypedDict):
    """The scaling factors every Trajectory of one call records."""

    velocity_scaling: float
    acceleration_scaling: float


def _check_path(path, n: int) -> np.ndarray:
    """The waypoints as an (m, n) array with m >= 1; one configuration (n numbers) is one waypoint."""
    if (isinstance(path, np.ndarray) and path.ndim == 1) or \
            (is_sequence(path) and len(path) == n and all(is_number(v) for v in path)):
        path = [path]
    return finite_matrix(path, (None, n), "path", error=InvalidInputError, min_rows=1,
                         labels=("waypoint", "joint"))


def remove_duplicates(path: np.ndarray, tol: float = DUPLICATE_TOLERANCE) -> np.ndarray:
    """The waypoints without consecutive repeats (within ``tol``, max-abs over joints)."""
    keep = [0]
    for i in range(1, len(path)):
        if np.max(np.abs(path[i] - path[keep[-1]])) > tol:
            keep.append(i)
    if len(keep) > 1 and keep[-1] != len(path) - 1:
        keep[-1] = len(path) - 1  # the goal is exact even when it merged with a near-duplicate
    return path[keep]


def _sample_times(duration: float, period: float, must: Sequence[float] | np.ndarray = ()) -> np.ndarray:
    n = max(1, int(math.ceil(duration / period - 1e-9)))
    ts = np.linspace(0.0, duration, n + 1)
    if len(must):
        ts = np.union1d(ts, np.asarray(must, dtype=float))
        # Drop samples that would make a tiny interval next to a mandatory one.
        keep = np.concatenate(([True], np.diff(ts) > 1e-6 * max(period, 1e-9)))
        ts = ts[keep]
        ts[-1] = duration
    return ts


def preload() -> None:
    """Import TOPP-RA now (it takes seconds, up to 15 s on a loaded machine): a move group calls
    this in a background thread at start, so the first move's timing does not pay for it while a
    cancel waits."""
    import toppra  # noqa: F401
    import toppra.algorithm  # noqa: F401
    import toppra.constraint  # noqa: F401


# ---------------------------------------------------------------------- main entry points
def time_parameterize(robot: RobotModel, path, velocity_scaling: float = 1.0,
                      acceleration_scaling: float = 1.0, *,
                      method: TimingMethod | str = TimingMethod.AUTO,
                      sample_period: float = 0.01) -> Trajectory:
    """Time-parameterize ``path`` (m x nq waypoints) within ``robot``'s velocity and
    acceleration limits times the scaling factors (0 < s <= 1), and within its effort limits
    (slower where the torques need it: ``effort_stretch``).

    Raises:
        InvalidInputError: wrong shape, NaN, a waypoint outside the joint position limits,
            scaling outside (0, 1], bad sample_period.
        TrajectoryError: the requested method failed (``auto`` only raises if the trapezoidal
            fallback fails too, which it does not for valid input).
    """
    from arm_commander.planning.effort_limits import within_effort

    def timed(vs, acc):
        return parameterize_path(path, robot.velocity_limits, robot.acceleration_limits, robot.joint_names, vs, acc,
                                 method=method, sample_period=sample_period, position_limits=(robot.lower, robot.upper))
    # Within the effort limits too: what the joints' motors (and the simulator's) can drive.
    return within_effort(robot, timed(velocity_scaling, acceleration_scaling), timed)


def parameterize_path(path, velocity_limits, acceleration_limits, joint_names: Sequence[str],
                      velocity_scaling: float = 1.0, acceleration_scaling: float = 1.0, *,
                      method: TimingMethod | str = TimingMethod.AUTO,
                      sample_period: float = 0.01,
                      position_limits: tuple[np.ndarray, np.ndarray] | None = None
                      ) -> Trajectory:
    """Like :func:`time_parameterize` with explicit limits (one value per joint, > 0).

    ``position_limits`` (lower, upper), when given, must contain the whole timed path: a spline
    that overshoots them makes ``auto`` fall back to the straight-segment method.
    """
    joint_names = tuple(joint_names)
    n = len(joint_names)
    vs = _check_scaling(velocity_scaling, "velocity_scaling")
    as_ = _check_scaling(acceleration_scaling, "acceleration_scaling")
    vmax = _check_limits(velocity_limits, n, "velocity_limits") * vs
    amax = _check_limits(acceleration_limits, n, "acceleration_limits") * as_
    try:
        period = float(sample_period)
    except (TypeError, ValueError):
        period = math.nan
    if not (math.isfinite(period) and period > 0):
        raise InvalidInputError(f"sample_period must be finite and > 0, got {sample_period!r}")
    try:
        method = TimingMethod(method)
    except ValueError:
        raise InvalidInputError(f"unknown timing method {method!r} (known: "
                                f"{', '.join(m.value for m in TimingMethod)})") from None
    waypoints = remove_duplicates(_check_path(path, n))
    if position_limits is not None:
        lo, hi = (np.asarray(x, dtype=float) for x in position_limits)
        bad = np.argwhere((waypoints < lo - POSITION_LIMIT_TOLERANCE) |
                          (waypoints > hi + POSITION_LIMIT_TOLERANCE))
        if len(bad):
            i, j = bad[0]
            raise InvalidInputError(
                f"path: waypoint {i} {joint_names[j]}={waypoints[i, j]:.6g} is outside the "
                f"joint limits [{lo[j]:.6g}, {hi[j]:.6g}]")
    common = _Scaling(velocity_scaling=vs, acceleration_scaling=as_)
    if len(waypoints) == 1:
        z = np.zeros((1, n))
        return Trajectory(joint_names, np.zeros(1), waypoints.copy(), z, z.copy(),
                          TimingMethod.SINGLE_POINT, waypoint_times=np.zeros(1), **common)
    if method is TimingMethod.TRAPEZOIDAL:
        return _trapezoidal(waypoints, vmax, amax, joint_names, period, common, "")
    try:
        return _toppra(waypoints, vmax, amax, joint_names, period, common, position_limits)
    except TrajectoryError as exc:
        if method is TimingMethod.TOPPRA:
            raise
        _log.info("toppra failed (%s); using trapezoidal segments", exc)
        return _trapezoidal(waypoints, vmax, amax, joint_names, period, common, str(exc))


def retime(trajectory_or_path, robot: RobotModel, velocity_scaling: float = 1.0,
           acceleration_scaling: float = 1.0, **kwargs) -> Trajectory:
    """Robust retiming of a path or of an existing Trajectory's positions (e.g. with new
    scaling factors): toppra first, trapezoidal segments if it fails (``method`` of the result
    says which). Keyword arguments as for :func:`time_parameterize`."""
    path = trajectory_or_path.positions if isinstance(trajectory_or_path, Trajectory) \
        else trajectory_or_path
    kwargs.setdefault("method", TimingMethod.AUTO)
    return time_parameterize(robot, path, velocity_scaling, acceleration_scaling, **kwargs)


# ---------------------------------------------------------------------- TOPP-RA
def _toppra(waypoints, vmax, amax, joint_names, period, common: _Scaling, position_limits) -> Trajectory:
    import toppra.algorithm as algo

    path = SplinePath.through(waypoints)
    L = path.length
    grid = gridpoints(path)
    try:
        instance = algo.TOPPRA(constraints(vmax, amax), path, gridpoints=grid)
        # Only the path velocities at the gridpoints are used (ConstAccelProfile), so toppra's
        # own output trajectory (compute_trajectory) is not built.
        instance.compute_parameterization(0.0, 0.0)
    except Exception as exc:  # toppra raises assorted errors on degenerate input
        raise TrajectoryError(f"toppra raised {type(exc).__name__}: {exc}") from exc
    if instance.problem_data.return_code != algo.ParameterizationReturnCode.Ok:
        raise TrajectoryError(f"toppra found no parameterization "
                              f"(return code {instance.problem_data.return_code})")
    ss = np.asarray(instance.problem_data.gridpoints, dtype=float)
    sd = np.asarray(instance.problem_data.sd_vec, dtype=float)
    if not (np.all(np.isfinite(sd)) and np.all(sd >= -1e-12)):
        raise TrajectoryError("toppra returned a non-finite or negative path velocity")
    sd = np.maximum(sd, 0.0)
    profile = ConstAccelProfile(ss, sd)
    if not math.isfinite(profile.duration) or profile.duration <= 0:
        raise TrajectoryError(f"toppra returned a degenerate duration {profile.duration}")

    # Limits check at the samples, the gridpoints and the midpoints between gridpoints; stretch
    # time uniformly if the discretisation overshoots (velocity ~ 1/k, acceleration ~ 1/k^2).
    check_t = np.union1d(profile.ts, 0.5 * (profile.ts[1:] + profile.ts[:-1]))
    _, qd, qdd = profile.evaluate(path, check_t)
    rv = float(np.max(np.abs(qd) / vmax))
    ra = float(np.max(np.abs(qdd) / amax))
    stretch = max(1.0, rv, math.sqrt(ra))
    if stretch > 1.0 + 1e-12:
        stretch *= 1.0 + LIMIT_CHECK_SLACK
    duration = profile.duration * stretch
    knot_times = profile.time_at(path.knots) * stretch
    ts = _sample_times(duration, period, knot_times)
    q, qd, qdd = profile.evaluate(path, ts / stretch)
    qd /= stretch
    qdd /= stretch * stretch
    q[0], q[-1] = waypoints[0], waypoints[-1]
    qd[0] = 0.0
    qd[-1] = 0.0
    if position_limits is not None:
        lo, hi = (np.asarray(x, dtype=float) for x in position_limits)
        dense_q = path(np.linspace(0.0, L, max(200, 20 * len(waypoints))))
        below = np.max(lo - dense_q)
        above = np.max(dense_q - hi)
        if max(below, above) > 1e-9:
            raise TrajectoryError(f"the spline through the waypoints leaves the joint position "
                                  f"limits by {max(below, above):.3g}")
    return Trajectory(tuple(joint_names), ts, q, qd, qdd, TimingMethod.TOPPRA,
                      time_stretch=stretch, waypoint_times=knot_times, **common)


# ---------------------------------------------------------------------- trapezoidal segments
def trapezoid_duration(distance: np.ndarray, vmax: np.ndarray, amax: np.ndarray
                       ) -> tuple[float, float, float]:
    """Minimum-time rest-to-rest straight-line motion over joint displacement ``distance``
    with all joints synchronized: (duration, peak path speed V, path acceleration A), for the
    path parameter u in [0, 1]."""
    d = np.abs(distance)
    moving = d > 0
    V = float(np.min(vmax[moving] / d[moving]))
    A = float(np.min(amax[moving] / d[moving]))
    if V * V / A >= 1.0:  # triangular: the top speed is never reached
        ta_ = math.sqrt(1.0 / A)
        return 2.0 * ta_, A * ta_, A
    return 1.0 / V + V / A, V, A


def _trapezoidal(waypoints, vmax, amax, joint_names, period, common: _Scaling, reason) -> Trajectory:
    segs = []
    t0 = 0.0
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=False):
        T, V, A = trapezoid_duration(b - a, vmax, amax)
        segs.append((t0, T, V, A, a, b - a))
        t0 += T
    knot_times = np.array([s[0] for s in segs] + [t0])
    ts = _sample_times(t0, period, knot_times)
    q = np.empty((len(ts), len(joint_names)))
    qd = np.empty_like(q)
    qdd = np.empty_like(q)
    k = np.clip(np.searchsorted(knot_times, ts, side="right") - 1, 0, len(segs) - 1)
    for i, (t, seg) in enumerate(zip(ts, k, strict=False)):
        start, T, V, A, a, delta = segs[seg]
        u, ud, udd = _trapezoid_eval(t - start, T, V, A)
        q[i], qd[i], qdd[i] = a + u * delta, ud * delta, udd * delta
    q[-1], qd[-1] = waypoints[-1], 0.0
    return Trajectory(tuple(joint_names), ts, q, qd, qdd, TimingMethod.TRAPEZOIDAL,
                      fallback_reason=reason, waypoint_times=knot_times, **common)


def _trapezoid_eval(t: float, T: float, V: float, A: float) -> tuple[float, float, float]:
    """u, du/dt, d2u/dt2 of the trapezoid on [0, T] (right-continuous acceleration, except at
    T where the deceleration is reported)."""
    ta_ = V / A
    t = min(max(t, 0.0), T)
    if t < ta_:
        return 0.5 * A * t * t, A * t, A
    if t <= T - ta_ and T - ta_ > ta_:
        return 0.5 * A * ta_ * ta_ + V * (t - ta_), V, 0.0
    r = T - t
    return 1.0 - 0.5 * A * r * r, A * r, -A
