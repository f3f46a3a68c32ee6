"""The geometric side of TOPP-RA timing (used by :mod:`.time_parameterization`): the spline
path through the waypoints, TOPP-RA's gridpoints on it (from its length and turning), toppra's
constraint objects per limits (built once), and the constant-acceleration profile s(t) that
TOPP-RA's path velocities at the gridpoints mean."""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

__all__ = ["GRIDPOINTS_PER_UNIT", "GRIDPOINTS_PER_TURN", "MIN_GRIDPOINTS", "MAX_GRIDPOINTS", "SplinePath",
           "ConstAccelProfile", "constraints", "gridpoints", "turning"]

#: TOPP-RA gridpoints (besides the waypoints' knots) per rad of path length, per rad of turning
#: of the path's tangent (the integral of |q''(s)|: where the constraints' coefficients change),
#: and bounds on their number. The time-optimal profile along a gently curved path is found to
#: within a fraction of a per cent with tens of gridpoints (bench/time_parameterization.py: the
#: durations against a dense-grid solve); each gridpoint costs toppra two small LPs in Python.
GRIDPOINTS_PER_UNIT = 30
GRIDPOINTS_PER_TURN = 30
MIN_GRIDPOINTS = 30
MAX_GRIDPOINTS = 3000
#: Samples per spline segment for the turning integral.
_TURN_SAMPLES = 8


@dataclass(frozen=True)
class SplinePath:
    """Cubic spline q(s) through the waypoints; s = cumulative Euclidean joint-space distance.

    ``knots`` are the s values of the waypoints; ``spline`` is the scipy CubicSpline
    (not-a-knot ends: with two waypoints the path is the straight segment).
    """

    knots: np.ndarray
    spline: CubicSpline

    @classmethod
    def through(cls, waypoints: np.ndarray) -> "SplinePath":
        """The spline through (de-duplicated) waypoints, at least two."""
        seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        knots = np.concatenate(([0.0], np.cumsum(seg)))
        return cls(knots, CubicSpline(knots, waypoints, bc_type="not-a-knot"))

    @property
    def length(self) -> float:
        return float(self.knots[-1])

    # toppra's geometric-path interface (dof, path_interval, __call__(s, order)): TOPP-RA reads
    # this spline itself, so no second spline is built per call.
    @property
    def dof(self) -> int:
        return int(self.spline.c.shape[-1])

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self.length])

    def __call__(self, s, order: int = 0) -> np.ndarray:
        return self.spline(s, order)


def gridpoints(path: SplinePath) -> np.ndarray:
    """TOPP-RA's gridpoints: uniform in s, GRIDPOINTS_PER_UNIT per rad of path plus
    GRIDPOINTS_PER_TURN per rad of turning, within [MIN_GRIDPOINTS, MAX_GRIDPOINTS], plus every
    waypoint knot (the curvature changes there)."""
    L = path.length
    n_grid = GRIDPOINTS_PER_UNIT * L + GRIDPOINTS_PER_TURN * turning(path)
    n_grid = int(np.clip(math.ceil(n_grid), MIN_GRIDPOINTS, MAX_GRIDPOINTS))
    return np.union1d(np.linspace(0.0, L, n_grid + 1), path.knots)


def turning(path: SplinePath) -> float:
    """Total turning of the path's tangent, the integral of |q''(s)| ds [rad] (0 for a straight
    segment), by the midpoint rule on _TURN_SAMPLES points per spline segment."""
    knots = path.knots
    u = (np.arange(_TURN_SAMPLES) + 0.5) / _TURN_SAMPLES
    ds = np.diff(knots)
    s = (knots[:-1, None] + ds[:, None] * u[None, :]).ravel()
    curvature = np.linalg.norm(path(s, 2), axis=1)
    return float(np.sum(curvature * np.repeat(ds / _TURN_SAMPLES, _TURN_SAMPLES)))


#: toppra's constraint objects by (velocity limits, acceleration limits): they depend on the
#: limits only (the path is an argument of their methods, they keep no state of a solve), and
#: building them costs more than a short path's solve. Bounded: cleared when full.
_CONSTRAINTS: dict[tuple[bytes, bytes], list] = {}
_CONSTRAINTS_MAX = 64
_CONSTRAINTS_LOCK = threading.Lock()


def constraints(vmax: np.ndarray, amax: np.ndarray) -> list:
    """[JointVelocityConstraint, JointAccelerationConstraint] for these limits (cached)."""
    import toppra.constraint as constraint

    key = (np.ascontiguousarray(vmax, dtype=float).tobytes(), np.ascontiguousarray(amax, dtype=float).tobytes())
    with _CONSTRAINTS_LOCK:
        found = _CONSTRAINTS.get(key)
    if found is not None:
        return found
    built = [constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
             constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1))]
    with _CONSTRAINTS_LOCK:
        if len(_CONSTRAINTS) >= _CONSTRAINTS_MAX:
            _CONSTRAINTS.clear()
        return _CONSTRAINTS.setdefault(key, built)


class ConstAccelProfile:
    """s(t) with constant path acceleration between gridpoints (what TOPP-RA's x = sd^2 profile
    means), evaluated vectorised."""

    def __init__(self, ss: np.ndarray, sd: np.ndarray):
        self.ss, self.sd = ss, sd
        ds = np.diff(ss)
        denom = sd[:-1] + sd[1:]
        with np.errstate(divide="ignore"):
            dt = np.where(denom > 0, 2.0 * ds / np.where(denom > 0, denom, 1.0), np.inf)
        self.ts = np.concatenate(([0.0], np.cumsum(dt)))
        self.us = np.where(ds > 0, 0.5 * (sd[1:] ** 2 - sd[:-1] ** 2) / ds, 0.0)
        self.duration = float(self.ts[-1])

    def params(self, t: np.ndarray):
        k = np.clip(np.searchsorted(self.ts, t, side="right") - 1, 0, len(self.us) - 1)
        dt = t - self.ts[k]
        u = self.us[k]
        v = self.sd[k] + u * dt
        s = self.ss[k] + self.sd[k] * dt + 0.5 * u * dt * dt
        return np.clip(s, self.ss[0], self.ss[-1]), np.maximum(v, 0.0), u

    def evaluate(self, path: SplinePath, t: np.ndarray):
        s, v, u = self.params(np.asarray(t, dtype=float))
        d1 = path(s, 1)
        q = path(s)
        qd = d1 * v[:, None]
        qdd = path(s, 2) * (v * v)[:, None] + d1 * u[:, None]
        return q, qd, qdd

    def time_at(self, s: np.ndarray) -> np.ndarray:
        """Times at which the profile passes the path parameters s (monotone)."""
        return np.interp(s, self.ss, self.ts)
