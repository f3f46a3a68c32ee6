"""Fewer points for the robot: a densely sampled trajectory thinned to the points a quintic
interpolation needs to follow it (ROS-free).

The move pipeline times a path at a fine sample period (10 ms, :data:`arm_commander.moves.timing.SAMPLE_PERIOD`)
and checks every sample against the scene. The driver does not need them all: a
joint_trajectory_controller interpolates between points with quintic polynomials when they have
positions, velocities and accelerations, and between samples of a smooth trajectory 0.1 s
apart those polynomials stay within tens of micro-radians of the samples (a recorded mission's moves:
1.8e-5 rad at most). A trajectory of a few hundred points costs milliseconds to serialise, send,
parse and prepare on every move; MoveIt's time-optimal parameterisation resamples at 0.1 s by
default.

:func:`decimate` keeps the first and last point and at least one point every ``max_period``
seconds, and adds back, where the quintic between two kept points strays from a dropped sample
by more than the tolerances, the sample midway between them, until it does not anywhere. Every
sample of the input is therefore followed within ``position_tolerance`` (and
``velocity_tolerance``) by the quintic interpolation of the output: the checks made on the dense
samples hold for what the driver executes, to that tolerance.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from arm_commander.geometry.splines import polynomial_state, quintic_coefficients
from arm_commander.planning.time_parameterization import Trajectory

__all__ = ["decimate", "MAX_PERIOD", "POSITION_TOLERANCE", "VELOCITY_TOLERANCE"]

#: [s] longest time between two kept points (MoveIt's resample_dt)
MAX_PERIOD = 0.1
#: [rad] largest distance of a dropped sample from the interpolation of the kept ones (0.1 mm at 1 m)
POSITION_TOLERANCE = 1e-4
#: [rad/s] the same for velocities (the driver's feed-forward)
VELOCITY_TOLERANCE = 1e-3


def decimate(trajectory: Trajectory, max_period: float = MAX_PERIOD,
             position_tolerance: float = POSITION_TOLERANCE,
             velocity_tolerance: float = VELOCITY_TOLERANCE) -> Trajectory:
    """``trajectory`` with only the points its quintic interpolation needs (see the module
    docstring); the same trajectory when no point can be dropped. ValueError naming a bad bound."""
    for name, value in (("max_period", max_period), ("position_tolerance", position_tolerance),
                        ("velocity_tolerance", velocity_tolerance)):
        if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
            raise ValueError(f"decimate: {name} must be a finite number > 0, got {value!r}")
    keep = kept_indices(trajectory.times, trajectory.positions, trajectory.velocities,
                        trajectory.accelerations, float(max_period), float(position_tolerance),
                        float(velocity_tolerance))
    if len(keep) == len(trajectory.times):
        return trajectory
    return dataclasses.replace(trajectory, times=trajectory.times[keep], positions=trajectory.positions[keep],
                               velocities=trajectory.velocities[keep], accelerations=trajectory.accelerations[keep])


def kept_indices(times: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray, max_period: float,
                 position_tolerance: float, velocity_tolerance: float) -> np.ndarray:
    """The indices of the samples :func:`decimate` keeps (increasing, first and last included)."""
    count = len(times)
    if count <= 2:
        return np.arange(count)
    # At least one point every max_period: the first sample of each max_period-long slot.
    slots = np.floor(times / max_period + 1e-9).astype(np.int64)
    keep = np.flatnonzero(np.r_[True, slots[1:] != slots[:-1]])
    keep = np.union1d(keep, [count - 1])
    samples = np.arange(count)
    while True:
        segment = np.clip(np.searchsorted(keep, samples, side="right") - 1, 0, len(keep) - 2)
        i0, i1 = keep[segment], keep[segment + 1]
        T = (times[i1] - times[i0])[:, None]
        coeffs = quintic_coefficients(T, q[i0], v[i0], a[i0], q[i1], v[i1], a[i1])
        q_fit, v_fit = polynomial_state(coeffs, times - times[i0])
        bad = (np.max(np.abs(q_fit - q), axis=1) > position_tolerance) | \
            (np.max(np.abs(v_fit - v), axis=1) > velocity_tolerance)
        splits = np.unique(segment[bad])
        starts, ends = keep[splits], keep[splits + 1]
        splittable = ends - starts > 1
        if not np.any(splittable):
            return keep
        keep = np.union1d(keep, (starts[splittable] + ends[splittable]) // 2)
