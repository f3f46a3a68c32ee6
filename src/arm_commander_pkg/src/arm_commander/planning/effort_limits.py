"""Keep a timed trajectory within the joints' effort limits (the URDF's ``<limit effort=...>``).

Velocity and acceleration limits alone do not make a trajectory trackable: the torque a joint
needs is tau = M(q) qdd + C(q, qd) qd + g(q), and on a wrist with small motors and large link
inertias (the Franka Panda of pybullet_data: 12 N m on joints 5-7, 0.1 kg m^2 per link) the
coupling and velocity terms of a move at the acceleration limits ask for several times what the
motor has. The simulator's motors are bounded by the same effort (PyBullet POSITION_CONTROL,
``sim/world.py``), so such a trajectory falls behind and ends in a path-tolerance abort; a real
arm's controller would do the same or stop.

The dynamic part of tau scales exactly with 1 / k^2 when time is stretched by k (qd / k,
qdd / k^2), gravity does not; so the smallest uniform stretch that brings every sample within
:data:`EFFORT_FRACTION` of the effort limit follows from one inverse-dynamics pass over the
samples (Pinocchio's RNEA on the robot model, which has the URDF's inertias, the same as the
simulator's). The fraction leaves the motor room to correct the tracking error and covers the
interpolation between samples.
"""
from __future__ import annotations

import math

import numpy as np

from arm_commander.planning.errors import TrajectoryError

__all__ = ["EFFORT_FRACTION", "effort_limits", "effort_stretch", "peak_effort_ratio", "within_effort"]

#: Share of the effort limit a planned trajectory may use (the rest is the feedback's).
EFFORT_FRACTION = 0.8


def effort_limits(robot) -> np.ndarray:
    """The effort limit per planning joint (N m or N); inf where the URDF gives none (0)."""
    raw = np.asarray(robot.model.effortLimit, dtype=float)[: robot.nq]
    return np.where(raw > 0, raw, np.inf)


def _torques(robot, trajectory):
    """(dynamic torque, gravity torque) per sample, each (N, n)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    n = robot.nq
    zero = np.zeros(n)
    dynamic = np.empty((len(trajectory.times), n))
    gravity = np.empty_like(dynamic)
    for k, (q, qd, qdd) in enumerate(zip(trajectory.positions, trajectory.velocities,
                                         trajectory.accelerations, strict=True)):
        g = np.array(pin.rnea(model, data, q, zero, zero))
        gravity[k] = g
        dynamic[k] = np.array(pin.rnea(model, data, q, qd, qdd)) - g
    return dynamic, gravity


def peak_effort_ratio(robot, trajectory) -> np.ndarray:
    """Per joint, the largest |tau| / effort limit over the samples of ``trajectory``."""
    dynamic, gravity = _torques(robot, trajectory)
    return np.max(np.abs(dynamic + gravity), axis=0) / effort_limits(robot)


def effort_stretch(robot, trajectory, fraction: float = EFFORT_FRACTION) -> float:
    """The smallest time stretch k >= 1 after which every sample needs at most ``fraction`` of
    each joint's effort limit (1.0 when it already does). TrajectoryError when gravity alone
    needs more (no timing helps: the arm cannot hold that pose)."""
    limit = effort_limits(robot) * fraction
    dynamic, gravity = _torques(robot, trajectory)
    room = limit - np.abs(gravity)  # |g + d / k^2| <= |g| + |d| / k^2 <= limit
    need = np.abs(dynamic)
    bad = np.argwhere((room <= 0) & np.isfinite(limit))
    if len(bad):
        k, j = bad[0]
        raise TrajectoryError(
            f"{robot.joint_names[j]} needs {abs(gravity[k, j]):.3g} against gravity at t = "
            f"{trajectory.times[k]:.2f} s, more than {fraction:g} of its effort limit "
            f"{limit[j] / fraction:.3g}")
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(limit), need / room, 0.0)
    worst = float(np.max(ratio)) if ratio.size else 0.0
    return max(1.0, math.sqrt(worst))


def within_effort(robot, trajectory, retime, fraction: float = EFFORT_FRACTION):
    """``trajectory``, or its retiming ``retime(velocity_scaling, acceleration_scaling)`` with
    the scalings divided by k and k^2 (the same path, k times slower: exact for TOPP-RA and the
    trapezoidal segments) when it needs more than ``fraction`` of an effort limit. The result's
    ``effort_stretch`` is the total k."""
    import dataclasses

    if len(trajectory.times) < 2:
        return trajectory
    vs, acc = trajectory.velocity_scaling, trajectory.acceleration_scaling
    total = 1.0
    for attempt in range(4):
        k = effort_stretch(robot, trajectory, fraction)
        if k <= 1.0 + 1e-6:
            return dataclasses.replace(trajectory, effort_stretch=total) if total > 1.0 else trajectory
        # The retimed samples fall elsewhere on the path than the ones k came from, so the peak
        # they see moves by up to a few 1e-3 (more on a coarse TOPP-RA grid): a margin that grows
        # with each attempt ends the loop (0.1 %, 0.3 %, 0.9 %, 2.7 % longer than k alone).
        total *= k * (1.0 + 1e-3 * 3 ** attempt)
        trajectory = retime(vs / total, acc / (total * total))
    raise TrajectoryError(f"no timing within {fraction:g} of the effort limits found (stretched {total:.3g} times)")
