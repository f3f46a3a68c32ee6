"""The published ``arm_commander.tools.moveit_tools``: path-constraint builders and code maps.

The builders return moveit_msgs look-alikes (:mod:`arm_commander.tools.messages`), which
``GeneralCommander.add_path_constraints`` accepts as it accepts the genuine messages;
:mod:`arm_commander.tools.ros.moveit_tools` offers the same functions returning genuine
moveit_msgs. Poses may be given as PoseStamped / Pose (genuine or ours) or as lists of 6
(xyzrpy) or 7 (xyzq) numbers.

Deliberate differences from the published functions (each logged or documented):

* ``create_path_joint_constraint(joint, min, max)`` bounds the joint to [min, max] as its
  documentation says; the published code set ``position=min, tolerance_above=max,
  tolerance_below=0``, i.e. [min, min + max]. Where the two differ (min != 0) a warning says so.
* ``create_path_orientation_constraint`` sets ``parameterization = ROTATION_VECTOR``, the
  parameterisation our planner enforces (the published left MoveIt's Euler-angle default).
* ``create_position_constraint`` does not extend the caller's ``xyz`` list (the published
  appended three zeros to it).
* ``create_code_to_string_map(cls, keep_full_uppercase=False)`` maps every public constant; the
  published returned an empty map then.
* Bad input raises :class:`ToolInputError` (a ValueError and, as the published raised, an
  AssertionError) naming the argument and the value; nothing is printed.
"""
from __future__ import annotations

import logging
from typing import Any, Dict, List, Sequence

from arm_commander.api.poses import TargetError, parse_pose, pose_from_matrix
from arm_commander.geometry import transforms as tf
from arm_commander.tools.messages import (
    BoundingVolume,
    GoalStatus,
    Header,
    JointConstraint,
    MoveItErrorCodes,
    OrientationConstraint,
    Pose,
    PositionConstraint,
    SolidPrimitive,
    Vector3,
)
from arm_commander.validation.checks import finite_float, is_sequence, short_repr

__all__ = ["ToolInputError", "create_path_orientation_constraint", "create_path_joint_constraint",
           "create_position_constraint_on_link_orientation", "create_position_constraint",
           "create_position_constraint_from_bbox", "create_code_to_string_map", "MOVEIT_ERROR_CODE_MAP",
           "GOAL_STATUS_MAP"]

_log = logging.getLogger(__name__)


class ToolInputError(TargetError, AssertionError):
    """Bad input to a tool function (a ValueError; an AssertionError as the published raised)."""


def _stamped(pose: Any, name: str, frame: str = "") -> tuple:
    """(header, Pose) of a PoseStamped-like value, or of a Pose / list in ``frame``."""
    T, stamped_frame = parse_pose(pose, name)
    header = Header(stamped_frame or frame)
    stamp = getattr(getattr(pose, "header", None), "stamp", None)
    if isinstance(stamp, (int, float)) and not isinstance(stamp, bool):
        header.stamp = float(stamp)
    elif stamp is not None and hasattr(stamp, "to_sec"):
        header.stamp = float(stamp.to_sec())
    return header, pose_from_matrix(T)


def _name(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value:
        raise ToolInputError(f"{what}: expected a non-empty string, got {short_repr(value)}")
    return value


def _tolerance(value: Any, name: str) -> float:
    return finite_float(value, name, error=ToolInputError, positive=True)


def _numbers(values: Any, length: int, name: str) -> List[float]:
    if not is_sequence(values) or len(values) != length:
        raise ToolInputError(f"{name}: expected {length} numbers, got {short_repr(values)}")
    return [finite_float(v, f"{name}[{i}]", error=ToolInputError) for i, v in enumerate(values)]


# ------------------------------------------------------------------ constraint builders
def create_path_orientation_constraint(link_name: str, current_pose: Any, x_axis: float, y_axis: float,
                                       z_axis: float) -> OrientationConstraint:
    """Keep ``link_name`` within the tolerances [rad] about the x, y, z axes of the orientation
    of ``current_pose`` (a PoseStamped: its frame is the constraint's). A tolerance of pi or more
    (the published idiom 6.28) leaves that axis free."""
    header, pose = _stamped(current_pose, "current_pose")
    c = OrientationConstraint(header=header, orientation=pose.orientation, link_name=_name(link_name, "link_name"))
    c.absolute_x_axis_tolerance = _tolerance(x_axis, "x_axis")
    c.absolute_y_axis_tolerance = _tolerance(y_axis, "y_axis")
    c.absolute_z_axis_tolerance = _tolerance(z_axis, "z_axis")
    c.parameterization = OrientationConstraint.ROTATION_VECTOR
    c.weight = 1.0
    return c


def create_path_joint_constraint(joint_name: str, min_value: float, max_value: float) -> JointConstraint:
    """Keep ``joint_name`` within [``min_value``, ``max_value``] (see the module docstring for the
    difference from the published [min, min + max])."""
    lo = finite_float(min_value, "min_value", error=ToolInputError)
    hi = finite_float(max_value, "max_value", error=ToolInputError)
    if lo > hi:
        raise ToolInputError(f"create_path_joint_constraint: min_value {lo} exceeds max_value {hi}")
    if lo != 0.0:
        _log.warning("create_path_joint_constraint(%r, %g, %g): bounds the joint to [%g, %g] as documented; "
                     "the published arm_commander bounded it to [%g, %g] (min, min + max)",
                     joint_name, lo, hi, lo, hi, lo, lo + hi)
    half = (hi - lo) / 2.0
    return JointConstraint(joint_name=_name(joint_name, "joint_name"), position=lo + half, tolerance_above=half,
                           tolerance_below=half, weight=1.0)


def _box_constraint(link_name: str, header: Header, centre: Pose, dimensions: Any) -> PositionConstraint:
    dims = [finite_float(d, f"dimensions[{i}]", error=ToolInputError, positive=True)
            for i, d in enumerate(_numbers(dimensions, 3, "dimensions"))]
    region = BoundingVolume(primitives=[SolidPrimitive(type=SolidPrimitive.BOX, dimensions=dims)],
                            primitive_poses=[centre])
    return PositionConstraint(header=header, link_name=_name(link_name, "link_name"),
                              target_point_offset=Vector3(0.0, 0.0, 0.0), constraint_region=region, weight=1.0)


def create_position_constraint_on_link_orientation(link_name: str, current_pose: Any,
                                                   dimensions_in_pose_orientation: Sequence[float]
                                                   ) -> PositionConstraint:
    """Keep ``link_name``'s origin inside a box centred at ``current_pose``, with its sides along
    that pose's axes (a rotated box when the pose is rotated in its frame) and the given full
    lengths [x, y, z]."""
    header, pose = _stamped(current_pose, "current_pose")
    return _box_constraint(link_name, header, pose, dimensions_in_pose_orientation)


def create_position_constraint(link_name: str, reference_frame: str, xyz: Sequence[float],
                               dimensions: Sequence[float]) -> PositionConstraint:
    """Keep ``link_name``'s origin inside the box of full lengths ``dimensions`` centred at
    ``xyz``, axis-aligned in ``reference_frame``."""
    centre = _numbers(xyz, 3, "xyz")
    header = Header(_name(reference_frame, "reference_frame"))
    return _box_constraint(link_name, header, pose_from_matrix(tf.make_transform(centre)), dimensions)


def create_position_constraint_from_bbox(link_name: str, reference_frame: str, bbox: Sequence[float]
                                         ) -> PositionConstraint:
    """Keep ``link_name``'s origin inside the box ``bbox`` = [min_x, min_y, min_z, max_x, max_y,
    max_z] of ``reference_frame``."""
    b = _numbers(bbox, 6, "bbox (min_x, min_y, min_z, max_x, max_y, max_z)")
    bad = [axis for axis, lo, hi in zip("xyz", b[:3], b[3:], strict=True) if hi <= lo]
    if bad:
        raise ToolInputError(f"bbox {b}: max must exceed min on axis {', '.join(bad)}")
    centre = [(lo + hi) / 2.0 for lo, hi in zip(b[:3], b[3:], strict=True)]
    dims = [hi - lo for lo, hi in zip(b[:3], b[3:], strict=True)]
    return create_position_constraint(link_name, reference_frame, centre, dims)


# ------------------------------------------------------------------ code maps
def create_code_to_string_map(the_class: Any, keep_full_uppercase: bool = True,
                              omit_begin_underscore: bool = True) -> Dict[Any, str]:
    """{value: name} of the constants of ``the_class`` (a message class: MoveItErrorCodes,
    GoalStatus, ...): its upper-case attributes, or with ``keep_full_uppercase=False`` every
    attribute holding a number or string (names starting with ``_`` left out unless
    ``omit_begin_underscore`` is False)."""
    out: Dict[Any, str] = {}
    for key, value in vars(the_class).items():
        if omit_begin_underscore and key.startswith("_"):
            continue
        if keep_full_uppercase and not key.isupper():
            continue
        if isinstance(value, (int, float, str)) and not isinstance(value, bool):
            out[value] = key
    return out


#: {code: name} of moveit_msgs/MoveItErrorCodes (1: "SUCCESS", -1: "PLANNING_FAILED", ...).
MOVEIT_ERROR_CODE_MAP = create_code_to_string_map(MoveItErrorCodes)
#: {status: name} of actionlib_msgs/GoalStatus (3: "SUCCEEDED", 4: "ABORTED", ...).
GOAL_STATUS_MAP = create_code_to_string_map(GoalStatus)
