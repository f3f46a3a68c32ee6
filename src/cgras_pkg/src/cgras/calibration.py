"""Calibration of the tank pose from the AprilTags on its rim (ROS-free, numpy + OpenCV).

Given one RGB image of the end-effector camera, its intrinsics K and the camera's pose in the
world at capture time (forward kinematics of the arm), `estimate_tank_pose`:

1. detects the tags (cv2.aruco, DICT_APRILTAG_36h11, sub-pixel corner refinement) and keeps
   those the cell description knows (ids and positions on the rim, tank frame);
2. solves the perspective-n-point problem on the corners of all tags jointly: the corners are
   coplanar (all plates rest on the rim), so IPPE gives the two candidate poses of a plane, the
   one with the smaller reprojection error is kept and refined with Levenberg-Marquardt;
3. composes T_world_tank = T_world_camera @ T_camera_tank.

It fails (`CalibrationResult.success` False, `reason` saying why) when no tag is seen, fewer than
`min_tags` known tags are seen, the RMS reprojection error exceeds `max_reprojection_error_px`, or
the estimate is implausibly far from the nominal pose.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional, Sequence

import numpy as np

from arm_commander.geometry import transforms as tf
from cgras.cell_model import Cell

__all__ = ["POSITION_TOLERANCE_M", "ROTATION_TOLERANCE_DEG", "CalibrationResult", "TagDetection", "detect_tags",
           "marker_object_points", "estimate_tank_pose", "pose_error"]

#: How close a calibration must come to the tank's true pose for a mission to count it good (the
#: mission runner's acceptance check and the run report's target).
POSITION_TOLERANCE_M = 0.005
ROTATION_TOLERANCE_DEG = 0.5

_DICTIONARIES = {"tag36h11": "DICT_APRILTAG_36h11"}


@dataclass(frozen=True)
class TagDetection:
    """One detected tag: its id and its four corners in pixels (OpenCV order: the tag image's
    top-left, top-right, bottom-right, bottom-left)."""

    tag_id: int
    corners: np.ndarray   # (4, 2)


@dataclass(frozen=True)
class CalibrationResult:
    """The outcome of one calibration.

    success: the estimate passed every check; `tank_pose` is then T_world_tank (4x4).
    reason: why it failed ("" on success).
    tag_ids: ids of the known tags used; `detected_ids`: every id detected.
    reprojection_error_px: RMS over the corners used (inf if no pose was computed).
    camera_from_tank: T_camera_tank (None without a pose).
    detections: every tag detected in the image (ids and corners), whatever the outcome.
    image_path: where the calibration image was saved ("" if it was not).
    """

    success: bool
    reason: str = ""
    tank_pose: Optional[np.ndarray] = field(default=None, compare=False)
    camera_from_tank: Optional[np.ndarray] = field(default=None, compare=False)
    tag_ids: tuple = ()
    detected_ids: tuple = ()
    reprojection_error_px: float = math.inf
    detections: tuple = field(default=(), compare=False)
    image_path: str = field(default="", compare=False)

    @property
    def tag_count(self) -> int:
        return len(self.tag_ids)

    def summary(self) -> str:
        if not self.success:
            return f"calibration failed: {self.reason}"
        xyzrpy = tf.matrix_to_xyzrpy(self.tank_pose)
        return (f"tank at xyz {np.round(xyzrpy[:3], 4).tolist()} rpy {np.round(xyzrpy[3:], 4).tolist()} from "
                f"{self.tag_count} tags {list(self.tag_ids)}, RMS reprojection error "
                f"{self.reprojection_error_px:.3f} px")


def _cv2():
    import cv2  # imported here: the scene and the tree do not need OpenCV
    return cv2


def detect_tags(rgb: np.ndarray, family: str = "tag36h11") -> list[TagDetection]:
    """Detect AprilTags of `family` in an RGB (H, W, 3) uint8 image, sorted by id."""
    cv2 = _cv2()
    image = np.asarray(rgb)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.dtype != np.uint8:
        raise ValueError(f"detect_tags: expected an RGB uint8 image (H, W, 3), got shape {image.shape} "
                         f"dtype {image.dtype}")
    if family not in _DICTIONARIES:
        raise ValueError(f"detect_tags: unsupported tag family {family!r} (known: {', '.join(_DICTIONARIES)})")
    gray = cv2.cvtColor(np.ascontiguousarray(image[:, :, :3]), cv2.COLOR_RGB2GRAY)
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, _DICTIONARIES[family]))
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.cornerRefinementWinSize = 3
    params.cornerRefinementMaxIterations = 50
    params.cornerRefinementMinAccuracy = 0.01
    detector = cv2.aruco.ArucoDetector(dictionary, params)
    corners, ids, _ = detector.detectMarkers(gray)
    if ids is None:
        return []
    found = [TagDetection(int(i), np.asarray(c, dtype=float).reshape(4, 2))
             for c, i in zip(corners, ids.ravel(), strict=False)]
    return sorted(found, key=lambda d: d.tag_id)


def marker_object_points(cell: Cell, tag_id: int) -> np.ndarray:
    """Corners (4x3, tank frame) of a tag's black square in OpenCV's order. The tag image is
    printed top edge towards tank +y, right edge towards +x (cgras.cell_model), so
    top-left is (-s, +s), top-right (+s, +s), bottom-right (+s, -s), bottom-left (-s, -s)."""
    tank = cell.tank
    centre = tank.marker_pose(tag_id)[:3, 3]
    s = tank.apriltags.size / 2.0
    offsets = np.array([[-s, s, 0.0], [s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0]])
    return centre + offsets


def _reprojection_rms(cv2, obj: np.ndarray, img: np.ndarray, rvec, tvec, K: np.ndarray) -> float:
    projected, _ = cv2.projectPoints(obj, rvec, tvec, K, None)
    residual = projected.reshape(-1, 2) - img
    return float(np.sqrt(np.mean(np.sum(residual ** 2, axis=1))))


def pose_error(estimate: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(position error [m], rotation error [rad]) between two 4x4 poses."""
    estimate = np.asarray(estimate, dtype=float)
    truth = np.asarray(truth, dtype=float)
    return (float(np.linalg.norm(estimate[:3, 3] - truth[:3, 3])),
            float(tf.rotation_angle(truth[:3, :3], estimate[:3, :3])))


def estimate_tank_pose(rgb: np.ndarray, K: Sequence[float], camera_pose_in_world: np.ndarray, cell: Cell, *,
                       min_tags: int = 3, max_reprojection_error_px: float = 2.0,
                       nominal_pose: Optional[np.ndarray] = None, max_deviation_m: float = 0.15,
                       max_deviation_rad: float = math.radians(15.0)) -> CalibrationResult:
    """Estimate T_world_tank from one image (see the module docstring).

    K: 3x3 intrinsics (or the 9 numbers of CameraInfo.K); the image is taken as undistorted.
    camera_pose_in_world: T_world_camera of the optical frame (z forward, REP-103) at capture.
    nominal_pose: if given, an estimate further than `max_deviation_*` from it fails.
    The result holds the detections (`CalibrationResult.detections`).
    """
    detections = detect_tags(rgb, cell.tank.apriltags.family)
    result = _estimate_from(detections, K, camera_pose_in_world, cell, min_tags=min_tags,
                            max_reprojection_error_px=max_reprojection_error_px, nominal_pose=nominal_pose,
                            max_deviation_m=max_deviation_m, max_deviation_rad=max_deviation_rad)
    return replace(result, detections=tuple(detections))


def _estimate_from(detections: list, K: Sequence[float], camera_pose_in_world: np.ndarray, cell: Cell, *,
                   min_tags: int, max_reprojection_error_px: float, nominal_pose: Optional[np.ndarray],
                   max_deviation_m: float, max_deviation_rad: float) -> CalibrationResult:
    # long: one estimation read top to bottom: the tags, solve PnP, pick the solution, check it.
    cv2 = _cv2()
    K_mat = np.asarray(K, dtype=float).reshape(3, 3)
    T_world_camera = np.asarray(camera_pose_in_world, dtype=float)
    tags = cell.tank.apriltags
    detected_ids = tuple(d.tag_id for d in detections)
    known = {m.id for m in tags.markers}
    used = [d for d in detections if d.tag_id in known]
    if not detections:
        return CalibrationResult(False, "no AprilTags detected in the image")
    if len(used) < min_tags:
        return CalibrationResult(False, f"only {len(used)} of the tank's tags detected (ids "
                                        f"{[d.tag_id for d in used]}; detected {list(detected_ids)}), "
                                        f"at least {min_tags} required",
                                 tag_ids=tuple(d.tag_id for d in used), detected_ids=detected_ids)
    obj = np.concatenate([marker_object_points(cell, d.tag_id) for d in used]).astype(np.float64)
    img = np.concatenate([d.corners for d in used]).astype(np.float64)
    # IPPE works in the plane's own frame (z = 0): shift the rim plane to the origin.
    plane_z = float(obj[0, 2])
    obj_plane = obj - np.array([0.0, 0.0, plane_z])
    best = None
    try:
        count, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj_plane, img, K_mat, None, flags=cv2.SOLVEPNP_IPPE)
    except cv2.error as exc:
        return CalibrationResult(False, f"PnP failed: {exc}", tag_ids=tuple(d.tag_id for d in used),
                                 detected_ids=detected_ids)
    for rvec, tvec in zip(rvecs[:count], tvecs[:count], strict=False):
        rvec, tvec = cv2.solvePnPRefineLM(obj_plane, img, K_mat, None, rvec.copy(), tvec.copy())
        error = _reprojection_rms(cv2, obj_plane, img, rvec, tvec, K_mat)
        R, _ = cv2.Rodrigues(rvec)
        in_front = (R @ obj_plane.T + tvec.reshape(3, 1))[2].min() > 0
        if in_front and (best is None or error < best[0]):
            best = (error, R, tvec.reshape(3))
    ids = tuple(d.tag_id for d in used)
    if best is None:
        return CalibrationResult(False, "PnP found no pose with the tags in front of the camera", tag_ids=ids,
                                 detected_ids=detected_ids)
    error, R, t = best
    T_camera_plane = tf.make_transform(t, R)
    T_camera_tank = T_camera_plane @ tf.make_transform((0.0, 0.0, -plane_z))
    T_world_tank = T_world_camera @ T_camera_tank
    if error > max_reprojection_error_px:
        return CalibrationResult(False, f"RMS reprojection error {error:.2f} px exceeds "
                                        f"{max_reprojection_error_px:g} px", T_world_tank, T_camera_tank, ids,
                                 detected_ids, error)
    if nominal_pose is not None:
        dp, dr = pose_error(T_world_tank, np.asarray(nominal_pose, dtype=float))
        if dp > max_deviation_m or dr > max_deviation_rad:
            return CalibrationResult(False, f"estimate is {dp:.3f} m / {math.degrees(dr):.1f} deg from the nominal "
                                            f"pose (limits {max_deviation_m:g} m / "
                                            f"{math.degrees(max_deviation_rad):g} deg): implausible",
                                     T_world_tank, T_camera_tank, ids, detected_ids, error)
    return CalibrationResult(True, "", T_world_tank, T_camera_tank, ids, detected_ids, error)
