"""The hot path of the IK front-end's UR closed form, in plain Python floats.

A closed-form query does little arithmetic (8 branches of 6 joints); what it used to spend its
time on was numpy's per-call overhead on tiny arrays (the target check, the 2π shifts of the
branches, the FK check). These helpers do the same work on Python floats:

    * :func:`quick_pose` / :func:`quick_vector`: accept the common input (a float64 ndarray
      that is already valid) after a few scalar checks; anything else returns None and the caller
      runs the full validation, which also words the errors;
    * :func:`ranked_candidates`: the per-joint 2π variant nearest the seed within the limits of
      every branch, ranked by distance to the seed (what ik_ur.nearest_equivalents plus a stable
      sort compute, one pass);
    * :func:`pose_errors`: position and rotation-angle error of a configuration by Pinocchio's FK.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pinocchio as pin

TWO_PI = 2.0 * math.pi

#: check_transform projects a rotation block that is off orthonormal by more than 1e-12 onto the
#: nearest rotation; the quick check accepts only blocks clearly below that (its scalar rounding
#: differs from numpy's by ~1e-16), so both give the same matrix.
_QUICK_ORTHONORMAL = 5e-13


def quick_pose(value) -> np.ndarray | None:
    """``value`` itself when it is a 4x4 float64 ndarray with a finite translation, last row
    exactly [0, 0, 0, 1] and an orthonormal (to 5e-13), right-handed rotation block: then
    ``check_pose`` would return an equal matrix. None for anything else (let check_pose judge).
    The caller must not modify the returned array (it is the caller's input)."""
    if type(value) is not np.ndarray or value.shape != (4, 4) or value.dtype != np.float64:
        return None
    (a, b, c, x), (d, e, f, y), (g, h, i, z), last = value.tolist()
    if last != [0.0, 0.0, 0.0, 1.0] or not math.isfinite(x + y + z):
        return None
    # Entries of R^T R - I; NaN/inf entries make them NaN and fail the comparison.
    err = max(abs(a * a + d * d + g * g - 1.0), abs(b * b + e * e + h * h - 1.0),
              abs(c * c + f * f + i * i - 1.0), abs(a * b + d * e + g * h),
              abs(a * c + d * f + g * i), abs(b * c + e * f + h * i))
    if not err <= _QUICK_ORTHONORMAL:
        return None
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return value if det > 0.0 else None


def quick_vector(value, n: int) -> np.ndarray | None:
    """A copy of ``value`` when it is a finite float64 ndarray of shape (n,), else None (let the
    full check judge and word the error)."""
    if type(value) is not np.ndarray or value.shape != (n,) or value.dtype != np.float64:
        return None
    # inf or NaN anywhere makes the sum non-finite (so does overflow: then the full check).
    return value.copy() if math.isfinite(sum(value.tolist())) else None


def ranked_candidates(raw: Sequence[Sequence[float]], seed: Sequence[float],
                      lower: Sequence[float], upper: Sequence[float],
                      tol: float = 1e-9) -> tuple[list[list[float]], list[int]]:
    """The 6-joint branches ``raw`` shifted per joint by 2π to the variant nearest ``seed``
    within [lower - tol, upper + tol] (then clipped onto the limits), nearest the seed first
    (stable for ties), and the indices of the branches that have no such variant.

    Same result as ik_ur.nearest_equivalents followed by a stable sort on the squared distance.
    """
    # long: the six joints unrolled (this is the costliest step of a closed-form query; a loop
    # over joints costs twice as much). round(), not floor(. + 1/2): a value exactly π from the
    # seed (a pose with a clean half turn, a seed of 0) must take the variant the old code took.
    s0, s1, s2, s3, s4, s5 = seed
    l0, l1, l2, l3, l4, l5 = lower
    h0, h1, h2, h3, h4, h5 = upper
    good: list[tuple[float, int, list[float]]] = []
    rejected: list[int] = []
    for index, sol in enumerate(raw):
        v0, v1, v2, v3, v4, v5 = sol
        x0 = v0 + round((s0 - v0) / TWO_PI) * TWO_PI
        x1 = v1 + round((s1 - v1) / TWO_PI) * TWO_PI
        x2 = v2 + round((s2 - v2) / TWO_PI) * TWO_PI
        x3 = v3 + round((s3 - v3) / TWO_PI) * TWO_PI
        x4 = v4 + round((s4 - v4) / TWO_PI) * TWO_PI
        x5 = v5 + round((s5 - v5) / TWO_PI) * TWO_PI
        # Most seed-nearest variants are within the limits; the others (a few per query, for
        # seeds near the ±2π limits of a UR) are shifted to the nearest limit's side.
        y0 = x0 if l0 <= x0 <= h0 else _into_limits(x0, l0, h0, tol)
        y1 = x1 if l1 <= x1 <= h1 else _into_limits(x1, l1, h1, tol)
        y2 = x2 if l2 <= x2 <= h2 else _into_limits(x2, l2, h2, tol)
        y3 = x3 if l3 <= x3 <= h3 else _into_limits(x3, l3, h3, tol)
        y4 = x4 if l4 <= x4 <= h4 else _into_limits(x4, l4, h4, tol)
        y5 = x5 if l5 <= x5 <= h5 else _into_limits(x5, l5, h5, tol)
        if y0 is None or y1 is None or y2 is None or y3 is None or y4 is None or y5 is None:
            rejected.append(index)
            continue
        e0, e1, e2, e3, e4, e5 = y0 - s0, y1 - s1, y2 - s2, y3 - s3, y4 - s4, y5 - s5
        good.append((e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3 + e4 * e4 + e5 * e5, index,
                     [y0, y1, y2, y3, y4, y5]))
    good.sort()  # (distance, index): stable for equal distances; lists are never compared
    return [q for _, _, q in good], rejected


def _into_limits(x: float, lo: float, hi: float, tol: float) -> float | None:
    """The variant x + 2πm within [lo - tol, hi + tol] nearest x, clipped onto [lo, hi], or None.

    For x = the variant nearest the seed this is ik_ur.nearest_equivalent's rule for one joint:
    the shift k toward the seed clamped to the feasible range [kmin, kmax] is kmin when x lies
    below the range, kmax above it.
    """
    if x < lo - tol:
        x += math.ceil((lo - tol - x) / TWO_PI) * TWO_PI
        if x > hi + tol:
            return None
    elif x > hi + tol:
        x -= math.ceil((x - hi - tol) / TWO_PI) * TWO_PI
        if x < lo - tol:
            return None
    return lo if x < lo else (hi if x > hi else x)


def pose_errors(model: pin.Model, data: pin.Data, q: np.ndarray, frame_id: int,
                target_rows: Sequence[Sequence[float]]) -> tuple[float, float]:
    """(position error [m], rotation angle error [rad]) of frame ``frame_id`` at q against the
    target pose given as the rows of its 4x4 matrix.

    The angle is atan2(|vee(E - E^T)| / 2, (tr E - 1) / 2) of E = R^T R_target: accurate near 0
    and π alike (acos of the trace alone loses half the digits near 0), equal to |log3(E)|.
    """
    pin.forwardKinematics(model, data, q)
    (a, b, c, x), (d, e, f, y), (g, h, i, z), _ = \
        pin.updateFramePlacement(model, data, frame_id).homogeneous.tolist()
    (ta, tb, tc, tx), (td, te, tf, ty), (tg, th, ti, tz) = target_rows[:3]
    dx, dy, dz = x - tx, y - ty, z - tz
    # E = R^T T: E[j][k] = column j of R . column k of the target.
    e00 = a * ta + d * td + g * tg
    e11 = b * tb + e * te + h * th
    e22 = c * tc + f * tf + i * ti
    # vee(E^T - E) (the sign does not matter for the norm)
    v0 = (b * tc + e * tf + h * ti) - (c * tb + f * te + i * th)  # E12 - E21
    v1 = (c * ta + f * td + i * tg) - (a * tc + d * tf + g * ti)  # E20 - E02
    v2 = (a * tb + d * te + g * th) - (b * ta + e * td + h * tg)  # E01 - E10
    angle = math.atan2(0.5 * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2), 0.5 * (e00 + e11 + e22 - 1.0))
    return math.sqrt(dx * dx + dy * dy + dz * dz), angle
