"""cgras_pkg/TankCalibration <-> the ROS-free record (`cgras.calibration_report.CalibrationRecord`).

`calibration_message(record, stamp)` is what the CGRAS task manager's ROS edge publishes;
`calibration_of_message(msg)` the plain dict the mission runners read (the tank pose as a 4x4
list, a NaN error as None).
"""
from __future__ import annotations

import math
from typing import Any, Dict, Optional

import numpy as np
import rospy
from cgras_pkg.msg import TagDetection, TankCalibration
from geometry_msgs.msg import Point, Pose, Quaternion

from arm_commander.geometry import transforms as tf
from cgras.calibration_report import CalibrationRecord

__all__ = ["calibration_message", "calibration_of_message", "pose_message", "pose_matrix"]


def pose_message(matrix: Any) -> Any:
    """A geometry_msgs/Pose of a 4x4 transform."""
    position, q = tf.matrix_to_pose(np.asarray(matrix, dtype=float))
    return Pose(position=Point(*[float(v) for v in position]), orientation=Quaternion(*[float(v) for v in q]))


def pose_matrix(pose: Any) -> np.ndarray:
    """The 4x4 transform of a geometry_msgs/Pose."""
    p, q = pose.position, pose.orientation
    return tf.pose_to_matrix((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


def calibration_message(record: CalibrationRecord, stamp: Optional[float] = None) -> Any:
    """The TankCalibration message of a record (header: `stamp` s, default now; the record's frame)."""
    msg = TankCalibration(calibrated=record.calibrated, source=record.source, tank_frame=record.tank_frame,
                          tank_pose=pose_message(record.tank_pose), has_result=record.has_result,
                          success=record.success, reason=record.reason, tag_ids=list(record.tag_ids),
                          detected_ids=list(record.detected_ids),
                          reprojection_error_px=float(record.reprojection_error_px),
                          detections=[TagDetection(id=d.id, corners_px=list(d.corners_px), used=d.used)
                                      for d in record.detections],
                          image_path=record.image_path)
    msg.header.stamp = rospy.Time.from_sec(rospy.get_time() if stamp is None else max(0.0, stamp))
    msg.header.frame_id = record.frame
    return msg


def calibration_of_message(msg: Any) -> Dict[str, Any]:
    """The dict of a TankCalibration message (the mission runners' summary reads it)."""
    error = float(msg.reprojection_error_px)
    T = pose_matrix(msg.tank_pose)
    return {"frame": msg.header.frame_id, "calibrated": bool(msg.calibrated), "source": msg.source,
            "tank_frame": msg.tank_frame, "tank_pose_matrix": T.tolist(),
            "tank_pose_xyzrpy": [float(v) for v in tf.matrix_to_xyzrpy(T)], "has_result": bool(msg.has_result),
            "success": bool(msg.success), "reason": msg.reason, "tag_ids": list(msg.tag_ids),
            "detected_ids": list(msg.detected_ids), "reprojection_error_px": error if math.isfinite(error) else None,
            "detections": [{"id": int(d.id), "corners_px": list(d.corners_px), "used": bool(d.used)}
                           for d in msg.detections],
            "image_path": msg.image_path, "stamp": msg.header.stamp.to_sec()}
