"""Quintic polynomials between two states (position, velocity, acceleration), as ros_control's
joint_trajectory_controller interpolates a trajectory whose points have all three.

Shared by the simulated driver (:mod:`arm_commander.sim.interpolation`), which follows a
trajectory through them, and the planning side (:mod:`arm_commander.planning.trajectory_decimation`),
which checks how closely they follow a densely sampled one.
"""
from __future__ import annotations

from typing import Tuple

import numpy as np

__all__ = ["quintic_coefficients", "polynomial_state"]


def quintic_coefficients(T, q0, v0, a0, q1, v1, a1) -> np.ndarray:
    """Coefficients c[0..5] of q(tau) = sum_k c[k] tau**k matching (q0, v0, a0) at tau = 0 and
    (q1, v1, a1) at tau = T, stacked on the second-to-last axis: states of shape (n,) give (6, n),
    states of shape (m, n) with T of shape (m, 1) give (m, 6, n)."""
    T = np.asarray(T, float)
    q0, v0, a0, q1, v1, a1 = (np.asarray(x, float) for x in (q0, v0, a0, q1, v1, a1))
    T2, T3, T4, T5 = T ** 2, T ** 3, T ** 4, T ** 5
    c3 = (20 * (q1 - q0) - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T3)
    c4 = (30 * (q0 - q1) + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T4)
    c5 = (12 * (q1 - q0) - (6 * v1 + 6 * v0) * T - (a0 - a1) * T2) / (2 * T5)
    return np.stack([q0, v0, a0 / 2, c3, c4, c5], axis=-2)


def polynomial_state(coeffs: np.ndarray, tau: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Positions and velocities of polynomials ``coeffs`` (m, order + 1, n) at ``tau`` (m,), one
    time per polynomial: two (m, n) arrays."""
    tau = np.asarray(tau, float)[:, None]
    order = coeffs.shape[1] - 1
    q = coeffs[:, order].copy()
    v = order * coeffs[:, order] if order >= 1 else np.zeros_like(q)
    for k in range(order - 1, -1, -1):   # Horner's scheme for q and its derivative
        q = q * tau + coeffs[:, k]
        if k >= 1:
            v = v * tau + k * coeffs[:, k]
    return q, v
