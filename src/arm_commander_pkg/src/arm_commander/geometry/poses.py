"""The one pose parser of the workspace: every format a user may give a pose in, to a 4x4.

Accepted (``parse_pose``):

* a 4x4 homogeneous matrix (array-like) or an object with ``homogeneous`` (``pinocchio.SE3``);
* ``[x, y, z, roll, pitch, yaw]`` (6 numbers) or ``[x, y, z, qx, qy, qz, qw]`` (7 numbers);
* a Pose-like object (``position.x/y/z``, ``orientation.x/y/z/w``: geometry_msgs/Pose or our
  look-alike) and a PoseStamped-like one (``header.frame_id`` + ``pose``), whose frame is
  returned.

Errors are raised as the caller's ``error`` class (``ValueError`` by default), naming the
argument and echoing the bad value cut to a readable length.
"""
from __future__ import annotations

import math
from typing import Any, Optional, Tuple, Type

import numpy as np

from arm_commander.geometry import transforms as tf
from arm_commander.validation.checks import finite_float, is_sequence, short_repr

__all__ = ["ROTATION_TOLERANCE", "attribute_path", "check_transform", "parse_pose", "pose_matrix", "unit_quaternion"]

#: Largest deviation from orthonormality of a rotation block (and of the last row of a 4x4 from
#: [0, 0, 0, 1]) accepted; within it, the nearest exact rotation is used.
ROTATION_TOLERANCE = 1e-6
_EYE3 = np.eye(3)


def check_transform(value: Any, name: str = "pose", *, error: Type[Exception] = ValueError,
                    tolerance: float = ROTATION_TOLERANCE) -> np.ndarray:
    """``value`` (4x4 array-like or ``pin.SE3``) as a new, exactly rigid 4x4 float array.

    Raises ``error`` for a wrong shape, NaN/inf, a last row other than [0, 0, 0, 1] or a rotation
    block that is not orthonormal with determinant +1 within ``tolerance``.
    """
    if hasattr(value, "homogeneous") and not isinstance(value, np.ndarray):
        return np.array(value.homogeneous, dtype=float)
    try:
        T = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{name}: not a numeric 4x4 matrix: {short_repr(value)}") from None
    if T.shape != (4, 4):
        raise error(f"{name}: expected a 4x4 homogeneous matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise error(f"{name}: contains NaN or inf: {T.tolist()}")
    if np.max(np.abs(T[3] - (0.0, 0.0, 0.0, 1.0))) > tolerance:
        raise error(f"{name}: last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    R = T[:3, :3]
    err = float(np.abs(R.T @ R - _EYE3).max())
    det = float(np.linalg.det(R))
    if err > tolerance or det <= 0.0:
        raise error(f"{name}: rotation block is not a proper rotation (max |R^T R - I| = {err:.3g}, "
                    f"det = {det:.6g}): {R.tolist()}")
    T[3] = (0.0, 0.0, 0.0, 1.0)
    if err > 1e-12:
        # Within tolerance but not exact (e.g. a float32 quaternion): use the nearest rotation,
        # so that solvers converging to 1e-9 aim at a reachable orientation.
        U, _, Vt = np.linalg.svd(R)
        T[:3, :3] = U @ Vt
    return T


def unit_quaternion(q: Any, name: str, *, error: Type[Exception] = ValueError,
                    norm_tolerance: Optional[float] = None) -> Tuple[float, float, float, float]:
    """``q`` ([x, y, z, w]) normalised; with ``norm_tolerance`` its norm must be 1 within it.

    A zero quaternion is always refused.
    """
    if not is_sequence(q) or len(q) != 4:
        raise error(f"{name}: expected a quaternion [x, y, z, w], got {short_repr(q)}")
    vals = [finite_float(v, f"{name}[{i}]", error=error) for i, v in enumerate(q)]
    norm = math.sqrt(sum(v * v for v in vals))
    if norm < 1e-9:
        # Worded so that callers checking "unit length" recognise a zero quaternion as well.
        raise error(f"{name}: quaternion {vals} has zero norm (not of unit length)")
    if norm_tolerance is not None and abs(norm - 1.0) > norm_tolerance:
        raise error(f"{name}: quaternion [x, y, z, w] = {vals} is not of unit length (norm {norm:.6g})")
    return (vals[0] / norm, vals[1] / norm, vals[2] / norm, vals[3] / norm)


def _attr(obj: Any, path: str, name: str, error: Type[Exception]) -> Any:
    for part in path.split("."):
        if not hasattr(obj, part):
            raise error(f"{name}: {type(obj).__name__} object has no attribute {part!r} (expected {path})")
        obj = getattr(obj, part)
    return obj


def attribute_path(obj: Any, path: str, name: str, *, error: Type[Exception] = ValueError) -> Any:
    """``obj.<path>`` (dotted, e.g. ``"header.frame_id"``) of a message-like object, or ``error``
    naming ``name`` and the missing attribute."""
    return _attr(obj, path, name, error)


def parse_pose(value: Any, name: str = "pose", *, error: Type[Exception] = ValueError,
               quaternion_norm_tolerance: Optional[float] = None,
               rotation_tolerance: float = ROTATION_TOLERANCE) -> Tuple[np.ndarray, Optional[str]]:
    """(4x4 transform, frame or None) of any accepted pose format (see the module docstring).

    The frame is the ``header.frame_id`` of a PoseStamped-like value (None when empty).
    ``quaternion_norm_tolerance`` None accepts any non-zero quaternion (normalised); a number
    requires a norm of 1 within it (hand-typed 0.707s are about 1e-4 off).
    """
    qtol = quaternion_norm_tolerance
    if value is None:
        raise error(f"{name}: expected a pose, got None")
    if hasattr(value, "pose") and hasattr(value, "header"):
        frame = _attr(value, "header.frame_id", name, error)
        if frame is not None and not isinstance(frame, str):
            raise error(f"{name}: header.frame_id must be a string, got {short_repr(frame)}")
        T, _ = parse_pose(value.pose, f"{name}.pose", error=error, quaternion_norm_tolerance=qtol)
        return T, (frame or None)
    if hasattr(value, "position") and hasattr(value, "orientation"):
        p = [finite_float(_attr(value, f"position.{a}", name, error), f"{name}.position.{a}", error=error)
             for a in "xyz"]
        q = [_attr(value, f"orientation.{a}", name, error) for a in "xyzw"]
        return tf.pose_to_matrix(p, unit_quaternion(q, f"{name}.orientation", error=error,
                                                    norm_tolerance=qtol)), None
    if hasattr(value, "homogeneous") or (isinstance(value, np.ndarray) and value.ndim == 2):
        return check_transform(value, name, error=error, tolerance=rotation_tolerance), None
    if is_sequence(value):
        vals = list(value)
        if len(vals) == 4 and all(is_sequence(r) for r in vals):
            return check_transform(value, name, error=error, tolerance=rotation_tolerance), None
        if len(vals) == 6:
            v = [finite_float(x, f"{name}[{i}]", error=error) for i, x in enumerate(vals)]
            return tf.xyzrpy_to_matrix(v), None
        if len(vals) == 7:
            p = [finite_float(x, f"{name}[{i}]", error=error) for i, x in enumerate(vals[:3])]
            return tf.pose_to_matrix(p, unit_quaternion(vals[3:], f"{name}[3:7]", error=error,
                                                        norm_tolerance=qtol)), None
        raise error(f"{name}: expected a 4x4 matrix, 6 numbers [x, y, z, roll, pitch, yaw] or 7 numbers "
                    f"[x, y, z, qx, qy, qz, qw], got {len(vals)}: {short_repr(value)}")
    raise error(f"{name}: expected a list of 6 (xyzrpy) or 7 (xyzq) numbers, a 4x4 matrix, a "
                f"Pose or a PoseStamped, got {type(value).__name__}: {short_repr(value)}")


def pose_matrix(value: Any, name: str = "pose", **options: Any) -> np.ndarray:
    """The 4x4 of :func:`parse_pose` (the frame, if any, is dropped)."""
    return parse_pose(value, name, **options)[0]
