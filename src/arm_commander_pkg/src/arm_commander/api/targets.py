"""Compatibility re-export of the request types, which now live in three modules by concept:

* :mod:`arm_commander.api.poses`: :class:`TargetError`, the geometry_msgs look-alikes
  (Point, Quaternion, Pose, Header, PoseStamped) and pose / twist parsing;
* :mod:`arm_commander.api.constraints`: the path-constraint specs;
* :mod:`arm_commander.api.requests`: :class:`MoveRequest`, :class:`ServoRequest` and their
  validation.

New code imports from those modules; this one keeps ``arm_commander.api.targets`` imports
(applications, older branches) working.
"""
from __future__ import annotations

from arm_commander.api.constraints import (
    ConstraintSpec,
    JointConstraintSpec,
    OrientationConstraintSpec,
    PositionConstraintSpec,
    check_constraint,
    constraint_from_planning,
)
from arm_commander.api.poses import (
    Header,
    Point,
    Pose,
    PoseStamped,
    Quaternion,
    TargetError,
    format_like,
    parse_partial_rpy,
    parse_partial_xyz,
    parse_pose,
    parse_twist,
    pose_from_matrix,
)
from arm_commander.api.requests import (
    DEFAULT_CARTESIAN_STEP,
    DEFAULT_PLANNING_TIME,
    MoveKind,
    MoveRequest,
    PoseSpec,
    ServoRequest,
)

__all__ = [
    "TargetError", "MoveKind", "Point", "Quaternion", "Pose", "Header", "PoseStamped",
    "PoseSpec", "OrientationConstraintSpec", "PositionConstraintSpec", "JointConstraintSpec",
    "ConstraintSpec", "MoveRequest", "ServoRequest", "parse_pose", "parse_partial_xyz",
    "parse_partial_rpy", "parse_twist", "pose_from_matrix", "format_like", "check_constraint",
    "constraint_from_planning", "DEFAULT_PLANNING_TIME", "DEFAULT_CARTESIAN_STEP",
]
