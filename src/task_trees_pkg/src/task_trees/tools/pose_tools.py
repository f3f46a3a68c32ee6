"""Pose helpers with the names of the published `task_trees.tools.pose_tools`, ROS-free.

Poses are lists (xyzrpy: 6 numbers, xyzq: 7 numbers with the quaternion x, y, z, w) or objects
with `position` / `orientation` (geometry_msgs or `arm_commander.api.poses.Pose`) or `pose`
(PoseStamped). Regions use the published order: [min_x, min_y, max_x, max_y] or
[min_x, min_y, min_z, max_x, max_y, max_z]. The misspelled published names (`..._tolerence`)
are kept as aliases of `..._tolerance`.
"""
from __future__ import annotations

import math
from typing import Any, Optional, Sequence

import numpy as np

from arm_commander.api.poses import Header, Point, Pose, PoseStamped, Quaternion
from arm_commander.geometry import transforms as tf
from arm_commander.validation.checks import finite_vector, short_repr


def list_to_xyzq(pose: Sequence[float]) -> list[float]:
    """xyzrpy or xyzq -> a new xyzq list."""
    values = _pose_list(pose, "pose")
    if len(values) == 7:
        return values
    return values[:3] + [float(q) for q in tf.rpy_to_quaternion(values[3:])]


def list_to_xyzrpy(pose: Sequence[float]) -> list[float]:
    """xyzrpy or xyzq -> a new xyzrpy list."""
    values = _pose_list(pose, "pose")
    if len(values) == 6:
        return values
    return values[:3] + [float(a) for a in tf.quaternion_to_rpy(values[3:])]


def list_to_pose(pose: Sequence[float]) -> Pose:
    """xyzrpy or xyzq -> a Pose."""
    xyzq = list_to_xyzq(pose)
    return Pose(Point(*xyzq[:3]), Quaternion(*xyzq[3:]))


def list_to_pose_stamped(pose: Sequence[float], frame: str) -> PoseStamped:
    """xyzrpy or xyzq in `frame` -> a PoseStamped (stamp 0: 'the latest')."""
    if not isinstance(frame, str) or not frame:
        raise ValueError(f"list_to_pose_stamped: frame must be a frame name, got {short_repr(frame)}")
    return PoseStamped(Header(frame_id=frame), list_to_pose(pose))


def pose_to_xyzq(pose: Any) -> list[float]:
    """A Pose or PoseStamped (ours or geometry_msgs) -> xyzq."""
    inner = getattr(pose, "pose", pose)
    try:
        p, o = inner.position, inner.orientation
        return [float(v) for v in (p.x, p.y, p.z, o.x, o.y, o.z, o.w)]
    except AttributeError:
        raise ValueError(f"pose_to_xyzq: expected a Pose or PoseStamped, got {short_repr(pose)}") from None


def pose_to_xyzrpy(pose: Any) -> list[float]:
    """A Pose or PoseStamped -> xyzrpy."""
    return list_to_xyzrpy(pose_to_xyzq(pose))


def same_rpy_with_tolerance(rpy_1: Sequence[float], rpy_2: Sequence[float], tolerance: float = 0.01) -> bool:
    """True if the two orientations differ by less than `tolerance` (the rotation angle between them, rad)."""
    if len(rpy_1) != 3 or len(rpy_2) != 3:
        return False
    return tf.rotation_angle(tf.rpy_to_matrix(rpy_1), tf.rpy_to_matrix(rpy_2)) < tolerance


def same_xyz_with_tolerance(xyz_1: Sequence[float], xyz_2: Sequence[float], tolerance: float = 0.01) -> bool:
    """True if the two positions are closer than `tolerance` (m)."""
    if len(xyz_1) != 3 or len(xyz_2) != 3:
        return False
    return math.dist(xyz_1, xyz_2) < tolerance


def same_pose_with_tolerance(pose_1: Any, pose_2: Any, tolerance: float = 0.01) -> bool:
    """True if position and orientation agree within `tolerance` (lists or Pose objects)."""
    a, b = _as_xyzrpy(pose_1, "pose_1"), _as_xyzrpy(pose_2, "pose_2")
    return same_xyz_with_tolerance(a[:3], b[:3], tolerance) and same_rpy_with_tolerance(a[3:], b[3:], tolerance)


def same_joint_values_with_tolerance(joint_values_1: Sequence[float], joint_values_2: Sequence[float],
                                     tolerance: float = 0.1) -> bool:
    """True if every joint differs by at most `tolerance`."""
    if len(joint_values_1) != len(joint_values_2):
        return False
    return all(abs(float(a) - float(b)) <= tolerance for a, b in zip(joint_values_1, joint_values_2, strict=True))


same_rpy_with_tolerence = same_rpy_with_tolerance            # the published spellings
same_xyz_with_tolerence = same_xyz_with_tolerance
same_pose_with_tolerence = same_pose_with_tolerance
same_joint_values_with_tolerence = same_joint_values_with_tolerance


def in_region(point: Optional[Sequence[float]], bbox_as_list: Optional[Sequence[float]]) -> bool:
    """True if (x, y) is in a 2-D region [min_x, min_y, max_x, max_y], or (x, y, z) in a 3-D one
    [min_x, min_y, min_z, max_x, max_y, max_z] (bounds included). False for a malformed region."""
    if not isinstance(bbox_as_list, (list, tuple)) or not isinstance(point, (list, tuple)):
        return False
    half = len(bbox_as_list) // 2
    if len(bbox_as_list) not in (4, 6) or len(point) < half:
        return False
    return all(bbox_as_list[i] <= point[i] <= bbox_as_list[i + half] for i in range(half))


def overlap_regions(bbox1_as_list: Any, bbox2_as_list: Any) -> bool:
    """True if two regions of the same dimension (published order) overlap with a positive area/volume."""
    if not isinstance(bbox1_as_list, (list, tuple)) or not isinstance(bbox2_as_list, (list, tuple)):
        return False
    if len(bbox1_as_list) != len(bbox2_as_list) or len(bbox1_as_list) not in (4, 6):
        return False
    half = len(bbox1_as_list) // 2
    return all(bbox1_as_list[i] < bbox2_as_list[i + half] and bbox2_as_list[i] < bbox1_as_list[i + half]
               for i in range(half))


def _pose_list(pose: Any, name: str) -> list[float]:
    if not isinstance(pose, (list, tuple, np.ndarray)) or len(pose) not in (6, 7):
        raise ValueError(f"{name}: expected a list of 6 (xyzrpy) or 7 (xyzq) numbers, got {short_repr(pose)}")
    return [float(v) for v in finite_vector(pose, len(pose), name)]


def _as_xyzrpy(pose: Any, name: str) -> list[float]:
    if isinstance(pose, (list, tuple, np.ndarray)):
        return list_to_xyzrpy(list(pose))
    if hasattr(pose, "header"):
        raise ValueError(f"{name}: compare Poses, not PoseStamped (their frames may differ)")
    return pose_to_xyzrpy(pose)
