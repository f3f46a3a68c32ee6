"""Checks of a commanded joint trajectory before anything moves.

`validate_trajectory` refuses, with the control_msgs error code and a message naming the bad
value: unknown / missing / duplicate joint names (INVALID_JOINTS); no points, points of
inconsistent lengths, non-finite numbers, times not strictly increasing, positions outside the
joint limits, velocities above the velocity limits (INVALID_GOAL); a trajectory that ends
before the current time (OLD_HEADER_TIMESTAMP). It returns the points reordered to the
driver's joint order with absolute (sim) times, dropping points that lie in the past, as
ros_control's joint_trajectory_controller does.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from arm_commander.sim.joint_limits import JointLimits
from arm_commander.sim.trajectory import ErrorCode, InvalidGoal, TrajectoryCommand, TrajectoryPoint, TrajectoryRejected
from arm_commander.validation.checks import finite_float

# Numbers at a limit up to rounding (planners emit values exactly at the limit) are accepted.
LIMIT_EPSILON = 1e-9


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


def validate_joint_names(names, limits: JointLimits) -> np.ndarray:
    """Index of each driver joint in `names`; TrajectoryRejected(INVALID_JOINTS) unless `names`
    holds every driver joint exactly once and nothing else."""
    names = list(names)
    duplicates = sorted(n for n, k in Counter(names).items() if k > 1)
    if duplicates:
        raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                 f"duplicate joint name(s) {duplicates} in {names}")
    unknown = [n for n in names if n not in limits.names]
    if unknown:
        raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                 f"unknown joint name(s) {unknown} (the driver controls {list(limits.names)})")
    missing = [n for n in limits.names if n not in names]
    if missing:
        raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                 f"missing joint name(s) {missing}: a trajectory must command all of "
                                 f"{list(limits.names)}")
    return np.array([names.index(n) for n in limits.names])


def validate_trajectory(command: TrajectoryCommand, limits: JointLimits, now: float) -> ValidTrajectory:
    """Check `command` against `limits` at sim time `now` (see the module docstring)."""
    order = validate_joint_names(command.joint_names, limits)
    points = command.points
    if not points:
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL, "trajectory has no points")
    has_vel, has_acc = _check_point_lengths(points, len(order))
    _check_finite(points, command.joint_names)
    times = _check_times(points)
    positions = np.array([p.positions for p in points])[:, order]
    velocities = np.array([p.velocities for p in points])[:, order] if has_vel else None
    accelerations = np.array([p.accelerations for p in points])[:, order] if has_acc else None
    _check_limits(positions, velocities, limits)
    return _in_sim_time(command, now, times, positions, velocities, accelerations)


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


def _check_finite(points: Sequence[TrajectoryPoint], names: Sequence[str]) -> None:
    for i, p in enumerate(points):
        finite_float(p.time_from_start, f"point {i}: time_from_start", error=InvalidGoal)
        for field in ("positions", "velocities", "accelerations"):
            for j, value in enumerate(getattr(p, field)):
                finite_float(value, f"point {i}: {field} of {names[j]}", error=InvalidGoal)


def _check_times(points: Sequence[TrajectoryPoint]) -> np.ndarray:
    """The times from start, refused unless non-negative and strictly increasing."""
    times = np.array([p.time_from_start for p in points], dtype=float)
    if times[0] < 0:
        raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                 f"point 0: time_from_start {times[0]} s is negative")
    for i in range(1, len(times)):
        if not times[i] > times[i - 1]:
            raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                     f"time_from_start must increase strictly: point {i} at {times[i]} s "
                                     f"follows point {i - 1} at {times[i - 1]} s")
    return times


def _check_limits(positions: np.ndarray, velocities: Optional[np.ndarray], limits: JointLimits) -> None:
    for i in range(positions.shape[0]):
        for j, name in enumerate(limits.names):
            q = positions[i, j]
            if q < limits.lower[j] - LIMIT_EPSILON or q > limits.upper[j] + LIMIT_EPSILON:
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                         f"point {i}: position of {name} {q:.6g} rad is outside its limits "
                                         f"[{limits.lower[j]:.6g}, {limits.upper[j]:.6g}]")
            if velocities is not None and abs(velocities[i, j]) > limits.velocity[j] * (1 + LIMIT_EPSILON):
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL,
                                         f"point {i}: velocity of {name} {velocities[i, j]:.6g} rad/s exceeds "
                                         f"its limit {limits.velocity[j]:.6g} rad/s")


def _in_sim_time(command: TrajectoryCommand, now: float, times: np.ndarray, positions: np.ndarray,
                 velocities: Optional[np.ndarray], accelerations: Optional[np.ndarray]) -> ValidTrajectory:
    """The points at absolute sim times, those already past dropped (OLD_HEADER_TIMESTAMP when
    the whole trajectory is)."""
    start = now if command.start_time is None else float(command.start_time)
    absolute = start + times
    if absolute[-1] < now - LIMIT_EPSILON:
        raise TrajectoryRejected(ErrorCode.OLD_HEADER_TIMESTAMP,
                                 f"trajectory ends at {absolute[-1]:.4f} s, before the current time "
                                 f"{now:.4f} s (header stamp {start:.4f} s is too old)")
    keep = absolute >= now - LIMIT_EPSILON
    dropped = int(np.count_nonzero(~keep))
    return ValidTrajectory(
        times=absolute[keep], positions=positions[keep],
        velocities=None if velocities is None else velocities[keep],
        accelerations=None if accelerations is None else accelerations[keep],
        start_time=start, dropped=dropped)
