"""Spline interpolation between trajectory points, as ros_control's joint_trajectory_controller
does it: linear when only positions are given, cubic (Hermite) with velocities, quintic with
velocities and accelerations. Each joint gets its own polynomial in tau = t - t0.
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from arm_commander.geometry.splines import quintic_coefficients

State = Tuple[np.ndarray, np.ndarray, np.ndarray]  # positions, velocities, accelerations


@dataclass(frozen=True)
class SplineSegment:
    """Polynomial q(t0 + tau) = sum_k coeffs[k] * tau**k for tau in [0, t1 - t0], per joint.

    Sampling outside the interval clamps tau, so a segment holds its end states.
    """

    t0: float
    t1: float
    coeffs: np.ndarray  # (order + 1, n)

    @property
    def duration(self) -> float:
        return self.t1 - self.t0

    def sample(self, t: float) -> State:
        """Positions, velocities and accelerations at time t."""
        tau = min(max(t - self.t0, 0.0), self.duration)
        c = self.coeffs
        order = c.shape[0] - 1
        powers = tau ** np.arange(order + 1)
        q = powers @ c
        k = np.arange(1, order + 1)
        v = (k * powers[:-1]) @ c[1:] if order >= 1 else np.zeros(c.shape[1])
        if order >= 2:
            k2 = np.arange(2, order + 1)
            a = (k2 * (k2 - 1) * powers[:-2]) @ c[2:]
        else:
            a = np.zeros(c.shape[1])
        return q, v, a


def linear_segment(t0: float, q0, t1: float, q1) -> SplineSegment:
    """Straight line from q0 at t0 to q1 at t1."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    T = t1 - t0
    return SplineSegment(t0, t1, np.vstack([q0, (q1 - q0) / T]))


def cubic_segment(t0: float, q0, v0, t1: float, q1, v1) -> SplineSegment:
    """Cubic Hermite segment matching positions and velocities at both ends."""
    q0, v0, q1, v1 = (np.asarray(x, float) for x in (q0, v0, q1, v1))
    T = t1 - t0
    c2 = (3 * (q1 - q0) - (2 * v0 + v1) * T) / T ** 2
    c3 = (2 * (q0 - q1) + (v0 + v1) * T) / T ** 3
    return SplineSegment(t0, t1, np.vstack([q0, v0, c2, c3]))


def quintic_segment(t0: float, q0, v0, a0, t1: float, q1, v1, a1) -> SplineSegment:
    """Quintic segment matching positions, velocities and accelerations at both ends."""
    return SplineSegment(t0, t1, quintic_coefficients(t1 - t0, q0, v0, a0, q1, v1, a1))


def segment_between(t0: float, s0: State, t1: float, s1: State, order: str) -> SplineSegment:
    """Segment of `order` ("linear", "cubic", "quintic") between states (q, v, a) at t0 and t1."""
    if order == "linear":
        return linear_segment(t0, s0[0], t1, s1[0])
    if order == "cubic":
        return cubic_segment(t0, s0[0], s0[1], t1, s1[0], s1[1])
    if order == "quintic":
        return quintic_segment(t0, s0[0], s0[1], s0[2], t1, s1[0], s1[1], s1[2])
    raise ValueError(f"unknown interpolation order {order!r} (known: linear, cubic, quintic)")


class PiecewiseTrajectory:
    """Consecutive spline segments; holds the final position (zero velocity) after the end."""

    def __init__(self, segments: Sequence[SplineSegment], final_positions: np.ndarray):
        if not segments:
            raise ValueError("a piecewise trajectory needs at least one segment")
        self.segments: List[SplineSegment] = list(segments)
        self._ends = [s.t1 for s in self.segments]
        self.final_positions = np.asarray(final_positions, float)

    @classmethod
    def through_points(cls, times: np.ndarray, coeffs: np.ndarray, final_positions: np.ndarray
                       ) -> "PiecewiseTrajectory":
        """The trajectory of `segment_coefficients(times, ...)`: segment i from times[i] to times[i + 1]."""
        t = [float(x) for x in times]
        return cls([SplineSegment(t[i], t[i + 1], coeffs[i]) for i in range(len(t) - 1)], final_positions)

    @property
    def start_time(self) -> float:
        return self.segments[0].t0

    @property
    def end_time(self) -> float:
        return self.segments[-1].t1

    def sample(self, t: float) -> State:
        """Desired (q, v, a) at time t; before the start the first segment's start state."""
        if t >= self.end_time:
            n = len(self.final_positions)
            return self.final_positions.copy(), np.zeros(n), np.zeros(n)
        i = bisect.bisect_right(self._ends, t)
        return self.segments[min(i, len(self.segments) - 1)].sample(t)


def order_of(velocities: Optional[np.ndarray], accelerations: Optional[np.ndarray]) -> str:
    """Interpolation order ros_control uses for points with these fields."""
    if accelerations is not None:
        return "quintic"
    if velocities is not None:
        return "cubic"
    return "linear"


def segment_coefficients(times: np.ndarray, positions: np.ndarray, velocities: Optional[np.ndarray],
                         accelerations: Optional[np.ndarray], order: str) -> np.ndarray:
    """Coefficients (m - 1, order + 1, n) of the segments between consecutive points, all at
    once: the same polynomials as `linear_segment` / `cubic_segment` / `quintic_segment`, without a
    Python step per point (a trajectory sampled every 10 ms has hundreds)."""
    T = np.diff(np.asarray(times, float))[:, None]
    q0, q1 = positions[:-1], positions[1:]
    if order == "linear":
        return np.stack([q0, (q1 - q0) / T], axis=1)
    zeros = np.zeros_like(positions)
    vel = velocities if velocities is not None else zeros
    v0, v1 = vel[:-1], vel[1:]
    if order == "cubic":
        c2 = (3 * (q1 - q0) - (2 * v0 + v1) * T) / T ** 2
        c3 = (2 * (q0 - q1) + (v0 + v1) * T) / T ** 3
        return np.stack([q0, v0, c2, c3], axis=1)
    if order == "quintic":
        acc = accelerations if accelerations is not None else zeros
        return quintic_coefficients(T, q0, v0, acc[:-1], q1, v1, acc[1:])
    raise ValueError(f"unknown interpolation order {order!r} (known: linear, cubic, quintic)")


def build_trajectory(start_time: float, start_state: Optional[State], times: np.ndarray,
                     positions: np.ndarray, velocities: Optional[np.ndarray],
                     accelerations: Optional[np.ndarray]) -> Tuple[PiecewiseTrajectory, bool]:
    """Segments through the points at absolute `times`, spliced from `start_state` at
    `start_time` when the first point lies later than `start_time`.

    Returns the trajectory and whether a splice segment (current state -> point 0) was added.
    Points without velocities/accelerations count as zero where a cubic/quintic needs them.
    """
    n = positions.shape[1]
    order = order_of(velocities, accelerations)
    segments = []
    spliced = False
    if start_state is not None and times[0] > start_time + 1e-9:
        v = velocities[0] if velocities is not None else np.zeros(n)
        a = accelerations[0] if accelerations is not None else np.zeros(n)
        segments.append(segment_between(start_time, start_state, float(times[0]), (positions[0], v, a), order))
        spliced = True
    if len(times) > 1:
        coeffs = segment_coefficients(times, positions, velocities, accelerations, order)
        segments.extend(PiecewiseTrajectory.through_points(times, coeffs, positions[-1]).segments)
    if not segments:
        # A single point at the current time: hold it.
        segments.append(SplineSegment(float(times[0]), float(times[0]), np.vstack([positions[0]])))
    return PiecewiseTrajectory(segments, positions[-1]), spliced
