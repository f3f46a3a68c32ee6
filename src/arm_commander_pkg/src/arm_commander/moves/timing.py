"""Step 4 of the move pipeline (ROS-free): time-parameterize a planned path with the request's
scaling (TOPP-RA), cap the end-effector speed, and check the *timed* samples against the scene
and the constraints: the spline through the waypoints must not cut a corner into an obstacle;
if it does, the straight-segment timing (which follows the validated path exactly) is used
instead and the plan says so.

The timing is bounded by the size of the path (at most MAX_CARTESIAN_STEPS + 1 states for a
cartesian path, ``validation/planning_limits.py``) and polls the move's cancel between its stages
and while it checks the samples, so a cancelled move does not wait for a whole timing."""
from __future__ import annotations

from typing import Callable, Optional, Tuple

import numpy as np

from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode
from arm_commander.moves.resolve import MoveError
from arm_commander.planning.constraints import ConstraintChecker, PathConstraints
from arm_commander.planning.time_parameterization import TimingMethod, Trajectory, time_parameterize

__all__ = ["SAMPLE_PERIOD", "SPEED_CAP_ITERATIONS", "time_path", "peak_speed", "first_invalid_sample"]

C = CommanderErrorCode

#: Sample period of the trajectories sent to the robot [s].
SAMPLE_PERIOD = 0.01
#: Iterations of the end-effector speed cap (each retimes with a smaller velocity scaling).
SPEED_CAP_ITERATIONS = 6
#: The cancel is polled every this many samples of a sample loop.
CANCEL_POLL_SAMPLES = 32

Cancelled = Optional[Callable[[], bool]]


def _check_cancel(cancelled: Cancelled) -> None:
    if cancelled is not None and cancelled():
        raise MoveError(C.CANCELLED, "cancelled while timing the path")


def time_path(robot, path: np.ndarray, request: MoveRequest, link: str,
              first_invalid: Callable[[Trajectory], Optional[str]], *,
              cancelled: Cancelled = None) -> Tuple[Trajectory, str]:
    """The timed trajectory of ``path`` and a note for the plan ("" or why the straight-segment
    timing was used). ``first_invalid(traj)``: what makes its first invalid sample invalid
    (None when all are valid). MoveError PLANNING_FAILED / COLLISION when no timing works,
    CANCELLED once ``cancelled()`` is true (polled between the stages)."""
    vs, acc = float(request.velocity_scaling), float(request.acceleration_scaling)
    try:
        traj = _capped(robot, time_parameterize(robot, path, vs, acc, sample_period=SAMPLE_PERIOD),
                       path, request, link, TimingMethod.AUTO, cancelled)
        _check_cancel(cancelled)
        bad = first_invalid(traj)
        if bad is None:
            return traj, ""
        _check_cancel(cancelled)
        exact = _capped(robot, time_parameterize(robot, path, vs, acc, method=TimingMethod.TRAPEZOIDAL,
                                                 sample_period=SAMPLE_PERIOD),
                        path, request, link, TimingMethod.TRAPEZOIDAL, cancelled)
    except MoveError:
        raise
    except Exception as exc:
        raise MoveError(C.PLANNING_FAILED, f"time parameterization failed: {exc}") from None
    _check_cancel(cancelled)
    bad2 = first_invalid(exact)
    if bad2 is not None:
        raise MoveError(C.COLLISION, f"the timed trajectory leaves the valid path: {bad2}")
    return exact, f"spline timing would leave the valid path ({bad}); straight-segment timing used"


def _capped(robot, traj: Trajectory, path, request: MoveRequest, link: str, method: TimingMethod,
            cancelled: Cancelled = None) -> Trajectory:
    """``traj`` retimed until ``link`` stays below the request's max_cartesian_speed."""
    cap = request.max_cartesian_speed
    if cap is None:
        return traj
    vs, acc = float(request.velocity_scaling), float(request.acceleration_scaling)
    for _ in range(SPEED_CAP_ITERATIONS):
        _check_cancel(cancelled)
        peak = peak_speed(robot, traj, link)
        if peak <= cap * (1 + 1e-3):
            return traj
        factor = 0.98 * cap / peak
        vs, acc = max(1e-4, vs * factor), max(1e-6, acc * factor * factor)
        traj = time_parameterize(robot, path, vs, acc, method=method, sample_period=SAMPLE_PERIOD)
    peak = peak_speed(robot, traj, link)
    if peak > cap * 1.05:
        raise MoveError(C.PLANNING_FAILED, f"cannot keep {link} below max_cartesian_speed {cap} m/s "
                        f"(peak {peak:.3f} m/s)")
    return traj


def peak_speed(robot, traj: Trajectory, link: str) -> float:
    """The largest linear speed of ``link`` over the samples of ``traj`` [m/s]."""
    data = robot.new_data()
    peak = 0.0
    for qk, vk in zip(traj.positions, traj.velocities, strict=True):
        J = robot.jacobian(qk, link, data)
        peak = max(peak, float(np.linalg.norm(J[:3] @ vk)))
    return peak


def first_invalid_sample(robot, scene, traj: Trajectory, constraints: PathConstraints, *,
                         cancelled: Cancelled = None) -> Optional[str]:
    """What makes the first invalid timed sample invalid (None when all are valid); the caller
    holds the scene's lock. MoveError CANCELLED once ``cancelled()`` is true."""
    checker = ConstraintChecker(robot, constraints)
    data = robot.new_data()
    for k, (t, qk) in enumerate(zip(traj.times, traj.positions, strict=True)):
        if k % CANCEL_POLL_SAMPLES == 0:
            _check_cancel(cancelled)
        qk = np.clip(qk, robot.lower, robot.upper)
        if scene.in_collision(qk):
            return f"t = {t:.2f} s: " + scene.is_state_valid(qk).describe()
        if not checker.empty and not checker.satisfied(qk, data):
            # A spline between states on the edge of a tolerance band may graze it.
            return f"t = {t:.2f} s: " + "; ".join(checker.violations(qk))
    return None
