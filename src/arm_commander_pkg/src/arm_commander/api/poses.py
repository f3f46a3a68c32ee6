"""The pose and twist values of the GeneralCommander API: geometry_msgs look-alikes and parsing.

Pose formats accepted wherever a pose is expected (:func:`parse_pose`, which is the workspace's
one pose parser, :func:`arm_commander.geometry.poses.parse_pose`, raising :class:`TargetError`):

* 6 numbers ``[x, y, z, roll, pitch, yaw]`` (fixed axes, as URDF),
* 7 numbers ``[x, y, z, qx, qy, qz, qw]`` (the quaternion of unit length within 1 %),
* a 4x4 homogeneous matrix (or ``pinocchio.SE3``),
* an object with ``position.{x,y,z}`` and ``orientation.{x,y,z,w}`` attributes
  (``geometry_msgs/Pose`` or :class:`Pose` here),
* an object with ``pose`` and ``header.frame_id`` (``geometry_msgs/PoseStamped`` or
  :class:`PoseStamped`); its frame is the pose's reference frame.

The small :class:`Point` / :class:`Quaternion` / :class:`Pose` / :class:`PoseStamped`
dataclasses mirror the attribute names of geometry_msgs, so code written against the published
arm_commander (``pose.pose.position.x``) keeps working without ROS. Both cores return them.

Every parse error is a :class:`TargetError` (a ``ValueError``) whose message names the
argument and the offending value (cut to a readable length).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, List, Optional, Tuple

import numpy as np

from arm_commander.geometry import poses as kernel_poses
from arm_commander.geometry import transforms as tf
from arm_commander.validation.checks import finite_float, is_sequence, optional_float, short_repr

__all__ = [
    "TargetError", "Point", "Quaternion", "Pose", "Header", "PoseStamped", "QUATERNION_NORM_TOLERANCE",
    "parse_pose", "parse_partial_xyz", "parse_partial_rpy", "parse_twist", "pose_from_matrix",
    "format_like", "frame_name", "merge_frames",
]

#: Largest deviation from unit length of a quaternion given by a caller: hand-typed
#: quaternions (0.707...) are a little off; within it they are normalised.
QUATERNION_NORM_TOLERANCE = 1e-2

OptFloat = Optional[float]
Twist = Tuple[float, float, float, float, float, float]


class TargetError(ValueError):
    """A move target or setting is malformed; the message names the argument and the value."""


# ------------------------------------------------------------------ geometry_msgs-like types
@dataclass
class Point:
    """A position (attribute names of geometry_msgs/Point)."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Quaternion:
    """An orientation [x, y, z, w] (attribute names of geometry_msgs/Quaternion)."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 1.0


@dataclass
class Pose:
    """A pose (attribute names of geometry_msgs/Pose), with list/matrix conversions."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)

    def as_xyzq(self) -> List[float]:
        """[x, y, z, qx, qy, qz, qw]."""
        p, o = self.position, self.orientation
        return [float(p.x), float(p.y), float(p.z), float(o.x), float(o.y), float(o.z), float(o.w)]

    def as_xyzrpy(self) -> List[float]:
        """[x, y, z, roll, pitch, yaw]."""
        return [float(v) for v in tf.matrix_to_xyzrpy(self.as_matrix())]

    def as_matrix(self) -> np.ndarray:
        """4x4 homogeneous transform."""
        return parse_pose(self, "pose")[0]


@dataclass
class Header:
    """Frame (and time stamp, seconds of robot time) of a stamped value."""

    frame_id: str = ""
    stamp: float = 0.0


@dataclass
class PoseStamped:
    """A pose in a named frame (attribute names of geometry_msgs/PoseStamped)."""

    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)

    def as_xyzq(self) -> List[float]:
        """[x, y, z, qx, qy, qz, qw] of the pose (in ``header.frame_id``)."""
        return self.pose.as_xyzq()

    def as_xyzrpy(self) -> List[float]:
        """[x, y, z, roll, pitch, yaw] of the pose (in ``header.frame_id``)."""
        return self.pose.as_xyzrpy()

    def as_matrix(self) -> np.ndarray:
        """4x4 homogeneous transform of the pose (in ``header.frame_id``)."""
        return self.pose.as_matrix()


def pose_from_matrix(T: np.ndarray) -> Pose:
    """A :class:`Pose` of a 4x4 transform (quaternion with w >= 0)."""
    p, q = tf.matrix_to_pose(T)
    return Pose(Point(*(float(v) for v in p)), Quaternion(*(float(v) for v in q)))


# ------------------------------------------------------------------ parsing
def parse_pose(value: Any, name: str = "pose") -> Tuple[np.ndarray, Optional[str]]:
    """(4x4 transform, frame or None) of any accepted pose format (see the module docstring).

    The frame is the ``header.frame_id`` of a PoseStamped (None when empty), else None.
    Raises TargetError naming ``name`` and the value for anything else.
    """
    return kernel_poses.parse_pose(value, name, error=TargetError,
                                   quaternion_norm_tolerance=QUATERNION_NORM_TOLERANCE)


def format_like(template: Any, T: np.ndarray, frame: str) -> Any:
    """``T`` (a 4x4 pose in ``frame``) in the same format as ``template`` (a pose as the caller
    gave it): 6 -> xyzrpy list, 7 -> xyzq list, 4x4 -> matrix, Pose -> :class:`Pose`,
    PoseStamped -> :class:`PoseStamped` in ``frame``."""
    if hasattr(template, "pose") and hasattr(template, "header"):
        return PoseStamped(Header(frame), pose_from_matrix(T))
    if hasattr(template, "position") and hasattr(template, "orientation"):
        return pose_from_matrix(T)
    if isinstance(template, np.ndarray) and template.shape == (4, 4):
        return np.array(T, dtype=float)
    if is_sequence(template) and len(template) == 6:
        return [float(v) for v in tf.matrix_to_xyzrpy(T)]
    return pose_from_matrix(T).as_xyzq()


def parse_partial_xyz(x: Any, y: Any, z: Any, name: str = "position") -> Tuple[OptFloat, OptFloat, OptFloat]:
    """(x, y, z) with None kept (= current value); TargetError for non-finite values."""
    return (optional_float(x, f"{name}.x", error=TargetError), optional_float(y, f"{name}.y", error=TargetError),
            optional_float(z, f"{name}.z", error=TargetError))


def parse_partial_rpy(roll: Any, pitch: Any, yaw: Any,
                      name: str = "orientation") -> Tuple[OptFloat, OptFloat, OptFloat]:
    """(roll, pitch, yaw) with None kept (= current value); TargetError for non-finite values."""
    return (optional_float(roll, f"{name}.roll", error=TargetError),
            optional_float(pitch, f"{name}.pitch", error=TargetError),
            optional_float(yaw, f"{name}.yaw", error=TargetError))


def parse_twist(value: Any, name: str = "twist") -> Tuple[Twist, Optional[str]]:
    """((vx, vy, vz, wx, wy, wz), frame or None) of 6 numbers, a Twist-like object
    (``linear.{x,y,z}``, ``angular.{x,y,z}``) or a TwistStamped-like one (``twist``, ``header``)."""
    if value is None:
        raise TargetError(f"{name}: expected a twist, got None")
    if hasattr(value, "twist") and hasattr(value, "header"):
        frame = kernel_poses.attribute_path(value, "header.frame_id", name, error=TargetError)
        tw, _ = parse_twist(value.twist, f"{name}.twist")
        return tw, frame_name(frame, f"{name}.header.frame_id")
    if hasattr(value, "linear") and hasattr(value, "angular"):
        vals = [finite_float(kernel_poses.attribute_path(value, f"{part}.{a}", name, error=TargetError),
                             f"{name}.{part}.{a}", error=TargetError)
                for part in ("linear", "angular") for a in "xyz"]
        return _twist(vals), None
    if is_sequence(value) and len(value) == 6:
        return _twist([finite_float(v, f"{name}[{i}]", error=TargetError) for i, v in enumerate(value)]), None
    raise TargetError(f"{name}: expected 6 numbers [vx, vy, vz, wx, wy, wz] or a Twist, got {short_repr(value)}")


def _twist(vals: List[float]) -> Twist:
    return (vals[0], vals[1], vals[2], vals[3], vals[4], vals[5])


def frame_name(frame: Any, name: str = "reference_frame") -> Optional[str]:
    """A frame name, None for None or "" (= the planning frame); TargetError for a non-string."""
    if frame is None or frame == "":
        return None
    if not isinstance(frame, str):
        raise TargetError(f"{name}: expected a frame name (str), got {short_repr(frame)}")
    return frame


def merge_frames(explicit: Optional[str], stamped: Optional[str], name: str) -> Optional[str]:
    """The frame of a stamped pose and an explicit reference_frame must agree when both are given."""
    if explicit is not None and stamped is not None and explicit != stamped:
        raise TargetError(f"{name}: the PoseStamped is in frame {stamped!r} but reference_frame is "
                          f"{explicit!r}; give one of them")
    return explicit if explicit is not None else stamped
