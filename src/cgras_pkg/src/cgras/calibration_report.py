"""What the CGRAS task manager says about the tank's calibration (ROS-free): `CalibrationRecord`.

`calibration_record(scene, result)` is the content of the latched calibration topic
(cgras_pkg/TankCalibration, built from it by `cgras.ros.task_factory`): the tank pose the scene
uses now and where it comes from, and the latest `CalibrationResult` (success or why not, the
tags used and detected, the RMS reprojection error, NaN without a pose, every detection with its
corners, the calibration image's path if it was saved). The fields are the message's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Optional, Tuple

import numpy as np

__all__ = ["TagRecord", "CalibrationRecord", "calibration_record"]


@dataclass(frozen=True)
class TagRecord:
    """One tag seen in the calibration image (cgras_pkg/TagDetection)."""

    id: int
    corners_px: Tuple[float, ...]   # u0 v0 u1 v1 u2 v2 u3 v3, the detector's order
    used: bool                      # a known tag of the tank, used in the pose estimate


@dataclass(frozen=True)
class CalibrationRecord:
    """The fields of cgras_pkg/TankCalibration (without the header's stamp); `frame` is the
    header's frame_id, `tank_pose` T_world_tank (4x4)."""

    frame: str
    calibrated: bool
    source: str
    tank_frame: str
    tank_pose: np.ndarray
    has_result: bool = False
    success: bool = False
    reason: str = ""
    tag_ids: Tuple[int, ...] = ()
    detected_ids: Tuple[int, ...] = ()
    reprojection_error_px: float = math.nan
    detections: Tuple[TagRecord, ...] = ()
    image_path: str = ""


def _corners(corners: Any) -> Tuple[float, ...]:
    values = np.asarray(corners, dtype=float).reshape(-1)
    if values.shape != (8,):
        raise ValueError(f"calibration record: a tag's corners must be 4 (u, v) pairs, got {values.size} numbers")
    return tuple(float(v) for v in values)


def calibration_record(scene: Any, result: Optional[Any] = None) -> CalibrationRecord:
    """The record of the scene's tank pose and the latest calibration result (None: none yet).
    An infinite or missing reprojection error (no pose computed) is NaN."""
    pose_record = scene.tank_pose_record()
    frame = getattr(scene.cell, "frame", None) or "world"
    base = CalibrationRecord(frame=str(frame), calibrated=bool(scene.is_calibrated), source=str(pose_record.source),
                             tank_frame=str(scene.tank_frame), tank_pose=np.asarray(scene.tank_pose(), dtype=float))
    if result is None:
        return base
    used = {int(i) for i in result.tag_ids}
    error = float(result.reprojection_error_px)
    detections = tuple(TagRecord(int(d.tag_id), _corners(d.corners), int(d.tag_id) in used)
                       for d in getattr(result, "detections", ()))
    return replace(base, has_result=True, success=bool(result.success), reason=str(result.reason),
                   tag_ids=tuple(int(i) for i in result.tag_ids),
                   detected_ids=tuple(int(i) for i in result.detected_ids),
                   reprojection_error_px=error if math.isfinite(error) else math.nan,
                   detections=detections, image_path=str(getattr(result, "image_path", "") or ""))
