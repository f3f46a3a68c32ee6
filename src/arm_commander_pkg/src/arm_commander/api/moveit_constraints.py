"""Path constraints given as moveit_msgs messages, converted to our constraint specs.

The published arm_commander passed ``moveit_msgs/Constraints``, ``JointConstraint``,
``PositionConstraint`` and ``OrientationConstraint`` to ``add_path_constraints``. This module
reads such objects by their field names only (duck typing), so it needs no ROS: the genuine
generated messages (the ``moveit_msgs`` package of this workspace or of a ROS installation) and
the look-alikes of :mod:`arm_commander.tools.messages` are read the same way.

What MoveIt does and what we do (each difference is an error or a logged warning):

* ``JointConstraint``: [position - tolerance_below, position + tolerance_above]; negative
  tolerances are refused (MoveIt refuses them too).
* ``PositionConstraint``: exactly one BOX primitive with its pose (which may rotate the box);
  spheres, cylinders, cones, meshes, unions of several volumes and a non-zero
  ``target_point_offset`` are refused naming what is unsupported.
* ``OrientationConstraint``: enforced with the ROTATION_VECTOR parameterisation (our planner's).
  A constraint asking for XYZ_EULER_ANGLES (the message's default) is accepted with a warning
  logged once: both agree for small tolerances and for a free axis. A tolerance of pi or more
  (6.28 is the published idiom for "free about this axis") is taken as pi, which leaves that
  axis free because no component of a rotation vector exceeds pi.
* ``weight`` is not used (MoveIt's planners do not use it to decide validity either);
  ``header.stamp`` is not used; an empty ``header.frame_id`` is the planning frame.
* ``Constraints.visibility_constraints`` are refused (not supported).
"""
from __future__ import annotations

import logging
import math
from typing import Any, List, Optional

from arm_commander.api.constraints import (
    ConstraintSpec,
    JointConstraintSpec,
    OrientationConstraintSpec,
    PositionConstraintSpec,
)
from arm_commander.api.poses import QUATERNION_NORM_TOLERANCE, TargetError
from arm_commander.geometry.poses import attribute_path, unit_quaternion
from arm_commander.validation.checks import finite_float, is_sequence, short_repr

__all__ = ["is_moveit_constraint", "specs_from_moveit", "BOX", "XYZ_EULER_ANGLES", "ROTATION_VECTOR"]

_log = logging.getLogger(__name__)

#: shape_msgs/SolidPrimitive type constants (the only one we enforce is BOX).
BOX = 1
_PRIMITIVE_NAMES = {1: "BOX", 2: "SPHERE", 3: "CYLINDER", 4: "CONE"}
#: moveit_msgs/OrientationConstraint parameterization constants.
XYZ_EULER_ANGLES = 0
ROTATION_VECTOR = 1
#: A target point offset up to this length [m] counts as zero (float noise of a conversion).
_OFFSET_TOLERANCE = 1e-9
_warned: set = set()


def _warn_once(key: str, message: str) -> None:
    if key not in _warned:
        _warned.add(key)
        _log.warning(message)


def _kind(obj: Any) -> Optional[str]:
    if all(hasattr(obj, a) for a in ("joint_constraints", "position_constraints", "orientation_constraints")):
        return "Constraints"
    if all(hasattr(obj, a) for a in ("joint_name", "position", "tolerance_above", "tolerance_below")):
        return "JointConstraint"
    if all(hasattr(obj, a) for a in ("link_name", "constraint_region", "target_point_offset")):
        return "PositionConstraint"
    if all(hasattr(obj, a) for a in ("link_name", "orientation", "absolute_x_axis_tolerance")):
        return "OrientationConstraint"
    return None


def is_moveit_constraint(obj: Any) -> bool:
    """Whether ``obj`` has the fields of a moveit_msgs Constraints or one of its constraint types."""
    return _kind(obj) is not None


def _frame(obj: Any, name: str) -> Optional[str]:
    frame = attribute_path(obj, "header.frame_id", name, error=TargetError)
    if not isinstance(frame, str):
        raise TargetError(f"{name}: header.frame_id must be a string, got {short_repr(frame)}")
    return frame.strip("/") or None


def _link(obj: Any, name: str) -> Optional[str]:
    link = obj.link_name
    if not isinstance(link, str):
        raise TargetError(f"{name}: link_name must be a string, got {short_repr(link)}")
    return link or None


def _joint(c: Any, name: str) -> JointConstraintSpec:
    if not isinstance(c.joint_name, str) or not c.joint_name:
        raise TargetError(f"{name}: joint_name must be a non-empty string, got {short_repr(c.joint_name)}")
    position = finite_float(c.position, f"{name}.position", error=TargetError)
    above = finite_float(c.tolerance_above, f"{name}.tolerance_above", error=TargetError)
    below = finite_float(c.tolerance_below, f"{name}.tolerance_below", error=TargetError)
    if above < 0 or below < 0:
        raise TargetError(f"{name}: joint {c.joint_name!r} tolerances must be >= 0, got tolerance_above "
                          f"{above}, tolerance_below {below}")
    return JointConstraintSpec(c.joint_name, position - below, position + above)


def _quaternion(q: Any, name: str) -> tuple:
    values = [attribute_path(q, a, name, error=TargetError) for a in "xyzw"]
    return unit_quaternion(values, name, error=TargetError, norm_tolerance=QUATERNION_NORM_TOLERANCE)


def _box_pose_quaternion(q: Any, name: str) -> tuple:
    values = [finite_float(attribute_path(q, a, name, error=TargetError), f"{name}.{a}", error=TargetError)
              for a in "xyzw"]
    if not any(values):
        # A default-constructed geometry_msgs/Pose has the quaternion (0, 0, 0, 0); MoveIt reads
        # it as the identity, and so do we, saying so.
        _warn_once("zero-quaternion", f"{name}: quaternion (0, 0, 0, 0) taken as the identity (as MoveIt does)")
        return (0.0, 0.0, 0.0, 1.0)
    return unit_quaternion(values, name, error=TargetError, norm_tolerance=QUATERNION_NORM_TOLERANCE)


def _region(region: Any, name: str) -> tuple:
    """(box dimensions, centre xyz, quaternion) of the one BOX of a BoundingVolume."""
    primitives = list(attribute_path(region, "primitives", name, error=TargetError))
    poses = list(attribute_path(region, "primitive_poses", name, error=TargetError))
    meshes = list(getattr(region, "meshes", ()))
    if meshes:
        raise TargetError(f"{name}: mesh volumes are not supported (give one BOX primitive)")
    if len(primitives) != 1 or len(poses) != 1:
        raise TargetError(f"{name}: expected exactly one primitive and one primitive pose (a box), got "
                          f"{len(primitives)} primitives and {len(poses)} poses; unions are not supported")
    shape = primitives[0]
    kind = attribute_path(shape, "type", f"{name}.primitives[0]", error=TargetError)
    if kind != BOX:
        raise TargetError(f"{name}: primitive type {short_repr(kind)} ({_PRIMITIVE_NAMES.get(kind, 'unknown')}) is "
                          "not supported; only BOX (1) position constraints are")
    dims = attribute_path(shape, "dimensions", f"{name}.primitives[0]", error=TargetError)
    if not is_sequence(dims) or len(dims) != 3:
        raise TargetError(f"{name}: a BOX needs 3 dimensions [x, y, z], got {short_repr(dims)}")
    size = [finite_float(d, f"{name}.primitives[0].dimensions[{i}]", error=TargetError, positive=True)
            for i, d in enumerate(dims)]
    pose = poses[0]
    centre = [finite_float(attribute_path(pose, f"position.{a}", f"{name}.primitive_poses[0]", error=TargetError),
                           f"{name}.primitive_poses[0].position.{a}", error=TargetError) for a in "xyz"]
    q = _box_pose_quaternion(attribute_path(pose, "orientation", name, error=TargetError),
                             f"{name}.primitive_poses[0].orientation")
    return size, centre, q


def _position(c: Any, name: str) -> PositionConstraintSpec:
    offset = attribute_path(c, "target_point_offset", name, error=TargetError)
    off = [finite_float(attribute_path(offset, a, name, error=TargetError), f"{name}.target_point_offset.{a}",
                        error=TargetError) for a in "xyz"]
    if math.sqrt(sum(v * v for v in off)) > _OFFSET_TOLERANCE:
        raise TargetError(f"{name}: target_point_offset {off} is not supported (our position constraints hold a "
                          "link's origin: constrain a link or custom frame whose origin is that point)")
    size, centre, q = _region(c.constraint_region, f"{name}.constraint_region")
    half = [s / 2.0 for s in size]
    frame, link = _frame(c, name), _link(c, name)
    if max(abs(q[0]), abs(q[1]), abs(q[2])) < 1e-12:
        lo = tuple(m - h for m, h in zip(centre, half, strict=True))
        hi = tuple(m + h for m, h in zip(centre, half, strict=True))
        return PositionConstraintSpec(lo, hi, frame, link)
    return PositionConstraintSpec(tuple(-h for h in half), tuple(half), frame, link,
                                  (*centre, *q))


def _orientation(c: Any, name: str) -> OrientationConstraintSpec:
    q = _quaternion(c.orientation, f"{name}.orientation")
    tolerance = []
    for axis in "xyz":
        t = finite_float(getattr(c, f"absolute_{axis}_axis_tolerance"), f"{name}.absolute_{axis}_axis_tolerance",
                         error=TargetError, positive=True)
        tolerance.append(min(t, math.pi))
    parameterization = getattr(c, "parameterization", XYZ_EULER_ANGLES)
    if parameterization == XYZ_EULER_ANGLES:
        _warn_once("euler", f"{name}: parameterization XYZ_EULER_ANGLES (MoveIt's default) is enforced as "
                            "ROTATION_VECTOR (our planner's): the same for small tolerances and for a free axis "
                            "(tolerance >= pi); set parameterization = ROTATION_VECTOR (1) to silence this")
    elif parameterization != ROTATION_VECTOR:
        raise TargetError(f"{name}: parameterization {short_repr(parameterization)} is neither XYZ_EULER_ANGLES (0) "
                          "nor ROTATION_VECTOR (1)")
    return OrientationConstraintSpec(q, tuple(tolerance), _frame(c, name), _link(c, name))  # type: ignore[arg-type]


def specs_from_moveit(obj: Any, name: str = "path constraint") -> List[ConstraintSpec]:
    """The constraint specs of a moveit_msgs Constraints (all its entries, joints first) or of
    one JointConstraint / PositionConstraint / OrientationConstraint; TargetError naming the
    field for anything we cannot enforce as MoveIt would (see the module docstring)."""
    kind = _kind(obj)
    if kind == "JointConstraint":
        return [_joint(obj, name)]
    if kind == "PositionConstraint":
        return [_position(obj, name)]
    if kind == "OrientationConstraint":
        return [_orientation(obj, name)]
    if kind != "Constraints":
        raise TargetError(f"{name}: {short_repr(obj)} is not a moveit_msgs constraint")
    if len(getattr(obj, "visibility_constraints", ())):
        raise TargetError(f"{name}: visibility_constraints are not supported")
    specs: List[ConstraintSpec] = []
    for field, convert in (("joint_constraints", _joint), ("position_constraints", _position),
                           ("orientation_constraints", _orientation)):
        for i, c in enumerate(getattr(obj, field)):
            specs.append(convert(c, f"{name}.{field}[{i}]"))
    return specs
