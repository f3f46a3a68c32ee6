"""Perception error against the simulation's truth (used for scoring only, never for picking).

Each true object is matched to the nearest estimate within `match_radius` (xy). The position
error is that of the top face centre [mm] (xy distance, and |dz|); the yaw error [deg] respects
the object's symmetry: a box's yaw is defined modulo 180 deg (modulo 90 for a square footprint),
a cylinder has none.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from arm_commander.geometry import transforms as tf
from pickplace.perception.detector import vec3, wrap_yaw

__all__ = ["ObjectTruth", "ObjectError", "Score", "yaw_error", "score", "truth_from", "truths_of"]


@dataclass(frozen=True)
class ObjectTruth:
    """A true object: its name, shape, size (l, w, h) and its top face centre and yaw."""

    name: str
    shape: str
    size: Tuple[float, float, float]
    position: Tuple[float, float, float]
    yaw: float

    @property
    def yaw_period(self) -> Optional[float]:
        if self.shape == "cylinder":
            return None
        return math.pi / 2.0 if abs(self.size[0] - self.size[1]) < 1e-6 else math.pi


def truth_from(name: str, shape: str, size: Sequence[float], centre_pose: Any) -> ObjectTruth:
    """An ObjectTruth from an upright body's centre pose (4x4 matrix, [x, y, z, roll, pitch, yaw]
    or (position, quaternion xyzw)) and its size: the top face centre is h/2 above the centre."""
    if isinstance(centre_pose, tuple) and len(centre_pose) == 2:
        T = tf.pose_to_matrix(centre_pose[0], centre_pose[1])
    else:
        arr = np.asarray(centre_pose, dtype=float)
        T = arr if arr.shape == (4, 4) else tf.xyzrpy_to_matrix(arr)
    length, width, height = (float(s) for s in size)
    top = T[:3, 3] + T[:3, :3] @ np.array([0.0, 0.0, height / 2.0])
    yaw = math.atan2(T[1, 0], T[0, 0])
    if width > length:   # perception's x runs along the long side
        length, width, yaw = width, length, yaw + math.pi / 2.0
    return ObjectTruth(str(name), str(shape), (length, width, height), vec3(top), yaw)


def truths_of(sim_objects: Sequence[Any], where: Sequence[str] = ("on_belt",),
              at: Optional[float] = None) -> List[ObjectTruth]:
    """ObjectTruths of the simulation's objects (anything with name, shape, size, pose (4x4 of
    the centre) and, optionally, where, time, linear_velocity and yaw_rate), those whose `where`
    is in `where` only. With `at` (the image's time), each is moved by its velocity from its
    own `time` to `at`: a truth sampled a few steps before the image would otherwise count the
    belt's travel in between as perception error."""
    out = []
    for o in sim_objects:
        if getattr(o, "where", where[0] if where else None) not in where:
            continue
        truth = truth_from(o.name, o.shape, o.size, np.asarray(o.pose, dtype=float))
        stamp = getattr(o, "time", None)
        if at is not None and stamp is not None:
            dt = float(at) - float(stamp)
            v = np.asarray(getattr(o, "linear_velocity", (0.0, 0.0, 0.0)), dtype=float)
            truth = ObjectTruth(truth.name, truth.shape, truth.size, vec3(np.asarray(truth.position) + v * dt),
                                truth.yaw + float(getattr(o, "yaw_rate", 0.0)) * dt)
        out.append(truth)
    return out


def yaw_error(estimate: float, truth: float, period: Optional[float]) -> Optional[float]:
    """|estimate - truth| [rad] modulo the symmetry period (None: the shape has no yaw)."""
    if period is None:
        return None
    return abs(wrap_yaw(estimate - truth, period))


@dataclass(frozen=True)
class ObjectError:
    """One true object's errors [mm, deg] (None yaw: a cylinder; None estimate: missed)."""

    name: str
    estimate_id: Optional[Any]
    position_mm: Optional[float]
    height_mm: Optional[float]
    yaw_deg: Optional[float]


@dataclass
class Score:
    """Errors of one or more frames; summary() gives median / p95 / max."""

    errors: List[ObjectError] = field(default_factory=list)
    false_positives: int = 0

    def add(self, other: "Score") -> None:
        self.errors.extend(other.errors)
        self.false_positives += other.false_positives

    @property
    def missed(self) -> int:
        return sum(1 for e in self.errors if e.estimate_id is None)

    def summary(self) -> Dict[str, Any]:
        def stats(values: List[float]) -> Dict[str, Optional[float]]:
            if not values:
                return {"median": None, "p95": None, "max": None}
            a = np.asarray(values)
            return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "max": float(a.max())}
        return {"matched": len(self.errors) - self.missed, "missed": self.missed,
                "false_positives": self.false_positives,
                "position_mm": stats([e.position_mm for e in self.errors if e.position_mm is not None]),
                "yaw_deg": stats([e.yaw_deg for e in self.errors if e.yaw_deg is not None])}


def _get(obj: Any, name: str) -> Any:
    return obj[name] if isinstance(obj, Mapping) else getattr(obj, name)


def score(estimates: Sequence[Any], truths: Sequence[ObjectTruth], match_radius: float = 0.05) -> Score:
    """Match estimates (anything with position, yaw and an id: Detection, TrackedObject, a
    mapping) to the truths, nearest first, and measure their errors."""
    est_xy = [np.asarray(_get(e, "position"), dtype=float) for e in estimates]
    pairs = sorted((float(np.hypot(*(p[:2] - np.asarray(t.position[:2])))), i, j)
                   for j, t in enumerate(truths) for i, p in enumerate(est_xy))
    used_e, used_t, match = set(), set(), {}
    for distance, i, j in pairs:
        if distance > match_radius or i in used_e or j in used_t:
            continue
        used_e.add(i)
        used_t.add(j)
        match[j] = i
    result = Score(false_positives=len(estimates) - len(match))
    for j, truth in enumerate(truths):
        if j not in match:
            result.errors.append(ObjectError(truth.name, None, None, None, None))
            continue
        e = estimates[match[j]]
        p = est_xy[match[j]]
        err = yaw_error(float(_get(e, "yaw")), truth.yaw, truth.yaw_period)
        ident = _get(e, "id") if (isinstance(e, Mapping) and "id" in e) or hasattr(e, "id") else match[j]
        result.errors.append(ObjectError(
            truth.name, ident, 1000.0 * float(np.hypot(*(p[:2] - np.asarray(truth.position[:2])))),
            1000.0 * abs(float(p[2]) - truth.position[2]), None if err is None else math.degrees(err)))
    return result
