"""Path constraints of a move as the GeneralCommander API gives them (frame-relative specs).

A spec names its frame and link; the core compiles it into a planning-library constraint in
the planning frame when the move is resolved (``arm_commander.moves.resolve``). Specs are
immutable and picklable, so they travel inside a :class:`~.requests.MoveRequest`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Tuple, Union

import numpy as np

from arm_commander.api.poses import QUATERNION_NORM_TOLERANCE, TargetError, frame_name
from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import pose_matrix, unit_quaternion
from arm_commander.validation.checks import check_name, finite_float, is_sequence, short_repr

__all__ = ["OrientationConstraintSpec", "PositionConstraintSpec", "JointConstraintSpec", "ConstraintSpec",
           "check_constraint", "constraint_from_planning"]


@dataclass(frozen=True)
class OrientationConstraintSpec:
    """Keep ``link`` (None: the end-effector) within ``tolerance`` [rad, about x, y, z of the
    reference orientation] of ``orientation`` (rpy (3) or quaternion xyzw (4) in ``frame``;
    None: the link's orientation at the start of the move). A tolerance of pi or more (up to
    2*pi: the published 6.28) leaves the link free to turn about that axis."""

    orientation: Optional[Tuple[float, ...]] = None
    tolerance: Tuple[float, float, float] = (0.1, 0.1, 0.1)
    frame: Optional[str] = None
    link: Optional[str] = None


@dataclass(frozen=True)
class PositionConstraintSpec:
    """Keep the origin of ``link`` (None: the end-effector) inside the box [``minimum``,
    ``maximum``] of ``frame`` (None: the planning frame).

    ``box_pose`` (None: identity) rotates and shifts the box: the pose of the box's own frame in
    ``frame``, xyzrpy (6) or xyz + quaternion xyzw (7); ``minimum``/``maximum`` are then corners
    in the box's frame (a box centred on its pose: ``-size/2`` and ``+size/2``)."""

    minimum: Tuple[float, float, float]
    maximum: Tuple[float, float, float]
    frame: Optional[str] = None
    link: Optional[str] = None
    box_pose: Optional[Tuple[float, ...]] = None


@dataclass(frozen=True)
class JointConstraintSpec:
    """Keep ``joint`` within [``minimum``, ``maximum``] (absolute bounds, rad)."""

    joint: str
    minimum: float
    maximum: float


#: Largest orientation tolerance [rad]: 2*pi (the published 6.28 written as 6.2832 too).
MAX_TOLERANCE = 2.0 * math.pi + 1e-3

ConstraintSpec = Union[OrientationConstraintSpec, PositionConstraintSpec, JointConstraintSpec]


def _numbers(values: Any, name: str) -> None:
    # Element by element (not one numpy conversion), so that bools and numeric strings are refused.
    for i, v in enumerate(values):
        finite_float(v, f"{name}[{i}]", error=TargetError)


def _check_orientation(c: OrientationConstraintSpec, name: str) -> None:
    if c.orientation is not None:
        if not is_sequence(c.orientation) or len(c.orientation) not in (3, 4):
            raise TargetError(f"{name}: orientation must be rpy (3) or a quaternion xyzw (4), "
                              f"got {short_repr(c.orientation)}")
        if len(c.orientation) == 4:
            unit_quaternion(c.orientation, f"{name}.orientation", error=TargetError,
                            norm_tolerance=QUATERNION_NORM_TOLERANCE)
        else:
            _numbers(c.orientation, f"{name}.orientation")
    tol = c.tolerance
    if not is_sequence(tol) or len(tol) != 3:
        raise TargetError(f"{name}: tolerance must be 3 numbers [rad], got {short_repr(tol)}")
    for i, t in enumerate(tol):
        v = finite_float(t, f"{name}.tolerance[{i}]", error=TargetError)
        if not 0.0 < v <= MAX_TOLERANCE:
            raise TargetError(f"{name}: tolerance[{i}] = {v:g} must be in (0, 2*pi] rad (pi or more: free about "
                              "that axis, the published 6.28 idiom; over 2*pi: degrees given?)")


def _check_position(c: PositionConstraintSpec, name: str) -> None:
    for field_name in ("minimum", "maximum"):
        v = getattr(c, field_name)
        if not is_sequence(v) or len(v) != 3:
            raise TargetError(f"{name}: {field_name} must be 3 numbers, got {short_repr(v)}")
        _numbers(v, f"{name}.{field_name}")
    bad = [a for a, lo, hi in zip("xyz", c.minimum, c.maximum, strict=True) if lo > hi]
    if bad:
        raise TargetError(f"{name}: minimum {list(c.minimum)} exceeds maximum {list(c.maximum)} on {bad}")
    if c.box_pose is not None:
        if not is_sequence(c.box_pose) or len(c.box_pose) not in (6, 7):
            raise TargetError(f"{name}: box_pose must be xyzrpy (6) or xyz + quaternion xyzw (7), "
                              f"got {short_repr(c.box_pose)}")
        pose_matrix(list(c.box_pose), f"{name}.box_pose", error=TargetError,
                    quaternion_norm_tolerance=QUATERNION_NORM_TOLERANCE)


def _check_joint(c: JointConstraintSpec, name: str) -> None:
    check_name(c.joint, f"{name}: joint", error=TargetError)
    lo = finite_float(c.minimum, f"{name}.minimum", error=TargetError)
    hi = finite_float(c.maximum, f"{name}.maximum", error=TargetError)
    if lo > hi:
        raise TargetError(f"{name}: joint {c.joint!r} minimum {lo} exceeds maximum {hi}")


def check_constraint(c: Any, name: str = "path constraint") -> ConstraintSpec:
    """Validate a constraint spec (types, lengths, finiteness, tolerance range, min <= max)."""
    if isinstance(c, OrientationConstraintSpec):
        _check_orientation(c, name)
    elif isinstance(c, PositionConstraintSpec):
        _check_position(c, name)
    elif isinstance(c, JointConstraintSpec):
        _check_joint(c, name)
        return c
    else:
        raise TargetError(f"{name}: {short_repr(c)} is not an OrientationConstraintSpec, PositionConstraintSpec "
                          "or JointConstraintSpec")
    frame_name(c.frame, f"{name}.frame")
    frame_name(c.link, f"{name}.link")
    return c


def constraint_from_planning(c: Any) -> ConstraintSpec:
    """A spec of a planning-library constraint (``arm_commander.planning.constraints``), which
    is expressed in the planning frame; duck-typed so that this module needs no planning import."""
    name = type(c).__name__
    if name == "OrientationConstraint":
        q = tf.matrix_to_quaternion(np.asarray(c.orientation))
        return OrientationConstraintSpec(tuple(float(v) for v in q), tuple(c.tolerance), None, c.link)
    if name == "PositionConstraint":
        box = getattr(c, "box_pose", None)
        box_pose = None
        if box is not None:
            p, q = tf.matrix_to_pose(np.asarray(box))
            box_pose = tuple(float(v) for v in (*p, *q))
        return PositionConstraintSpec(tuple(c.minimum), tuple(c.maximum), None, c.link, box_pose)
    if name == "JointConstraint":
        return JointConstraintSpec(c.joint, c.minimum, c.maximum)
    raise TargetError(f"path constraint: {short_repr(c)} is not a constraint")
