"""Moving custom frames: a velocity and a stamp on a custom frame's relative pose.

A custom frame given a velocity ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s, along / about the axes
of its *parent* frame) moves: its pose relative to the parent at robot time ``t`` is the pose
given at robot time ``stamp`` carried on for ``t - stamp`` seconds at that constant velocity
(the origin moves with ``v``, the axes turn with ``w``). This is how a perceived object (a
frame updated by each detection, with its estimated velocity) stays usable between updates and
how a tracking move predicts where its target will be.

A frame that has a motion (a velocity was given, zero included) counts as *tracked*: a tracking
move treats it as disappeared once its newest pose is older than its ``stale_after``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from arm_commander.planning.errors import InvalidInputError
from arm_commander.validation.checks import finite_float, finite_vector

__all__ = ["FrameMotion", "check_velocity", "check_stamp", "extrapolate"]


@dataclass(frozen=True)
class FrameMotion:
    """The velocity of a custom frame (6, in its parent frame) and the robot time its pose was given."""

    velocity: np.ndarray
    stamp: float

    def speed(self) -> float:
        """Linear speed of the frame's origin [m/s]."""
        return float(np.linalg.norm(self.velocity[:3]))


def check_velocity(value: Any, name: str) -> Optional[np.ndarray]:
    """None, or 6 finite numbers as an array (InvalidInputError naming ``name`` and the value)."""
    if value is None:
        return None
    return finite_vector(value, 6, name, error=InvalidInputError)


def check_stamp(value: Any, name: str) -> Optional[float]:
    """None, or a finite non-negative robot time [s] (InvalidInputError naming ``name``)."""
    if value is None:
        return None
    return finite_float(value, name, error=InvalidInputError, non_negative=True)


def _rotation(w: np.ndarray, dt: float) -> np.ndarray:
    """exp([w] dt): the rotation of angular velocity ``w`` over ``dt`` (Rodrigues)."""
    theta_vec = np.asarray(w, dtype=float) * dt
    theta = float(np.linalg.norm(theta_vec))
    if theta < 1e-12:
        return np.eye(3)
    k = theta_vec / theta
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * (K @ K)


def extrapolate(T: np.ndarray, velocity: np.ndarray, dt: float) -> np.ndarray:
    """The relative pose ``T`` (4x4) carried on for ``dt`` seconds at ``velocity`` (parent axes)."""
    out = np.array(T, dtype=float)
    if dt == 0.0 or not np.any(velocity):
        return out
    out[:3, 3] = out[:3, 3] + np.asarray(velocity[:3], dtype=float) * dt
    out[:3, :3] = _rotation(velocity[3:], dt) @ out[:3, :3]
    return out
