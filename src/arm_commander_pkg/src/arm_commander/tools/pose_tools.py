"""The published ``arm_commander.tools.pose_tools``: pose format conversions and comparisons.

Built on the geometry kernel (:mod:`arm_commander.geometry`); rpy are fixed-axis roll, pitch,
yaw (``tf.transformations``' default ``sxyz``, URDF's). Poses returned are the commander API's
geometry_msgs look-alikes (:mod:`arm_commander.api.poses`, what both cores return); the same
functions returning genuine geometry_msgs are in :mod:`arm_commander.tools.ros.pose_tools`.
Inputs may be genuine messages or look-alikes (read by field names).

Deliberate differences from the published functions:

* ``list_to_pose_stamped`` stamps 0.0 (no ROS clock here; tf reads 0 as "the latest"); the
  ROS variant stamps ``rospy.Time.now()`` once a node is initialised (the published required one).
* ``same_rpy_with_tolerence`` sums the absolute components of the rotation vector between the
  two orientations; the published summed the absolute Euler angles of that rotation. Both agree
  to first order (tolerances are small), ours has no singularity near pitch = +-pi/2.
* Bad input raises :class:`~arm_commander.tools.moveit_tools.ToolInputError` (a ValueError and
  an AssertionError, as the published raised) naming the argument and the value.
"""
from __future__ import annotations

import math
from typing import Any, List, Sequence

import numpy as np

from arm_commander.api.poses import Header, Point, Pose, PoseStamped, Quaternion, parse_pose, pose_from_matrix
from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import attribute_path, unit_quaternion
from arm_commander.tools.messages import PointStamped, Transform, TransformStamped, Vector3
from arm_commander.tools.moveit_tools import ToolInputError
from arm_commander.validation.checks import finite_float, is_sequence, short_repr

__all__ = ["list_to_pose", "list_to_pose_stamped", "pose_to_xyzq", "pose_to_xyzrpy", "list_to_xyzq",
           "list_to_xyzrpy", "transform_to_pose_stamped", "pose_stamped_to_transform_stamped",
           "pose_stamped_to_point_stamped", "same_rpy_with_tolerence", "same_xyz_with_tolerence",
           "same_pose_with_tolerence", "same_joint_values_with_tolerence"]


def _pose_list(pose: Any, name: str) -> List[float]:
    if not is_sequence(pose) or len(pose) not in (6, 7):
        raise ToolInputError(f"{name}: expected a list of 6 (xyzrpy) or 7 (xyzq) numbers, got {short_repr(pose)}")
    values = [finite_float(v, f"{name}[{i}]", error=ToolInputError) for i, v in enumerate(pose)]
    if len(values) == 7:
        unit_quaternion(values[3:], f"{name}[3:7]", error=ToolInputError)
    return values


def list_to_xyzq(pose: Sequence[float]) -> List[float]:
    """[x, y, z, qx, qy, qz, qw] of a pose given as xyzrpy (6) or xyzq (7, returned as given)."""
    values = _pose_list(pose, "pose")
    if len(values) == 7:
        return values
    return values[:3] + [float(v) for v in tf.rpy_to_quaternion(values[3:])]


def list_to_xyzrpy(pose: Sequence[float]) -> List[float]:
    """[x, y, z, roll, pitch, yaw] of a pose given as xyzrpy (6, returned as given) or xyzq (7)."""
    values = _pose_list(pose, "pose")
    if len(values) == 6:
        return values
    q = unit_quaternion(values[3:], "pose[3:7]", error=ToolInputError)
    return values[:3] + [float(v) for v in tf.quaternion_to_rpy(q)]


def list_to_pose(pose: Sequence[float]) -> Pose:
    """A Pose of a pose given as xyzrpy (6) or xyzq (7)."""
    xyzq = list_to_xyzq(pose)
    return Pose(Point(*xyzq[:3]), Quaternion(*xyzq[3:]))


def list_to_pose_stamped(pose: Sequence[float], frame: str) -> PoseStamped:
    """A PoseStamped in ``frame`` of a pose given as xyzrpy (6) or xyzq (7)."""
    if not isinstance(frame, str) or not frame:
        raise ToolInputError(f"list_to_pose_stamped: frame must be a non-empty string, got {short_repr(frame)}")
    return PoseStamped(Header(frame, 0.0), list_to_pose(pose))


def _message_pose(pose: Any, name: str) -> Any:
    """The Pose of a Pose- or PoseStamped-like message (refusing lists: the published did too)."""
    if pose is None:
        raise ToolInputError(f"{name}: expected a Pose or PoseStamped, got None")
    if hasattr(pose, "pose") and hasattr(pose, "header"):
        pose = pose.pose
    if not (hasattr(pose, "position") and hasattr(pose, "orientation")):
        raise ToolInputError(f"{name}: expected a Pose or PoseStamped, got {type(pose).__name__}: "
                             f"{short_repr(pose)}")
    return pose


def pose_to_xyzq(pose: Any) -> List[float]:
    """[x, y, z, qx, qy, qz, qw] of a Pose or PoseStamped (genuine or look-alike)."""
    T, _ = parse_pose(_message_pose(pose, "pose"), "pose")
    p, q = tf.matrix_to_pose(T)
    # The quaternion as the message holds it (normalised), not flipped to w >= 0.
    msg = _message_pose(pose, "pose").orientation
    given = np.array([float(msg.x), float(msg.y), float(msg.z), float(msg.w)])
    q = given / np.linalg.norm(given)
    return [float(v) for v in p] + [float(v) for v in q]


def pose_to_xyzrpy(pose: Any) -> List[float]:
    """[x, y, z, roll, pitch, yaw] of a Pose or PoseStamped (genuine or look-alike)."""
    T, _ = parse_pose(_message_pose(pose, "pose"), "pose")
    return [float(v) for v in tf.matrix_to_xyzrpy(T)]


def transform_to_pose_stamped(transform: Any) -> PoseStamped:
    """The PoseStamped (in ``header.frame_id``) of a TransformStamped's transform."""
    t = attribute_path(transform, "transform.translation", "transform", error=ToolInputError)
    r = attribute_path(transform, "transform.rotation", "transform", error=ToolInputError)
    header = attribute_path(transform, "header", "transform", error=ToolInputError)
    T, _ = parse_pose(Pose(Point(t.x, t.y, t.z), Quaternion(r.x, r.y, r.z, r.w)), "transform.transform")
    return PoseStamped(Header(str(header.frame_id), _seconds(header)), pose_from_matrix(T))


def pose_stamped_to_transform_stamped(pose_stamped: Any, reference_frame: str) -> TransformStamped:
    """The TransformStamped placing child frame ``reference_frame`` at ``pose_stamped`` (in its
    header's frame). (The published name: the argument is the child frame's name.)"""
    T, frame = parse_pose(pose_stamped, "pose_stamped")
    p, q = tf.matrix_to_pose(T)
    header = Header(frame or "", _seconds(getattr(pose_stamped, "header", None)))
    return TransformStamped(header, str(reference_frame), Transform(Vector3(*(float(v) for v in p)),
                                                                   Quaternion(*(float(v) for v in q))))


def pose_stamped_to_point_stamped(pose_stamped: Any) -> PointStamped:
    """The PointStamped of a PoseStamped's position."""
    T, frame = parse_pose(pose_stamped, "pose_stamped")
    return PointStamped(Header(frame or "", _seconds(getattr(pose_stamped, "header", None))),
                        Point(*(float(v) for v in T[:3, 3])))


def _seconds(header: Any) -> float:
    stamp = getattr(header, "stamp", 0.0)
    if hasattr(stamp, "to_sec"):
        return float(stamp.to_sec())
    return float(stamp) if isinstance(stamp, (int, float)) and not isinstance(stamp, bool) else 0.0


# ------------------------------------------------------------------ comparisons
def same_rpy_with_tolerence(rpy_1: Sequence[float], rpy_2: Sequence[float], tolerance: float = 0.01) -> bool:
    """Whether two rpy orientations differ by less than ``tolerance`` (the sum of the absolute
    components of the rotation vector between them); False unless both have 3 values."""
    if not is_sequence(rpy_1) or not is_sequence(rpy_2) or len(rpy_1) != 3 or len(rpy_2) != 3:
        return False
    a = [finite_float(v, f"rpy_1[{i}]", error=ToolInputError) for i, v in enumerate(rpy_1)]
    b = [finite_float(v, f"rpy_2[{i}]", error=ToolInputError) for i, v in enumerate(rpy_2)]
    tol = finite_float(tolerance, "tolerance", error=ToolInputError, non_negative=True)
    R = tf.rpy_to_matrix(b) @ tf.rpy_to_matrix(a).T
    return float(np.sum(np.abs(tf.rotation_vector(R)))) < tol


def same_xyz_with_tolerence(xyz_1: Sequence[float], xyz_2: Sequence[float], tolerance: float = 0.01) -> bool:
    """Whether two positions are less than ``tolerance`` apart; False unless both have 3 values."""
    if not is_sequence(xyz_1) or not is_sequence(xyz_2) or len(xyz_1) != 3 or len(xyz_2) != 3:
        return False
    a = [finite_float(v, f"xyz_1[{i}]", error=ToolInputError) for i, v in enumerate(xyz_1)]
    b = [finite_float(v, f"xyz_2[{i}]", error=ToolInputError) for i, v in enumerate(xyz_2)]
    return math.dist(a, b) < finite_float(tolerance, "tolerance", error=ToolInputError, non_negative=True)


def _as_xyzrpy(pose: Any, name: str) -> List[float]:
    if hasattr(pose, "header") and hasattr(pose, "pose"):
        raise ToolInputError(f"{name}: a PoseStamped is not compared (its frame may differ): give its .pose")
    if hasattr(pose, "position") and hasattr(pose, "orientation"):
        return pose_to_xyzrpy(pose)
    if is_sequence(pose):
        return list_to_xyzrpy(pose)
    raise ToolInputError(f"{name}: expected a Pose or a list of 6/7 numbers, got {short_repr(pose)}")


def same_pose_with_tolerence(pose_1: Any, pose_2: Any, tolerance: float = 0.01) -> bool:
    """Whether two poses (Pose or lists of 6/7 numbers) agree in position and orientation within
    ``tolerance``."""
    a, b = _as_xyzrpy(pose_1, "pose_1"), _as_xyzrpy(pose_2, "pose_2")
    return same_xyz_with_tolerence(a[:3], b[:3], tolerance) and same_rpy_with_tolerence(a[3:], b[3:], tolerance)


def same_joint_values_with_tolerence(joint_values_1: Sequence[float], joint_values_2: Sequence[float],
                                     tolerance: float = 0.1) -> bool:
    """Whether two joint vectors have the same length and differ by at most ``tolerance`` per joint."""
    if len(joint_values_1) != len(joint_values_2):
        return False
    tol = finite_float(tolerance, "tolerance", error=ToolInputError, non_negative=True)
    return all(abs(finite_float(a, f"joint_values_1[{i}]", error=ToolInputError)
                   - finite_float(b, f"joint_values_2[{i}]", error=ToolInputError)) <= tol
               for i, (a, b) in enumerate(zip(joint_values_1, joint_values_2, strict=True)))
