"""Checks of a commanded joint trajectory before anything moves.

`check_trajectory` (any thread: it reads only the limits) refuses, with the control_msgs error
code and a message naming the bad value (cut by short_repr): more than MAX_TRAJECTORY_POINTS
points or MAX_JOINT_NAMES names; unknown / missing / duplicate joint names (INVALID_JOINTS); no points, points of
inconsistent lengths, non-finite numbers, times not strictly increasing, positions outside the
joint limits, velocities above the velocity limits (INVALID_GOAL). `in_sim_time` (cheap, the
simulation thread) refuses a trajectory that ends before the current time (OLD_HEADER_TIMESTAMP)
and returns the points with absolute (sim) times, dropping points that lie in the past, as
ros_control's joint_trajectory_controller does. `validate_trajectory` is both in one call.
"""
from __future__ import annotations

import itertools
from collections import Counter
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from arm_commander.sim.joint_limits import JointLimits
from arm_commander.sim.trajectory import ErrorCode, InvalidGoal, TrajectoryCommand, TrajectoryPoint, TrajectoryRejected
from arm_commander.validation.checks import finite_float, short_repr

# Numbers at a limit up to rounding (planners emit values exactly at the limit) are accepted.
LIMIT_EPSILON = 1e-9

#: Most points of one trajectory (goal or streamed command), refused before any conversion.
#: The commander samples its trajectories every 10 ms, so 20,000 points are 200 s of motion,
#: ten times the longest move of a cell; checking and interpolating them costs about 2 s of
#: the goal's thread (about 0.1 ms a point in Python), never the control loop's time.
#: ur_robot_driver has no such bound; real controllers do (a robot controller's buffer).
MAX_TRAJECTORY_POINTS = 20000
#: Most joint names of one trajectory (the driver controls a handful).
MAX_JOINT_NAMES = 64


@dataclass(frozen=True)
class CheckedTrajectory:
    """A trajectory that passed the checks independent of the time, in the driver's joint order:
    `times` from start (m,), strictly increasing from >= 0; positions (m, n); velocities and
    accelerations (m, n) or None; `start_time` the command's (sim time or None)."""

    times: np.ndarray
    positions: np.ndarray
    velocities: Optional[np.ndarray]
    accelerations: Optional[np.ndarray]
    start_time: Optional[float]


@dataclass(frozen=True)
class ValidTrajectory:
    """A checked trajectory in the driver's joint order.

    times: absolute sim times of the kept points, shape (m,); positions (m, n); velocities and
    accelerations (m, n) or None when the command gave none. `start_time` is the resolved sim
    time of time_from_start = 0; `dropped` counts points that were already in the past.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: Optional[np.ndarray]
    accelerations: Optional[np.ndarray]
    start_time: float
    dropped: int = 0

    @property
    def end_time(self) -> float:
        """Sim time of the last point."""
        return float(self.times[-1])


def check_point_count(count: int) -> None:
    """TrajectoryRejected(INVALID_GOAL) for more than MAX_TRAJECTORY_POINTS points."""
    if count > MAX_TRAJECTORY_POINTS:
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                 f"trajectory has {count} points, more than the maximum of "
                                 f"{MAX_TRAJECTORY_POINTS} (see arm_commander.sim.validation)")


def validate_joint_names(names, limits: JointLimits) -> np.ndarray:
    """Index of each driver joint in `names`; TrajectoryRejected(INVALID_JOINTS) unless `names`
    holds every driver joint exactly once and nothing else."""
    names = list(names)
    if len(names) > MAX_JOINT_NAMES:
        raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                 f"{len(names)} joint names, more than the maximum of {MAX_JOINT_NAMES}: "
                                 f"{short_repr(names)}")
    duplicates = sorted(n for n, k in Counter(names).items() if k > 1)
    if duplicates:
        raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                 f"duplicate joint name(s) {short_repr(duplicates)} in {short_repr(names)}")
    unknown = [n for n in names if n not in limits.names]
    if unknown:
        raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                 f"unknown joint name(s) {short_repr(unknown)} (the driver controls "
                                 f"{list(limits.names)})")
    missing = [n for n in limits.names if n not in names]
    if missing:
        raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                 f"missing joint name(s) {missing}: a trajectory must command all of "
                                 f"{list(limits.names)}")
    return np.array([names.index(n) for n in limits.names])


def check_trajectory(command: TrajectoryCommand, limits: JointLimits) -> CheckedTrajectory:
    """The checks of `command` that do not depend on the time (see the module docstring): safe
    to run in any thread (it reads only `limits`), vectorised over the points."""
    check_point_count(len(command.points))
    order = validate_joint_names(command.joint_names, limits)
    points = command.points
    if not points:
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL, "trajectory has no points")
    has_vel, has_acc = _check_point_lengths(points, len(order))
    times = _numbers(points, "time_from_start", command.joint_names)[:, 0]
    positions = _numbers(points, "positions", command.joint_names)
    velocities = _numbers(points, "velocities", command.joint_names) if has_vel else None
    accelerations = _numbers(points, "accelerations", command.joint_names) if has_acc else None
    _check_times(times)
    positions = positions[:, order]
    velocities = velocities[:, order] if velocities is not None else None
    accelerations = accelerations[:, order] if accelerations is not None else None
    _check_limits(positions, velocities, limits)
    return CheckedTrajectory(times, positions, velocities, accelerations, command.start_time)


def validate_trajectory(command: TrajectoryCommand, limits: JointLimits, now: float) -> ValidTrajectory:
    """Check `command` against `limits` at sim time `now` (see the module docstring)."""
    return in_sim_time(check_trajectory(command, limits), now, command.start_time)


def _check_point_lengths(points: Sequence[TrajectoryPoint], n: int) -> Tuple[bool, bool]:
    """(has velocities, has accelerations): every point gives n of each, or none does."""
    has_vel = bool(points[0].velocities)
    has_acc = bool(points[0].accelerations)
    for i, p in enumerate(points):
        if len(p.positions) != n:
            raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                     f"point {i}: {len(p.positions)} positions for {n} joints")
        for field, present in (("velocities", has_vel), ("accelerations", has_acc)):
            values = getattr(p, field)
            if present and len(values) != n:
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                         f"point {i}: {len(values)} {field} for {n} joints "
                                         f"(point 0 has {n}; every point must give {field} or none)")
            if not present and values:
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                         f"point {i}: has {field} but point 0 has none "
                                         f"(every point must give {field} or none)")
    if has_acc and not has_vel:
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL, "accelerations given without velocities")
    return has_vel, has_acc


_PLAIN_NUMBERS = {float, int, np.float64, np.float32, np.int64, np.int32}


def _numbers(points: Sequence[TrajectoryPoint], field: str, names: Sequence[str]) -> np.ndarray:
    """The (m, k) float array of `field` of every point, refused (naming the first bad entry as
    finite_float does) unless every entry is a finite number (no bools, no strings)."""
    if field == "time_from_start":
        rows = [(p.time_from_start,) for p in points]
    else:
        rows = [getattr(p, field) for p in points]
    if set(map(type, itertools.chain.from_iterable(rows))) <= _PLAIN_NUMBERS:
        values = np.array(rows, dtype=float)
        bad = np.argwhere(~np.isfinite(values))
        if not len(bad):
            return values
        first = int(bad[0][0])
        suspects = [(first, rows[first])]
    else:  # other types (bools, strings, numbers.Real subclasses): entry by entry
        suspects = list(enumerate(rows))
    for i, row in suspects:
        for j, value in enumerate(row):
            what = "time_from_start" if field == "time_from_start" else f"{field} of {names[j]}"
            finite_float(value, f"point {i}: {what}", error=InvalidGoal)
    return np.array(rows, dtype=float)


def _check_times(times: np.ndarray) -> None:
    """Refuse times from start unless non-negative and strictly increasing."""
    if times[0] < 0:
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                 f"point 0: time_from_start {times[0]} s is negative")
    bad = np.flatnonzero(~(np.diff(times) > 0))
    if len(bad):
        i = int(bad[0]) + 1
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                 f"time_from_start must increase strictly: point {i} at {times[i]} s "
                                 f"follows point {i - 1} at {times[i - 1]} s")


def _check_limits(positions: np.ndarray, velocities: Optional[np.ndarray], limits: JointLimits) -> None:
    """The first entry (point by point, joint by joint) outside the position or velocity limits."""
    bad_q = (positions < limits.lower - LIMIT_EPSILON) | (positions > limits.upper + LIMIT_EPSILON)
    bad_v = (np.abs(velocities) > limits.velocity * (1 + LIMIT_EPSILON)) if velocities is not None \
        else np.zeros_like(bad_q)
    bad = np.argwhere(bad_q | bad_v)
    if not len(bad):
        return
    i, j = bad[0]
    name = limits.names[j]
    if bad_q[i, j]:
        q = positions[i, j]
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                 f"point {i}: position of {name} {q:.6g} rad is outside its limits "
                                 f"[{limits.lower[j]:.6g}, {limits.upper[j]:.6g}]")
    assert velocities is not None  # bad_v is all False without velocities
    raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                             f"point {i}: velocity of {name} {velocities[i, j]:.6g} rad/s exceeds "
                             f"its limit {limits.velocity[j]:.6g} rad/s")


def in_sim_time(checked: CheckedTrajectory, now: float, start_time: Optional[float]) -> ValidTrajectory:
    """The points at absolute sim times (`start_time`: the time of time_from_start = 0, None =
    `now`), those already past dropped (OLD_HEADER_TIMESTAMP when the whole trajectory is).
    Vector operations only: cheap enough for the simulation thread."""
    start = now if start_time is None else float(start_time)
    absolute = start + checked.times
    if absolute[-1] < now - LIMIT_EPSILON:
        raise TrajectoryRejected(ErrorCode.OLD_HEADER_TIMESTAMP,
                                 f"trajectory ends at {absolute[-1]:.4f} s, before the current time "
                                 f"{now:.4f} s (header stamp {start:.4f} s is too old)")
    keep = absolute >= now - LIMIT_EPSILON
    dropped = int(np.count_nonzero(~keep))
    return ValidTrajectory(
        times=absolute[keep], positions=checked.positions[keep],
        velocities=None if checked.velocities is None else checked.velocities[keep],
        accelerations=None if checked.accelerations is None else checked.accelerations[keep],
        start_time=start, dropped=dropped)
