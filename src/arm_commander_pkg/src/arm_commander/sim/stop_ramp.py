"""Bringing the arm to rest within per-joint acceleration limits.

All joints decelerate at constant rates chosen so that they stop at the same instant: the
joint that needs longest at its limit sets the duration T, the others brake more gently
(|v0_i| / T <= a_i). Stopping together keeps the arm on the tangent of its joint-space path,
so it does not swerve sideways while braking (which independent ramps would do).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_commander.sim.interpolation import State


@dataclass(frozen=True)
class StopRamp:
    """Constant deceleration from (q0, v0) at t0 to rest at t0 + duration; holds afterwards."""

    t0: float
    q0: np.ndarray
    v0: np.ndarray
    duration: float

    @property
    def end_time(self) -> float:
        return self.t0 + self.duration

    @property
    def deceleration(self) -> np.ndarray:
        """Per-joint acceleration applied while braking (opposite to v0)."""
        if self.duration <= 0:
            return np.zeros_like(self.v0)
        return -self.v0 / self.duration

    @property
    def final_positions(self) -> np.ndarray:
        """Where the arm comes to rest."""
        return self.q0 + self.v0 * self.duration / 2.0

    def sample(self, t: float) -> State:
        """Desired (q, v, a) at time t."""
        tau = min(max(t - self.t0, 0.0), self.duration)
        a = self.deceleration
        q = self.q0 + self.v0 * tau + 0.5 * a * tau ** 2
        v = self.v0 + a * tau
        if tau >= self.duration:
            return self.final_positions, np.zeros_like(self.v0), np.zeros_like(self.v0)
        return q, v, a


def plan_stop(t0: float, q0, v0, acceleration_limits, scale: float = 1.0) -> StopRamp:
    """Synchronised stop from positions q0 and velocities v0 at t0, braking at no more than
    `scale` times `acceleration_limits` on any joint (scale in (0, 1])."""
    q0 = np.asarray(q0, float)
    v0 = np.asarray(v0, float)
    limits = np.asarray(acceleration_limits, float) * scale
    if not (0 < scale <= 1) or np.any(limits <= 0):
        raise ValueError(f"stop needs positive acceleration limits and scale in (0, 1]; "
                         f"got limits {acceleration_limits}, scale {scale}")
    duration = float(np.max(np.abs(v0) / limits)) if v0.size else 0.0
    return StopRamp(float(t0), q0.copy(), v0.copy(), duration)
