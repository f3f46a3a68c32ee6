"""Typed move requests of the GeneralCommander and the parsing of the pose formats it accepts.

A :class:`MoveRequest` is what a GeneralCommander hands to its core: one self-contained,
immutable, picklable (and JSON-able, :meth:`MoveRequest.to_dict`) description of a move. It
carries the *partial* target exactly as the caller gave it: a ``None`` component means "the
current value at the time the move is planned", which only the core knows. Resolution of
frames, named poses and ``None`` components is done by the core (``move_group``), never here.

Pose formats accepted wherever a pose is expected (:func:`parse_pose`):

* 6 numbers ``[x, y, z, roll, pitch, yaw]`` (fixed axes, as URDF),
* 7 numbers ``[x, y, z, qx, qy, qz, qw]``,
* a 4x4 homogeneous matrix,
* an object with ``position.{x,y,z}`` and ``orientation.{x,y,z,w}`` attributes
  (``geometry_msgs/Pose`` or :class:`Pose` here),
* an object with ``pose`` and ``header.frame_id`` (``geometry_msgs/PoseStamped`` or
  :class:`PoseStamped`); its frame is the pose's reference frame.

The small :class:`Point` / :class:`Quaternion` / :class:`Pose` / :class:`PoseStamped`
dataclasses mirror the attribute names of geometry_msgs, so code written against the published
arm_commander (``pose.pose.position.x``) keeps working without ROS. Both cores return them.

Every parse error is a :class:`TargetError` (a ``ValueError``) whose message names the
argument and the offending value.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from arm_commander.geometry import transforms as tf

__all__ = [
    "TargetError", "MoveKind", "Point", "Quaternion", "Pose", "Header", "PoseStamped",
    "PoseSpec", "OrientationConstraintSpec", "PositionConstraintSpec", "JointConstraintSpec",
    "ConstraintSpec", "MoveRequest", "ServoRequest", "parse_pose", "parse_partial_xyz",
    "parse_partial_rpy", "parse_twist", "pose_from_matrix", "format_like",
    "DEFAULT_PLANNING_TIME", "DEFAULT_CARTESIAN_STEP",
]

#: Planning time budget of a move when the caller sets none [s].
DEFAULT_PLANNING_TIME = 5.0
#: Distance between interpolated end-effector poses of a cartesian path [m].
DEFAULT_CARTESIAN_STEP = 0.01

Number = Union[int, float]
OptFloat = Optional[float]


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
        return self.pose.as_xyzq()

    def as_xyzrpy(self) -> List[float]:
        return self.pose.as_xyzrpy()

    def as_matrix(self) -> np.ndarray:
        return self.pose.as_matrix()


def pose_from_matrix(T: np.ndarray) -> Pose:
    """A :class:`Pose` of a 4x4 transform (quaternion with w >= 0)."""
    p, q = tf.matrix_to_pose(T)
    return Pose(Point(*(float(v) for v in p)), Quaternion(*(float(v) for v in q)))


# ------------------------------------------------------------------ parsing helpers
def _finite(value: Any, name: str) -> float:
    """A finite float, or TargetError naming `name` and the value."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise TargetError(f"{name}: expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise TargetError(f"{name}: expected a finite number, got {value!r}")
    return v


def _optional(value: Any, name: str) -> OptFloat:
    return None if value is None else _finite(value, name)


def _is_sequence(value: Any) -> bool:
    return isinstance(value, (list, tuple, np.ndarray)) and not isinstance(value, (str, bytes))


def _unit_quaternion(q: Sequence[Any], name: str) -> Tuple[float, float, float, float]:
    vals = [_finite(v, f"{name}[{i}]") for i, v in enumerate(q)]
    norm = math.sqrt(sum(v * v for v in vals))
    # Hand-typed quaternions (0.707...) are a little off unit length: accept 1 %, normalise.
    if abs(norm - 1.0) > 1e-2:
        raise TargetError(f"{name}: quaternion [x, y, z, w] = {vals} is not of unit length "
                          f"(norm {norm:.6g})")
    return tuple(v / norm for v in vals)  # type: ignore[return-value]


def _attr(obj: Any, path: str, name: str) -> Any:
    for part in path.split("."):
        if not hasattr(obj, part):
            raise TargetError(f"{name}: {type(obj).__name__} object has no attribute "
                              f"{part!r} (expected {path})")
        obj = getattr(obj, part)
    return obj


def parse_pose(value: Any, name: str = "pose") -> Tuple[np.ndarray, Optional[str]]:
    """(4x4 transform, frame or None) of any accepted pose format (see the module docstring).

    The frame is the ``header.frame_id`` of a PoseStamped (None when empty), else None.
    Raises TargetError naming ``name`` and the value for anything else.
    """
    if value is None:
        raise TargetError(f"{name}: expected a pose, got None")
    if hasattr(value, "pose") and hasattr(value, "header"):
        frame = _attr(value, "header.frame_id", name)
        if frame is not None and not isinstance(frame, str):
            raise TargetError(f"{name}: header.frame_id must be a string, got {frame!r}")
        T, _ = parse_pose(value.pose, f"{name}.pose")
        return T, (frame or None)
    if hasattr(value, "position") and hasattr(value, "orientation"):
        p = [_finite(_attr(value, f"position.{a}", name), f"{name}.position.{a}") for a in "xyz"]
        q = [_attr(value, f"orientation.{a}", name) for a in "xyzw"]
        q = _unit_quaternion(q, f"{name}.orientation")
        return tf.pose_to_matrix(p, q), None
    if isinstance(value, np.ndarray) and value.shape == (4, 4):
        try:
            T = np.array(value, dtype=float)
            tf.matrix_to_xyzrpy(T)  # validates finiteness and the rotation block
        except ValueError as exc:
            raise TargetError(f"{name}: {exc}") from None
        if np.max(np.abs(T[3] - (0, 0, 0, 1))) > 1e-9:
            raise TargetError(f"{name}: last row of a 4x4 pose must be [0, 0, 0, 1], got {T[3].tolist()}")
        return T, None
    if _is_sequence(value):
        vals = list(value)
        if len(vals) == 6:
            v = [_finite(x, f"{name}[{i}]") for i, x in enumerate(vals)]
            return tf.xyzrpy_to_matrix(v), None
        if len(vals) == 7:
            p = [_finite(x, f"{name}[{i}]") for i, x in enumerate(vals[:3])]
            return tf.pose_to_matrix(p, _unit_quaternion(vals[3:], f"{name}[3:7]")), None
        raise TargetError(f"{name}: expected 6 numbers [x, y, z, roll, pitch, yaw] or 7 numbers "
                          f"[x, y, z, qx, qy, qz, qw], got {len(vals)}: {value!r}")
    raise TargetError(f"{name}: expected a list of 6 (xyzrpy) or 7 (xyzq) numbers, a 4x4 matrix, a "
                      f"Pose or a PoseStamped, got {type(value).__name__}: {value!r}")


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
    if _is_sequence(template) and len(template) == 6:
        return [float(v) for v in tf.matrix_to_xyzrpy(T)]
    return pose_from_matrix(T).as_xyzq()


def parse_partial_xyz(x: Any, y: Any, z: Any, name: str = "position") -> Tuple[OptFloat, OptFloat, OptFloat]:
    """(x, y, z) with None kept (= current value); TargetError for non-finite values."""
    return (_optional(x, f"{name}.x"), _optional(y, f"{name}.y"), _optional(z, f"{name}.z"))


def parse_partial_rpy(roll: Any, pitch: Any, yaw: Any, name: str = "orientation") -> Tuple[OptFloat, OptFloat, OptFloat]:
    """(roll, pitch, yaw) with None kept (= current value); TargetError for non-finite values."""
    return (_optional(roll, f"{name}.roll"), _optional(pitch, f"{name}.pitch"), _optional(yaw, f"{name}.yaw"))


def parse_twist(value: Any, name: str = "twist") -> Tuple[Tuple[float, ...], Optional[str]]:
    """((vx, vy, vz, wx, wy, wz), frame or None) of 6 numbers, a Twist-like object
    (``linear.{x,y,z}``, ``angular.{x,y,z}``) or a TwistStamped-like one (``twist``, ``header``)."""
    if value is None:
        raise TargetError(f"{name}: expected a twist, got None")
    if hasattr(value, "twist") and hasattr(value, "header"):
        frame = _attr(value, "header.frame_id", name)
        tw, _ = parse_twist(value.twist, f"{name}.twist")
        return tw, (frame or None)
    if hasattr(value, "linear") and hasattr(value, "angular"):
        vals = [_finite(_attr(value, f"{part}.{a}", name), f"{name}.{part}.{a}")
                for part in ("linear", "angular") for a in "xyz"]
        return tuple(vals), None
    if _is_sequence(value) and len(value) == 6:
        return tuple(_finite(v, f"{name}[{i}]") for i, v in enumerate(value)), None
    raise TargetError(f"{name}: expected 6 numbers [vx, vy, vz, wx, wy, wz] or a Twist, got {value!r}")


def _frame_name(frame: Any, name: str = "reference_frame") -> Optional[str]:
    if frame is None or frame == "":
        return None
    if not isinstance(frame, str):
        raise TargetError(f"{name}: expected a frame name (str), got {frame!r}")
    return frame


def _merge_frames(explicit: Optional[str], stamped: Optional[str], name: str) -> Optional[str]:
    """The frame of a stamped pose and an explicit reference_frame must agree when both are given."""
    if explicit is not None and stamped is not None and explicit != stamped:
        raise TargetError(f"{name}: the PoseStamped is in frame {stamped!r} but reference_frame is "
                          f"{explicit!r}; give one of them")
    return explicit if explicit is not None else stamped


# ------------------------------------------------------------------ target pieces
@dataclass(frozen=True)
class PoseSpec:
    """One cartesian target with optional components (None = the current value when planned).

    ``position`` components are in the request's reference frame. The orientation is either a
    full ``quaternion`` [x, y, z, w] or ``rpy`` components (fixed axes of the reference frame;
    a None component keeps the current value of that angle, read in the reference frame).
    ``frame`` overrides the request's frame for this target (waypoints given as PoseStamped).
    """

    position: Tuple[OptFloat, OptFloat, OptFloat] = (None, None, None)
    rpy: Tuple[OptFloat, OptFloat, OptFloat] = (None, None, None)
    quaternion: Optional[Tuple[float, float, float, float]] = None
    frame: Optional[str] = None

    @classmethod
    def from_pose(cls, value: Any, name: str = "pose") -> "PoseSpec":
        """A complete target from any accepted pose format."""
        T, frame = parse_pose(value, name)
        p, q = tf.matrix_to_pose(T)
        return cls(tuple(float(v) for v in p), (None, None, None), tuple(float(v) for v in q), frame)

    @property
    def complete(self) -> bool:
        """Whether no component is left to the current value."""
        return None not in self.position and (self.quaternion is not None or None not in self.rpy)


@dataclass(frozen=True)
class OrientationConstraintSpec:
    """Keep ``link`` (None: the end-effector) within ``tolerance`` [rad, about x, y, z of the
    reference orientation] of ``orientation`` (rpy (3) or quaternion xyzw (4) in ``frame``;
    None: the link's orientation at the start of the move)."""

    orientation: Optional[Tuple[float, ...]] = None
    tolerance: Tuple[float, float, float] = (0.1, 0.1, 0.1)
    frame: Optional[str] = None
    link: Optional[str] = None


@dataclass(frozen=True)
class PositionConstraintSpec:
    """Keep the origin of ``link`` (None: the end-effector) inside the axis-aligned box
    [``minimum``, ``maximum``] of ``frame`` (None: the planning frame)."""

    minimum: Tuple[float, float, float]
    maximum: Tuple[float, float, float]
    frame: Optional[str] = None
    link: Optional[str] = None


@dataclass(frozen=True)
class JointConstraintSpec:
    """Keep ``joint`` within [``minimum``, ``maximum``] (absolute bounds, rad)."""

    joint: str
    minimum: float
    maximum: float


ConstraintSpec = Union[OrientationConstraintSpec, PositionConstraintSpec, JointConstraintSpec]


def check_constraint(c: Any, name: str = "path constraint") -> ConstraintSpec:
    """Validate a constraint spec (types, lengths, finiteness, tolerance range, min <= max)."""
    if isinstance(c, OrientationConstraintSpec):
        if c.orientation is not None:
            if not _is_sequence(c.orientation) or len(c.orientation) not in (3, 4):
                raise TargetError(f"{name}: orientation must be rpy (3) or a quaternion xyzw (4), "
                                  f"got {c.orientation!r}")
            if len(c.orientation) == 4:
                _unit_quaternion(c.orientation, f"{name}.orientation")
            else:
                [_finite(v, f"{name}.orientation[{i}]") for i, v in enumerate(c.orientation)]
        tol = c.tolerance
        if not _is_sequence(tol) or len(tol) != 3:
            raise TargetError(f"{name}: tolerance must be 3 numbers [rad], got {tol!r}")
        for i, t in enumerate(tol):
            t = _finite(t, f"{name}.tolerance[{i}]")
            if not 0.0 < t <= math.pi:
                raise TargetError(f"{name}: tolerance[{i}] = {t} must be in (0, pi] rad")
        _frame_name(c.frame, f"{name}.frame")
        _frame_name(c.link, f"{name}.link")
        return c
    if isinstance(c, PositionConstraintSpec):
        for field_name in ("minimum", "maximum"):
            v = getattr(c, field_name)
            if not _is_sequence(v) or len(v) != 3:
                raise TargetError(f"{name}: {field_name} must be 3 numbers, got {v!r}")
            [_finite(x, f"{name}.{field_name}[{i}]") for i, x in enumerate(v)]
        bad = [a for a, lo, hi in zip("xyz", c.minimum, c.maximum, strict=False) if lo > hi]
        if bad:
            raise TargetError(f"{name}: minimum {list(c.minimum)} exceeds maximum {list(c.maximum)} on {bad}")
        _frame_name(c.frame, f"{name}.frame")
        _frame_name(c.link, f"{name}.link")
        return c
    if isinstance(c, JointConstraintSpec):
        if not isinstance(c.joint, str) or not c.joint:
            raise TargetError(f"{name}: joint must be a joint name, got {c.joint!r}")
        lo, hi = _finite(c.minimum, f"{name}.minimum"), _finite(c.maximum, f"{name}.maximum")
        if lo > hi:
            raise TargetError(f"{name}: joint {c.joint!r} minimum {lo} exceeds maximum {hi}")
        return c
    raise TargetError(f"{name}: {c!r} is not an OrientationConstraintSpec, PositionConstraintSpec "
                      "or JointConstraintSpec")


# ------------------------------------------------------------------ the move request
class MoveKind(str, enum.Enum):
    """What a MoveRequest asks for."""

    NAMED = "named"                  # a named joint-space pose
    JOINT = "joint"                  # joint positions (None entries = current)
    POSE = "pose"                    # a pose (components may be None = current)
    POSITION = "position"            # a position, orientation kept (or free)
    ORIENTATION = "orientation"      # an orientation, position kept (or free)
    DISPLACEMENT = "displacement"    # a displacement of the end-effector position
    MULTI_POSE = "multi_pose"        # a cartesian path through poses
    MULTI_POSITION = "multi_position"  # a cartesian path through positions, orientation kept


_SINGLE_TARGET = (MoveKind.POSE, MoveKind.POSITION, MoveKind.ORIENTATION)
_MULTI_TARGET = (MoveKind.MULTI_POSE, MoveKind.MULTI_POSITION)


@dataclass(frozen=True)
class MoveRequest:
    """One move command, self-contained (everything the core needs) and immutable.

    Target fields by kind:
        NAMED: ``named_pose``.
        JOINT: ``joint_positions`` (None entries = current) in ``joint_names`` order (empty:
            the planning group's order).
        POSE / POSITION / ORIENTATION: ``targets`` holds one PoseSpec.
        MULTI_POSE / MULTI_POSITION: ``targets`` holds the waypoints; a None component of a
            waypoint takes the value of the previous waypoint (the first: the current pose).
        DISPLACEMENT: ``displacement`` (dx, dy, dz) along the axes of ``frame``.

    Settings:
        frame: reference frame of the targets (None = the planning frame): any link, scene
            object or custom frame.
        link: the end-effector link to move (None = the core's end-effector).
        cartesian: a straight-line end-effector path instead of a planned joint path
            (DISPLACEMENT and MULTI_* are always cartesian).
        free_orientation: POSITION only: leave the orientation free (position-only goal)
            instead of keeping the current one. free_position: the same for ORIENTATION.
        constraints: path constraints every state of the path must satisfy (planned and
            cartesian moves alike).
        velocity_scaling, acceleration_scaling: fractions (0, 1] of the joint limits.
        max_cartesian_speed: cap on the end-effector speed [m/s] (None: no cap).
        planning_time: planner time budget [s]. planner: OMPL planner name (None: default).
        goal_joint_tolerance: per-joint final position tolerance of the execution [rad]
            (0: the driver's default).
        goal_position_tolerance / goal_orientation_tolerance: the executed end pose must be
            this close to the target [m, rad] (None: not checked).
        cartesian_step: end-effector step of cartesian interpolation [m].
        accept_fraction: a cartesian path achieving less than this fraction ends the move in
            ERROR (nothing moves); between it and 1 the partial path is executed and the
            outcome message says so. Default 1.0: only complete paths run.
        description: text for the command's outcome record.
    """

    kind: MoveKind
    named_pose: Optional[str] = None
    joint_positions: Tuple[OptFloat, ...] = ()
    joint_names: Tuple[str, ...] = ()
    targets: Tuple[PoseSpec, ...] = ()
    displacement: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame: Optional[str] = None
    link: Optional[str] = None
    cartesian: bool = False
    free_orientation: bool = False
    free_position: bool = False
    constraints: Tuple[ConstraintSpec, ...] = ()
    velocity_scaling: float = 1.0
    acceleration_scaling: float = 1.0
    max_cartesian_speed: Optional[float] = None
    planning_time: float = DEFAULT_PLANNING_TIME
    planner: Optional[str] = None
    goal_joint_tolerance: float = 0.0
    goal_position_tolerance: Optional[float] = None
    goal_orientation_tolerance: Optional[float] = None
    cartesian_step: float = DEFAULT_CARTESIAN_STEP
    accept_fraction: float = 1.0
    description: str = ""

    # -------------------------------------------------------------- constructors
    @classmethod
    def named(cls, name: Any, **settings: Any) -> "MoveRequest":
        """Move to the named joint-space pose ``name``."""
        if not isinstance(name, str) or not name:
            raise TargetError(f"named_pose: expected a pose name (str), got {name!r}")
        settings.setdefault("description", f"move_to_named_pose({name!r})")
        return cls(MoveKind.NAMED, named_pose=name, **settings).validated()

    @classmethod
    def joint(cls, positions: Any, **settings: Any) -> "MoveRequest":
        """Move to joint positions: a sequence (group order; None = current) or a mapping
        joint name -> value (the joints not named keep their current value)."""
        if isinstance(positions, dict):
            names = tuple(positions)
            for n in names:
                if not isinstance(n, str):
                    raise TargetError(f"joint_pose: joint names must be strings, got {n!r}")
            values = tuple(_optional(positions[n], f"joint_pose[{n!r}]") for n in names)
        elif _is_sequence(positions):
            names = ()
            values = tuple(_optional(v, f"joint_pose[{i}]") for i, v in enumerate(positions))
        else:
            raise TargetError(f"joint_pose: expected a list of joint values or a dict name -> value, "
                              f"got {positions!r}")
        if not values:
            raise TargetError("joint_pose: no joint values given")
        settings.setdefault("description", f"move_to_joint_pose({[v for v in values]})")
        return cls(MoveKind.JOINT, joint_positions=values, joint_names=names, **settings).validated()

    @classmethod
    def pose(cls, pose: Any, frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """Move to a complete pose in any accepted format; ``frame`` (or the PoseStamped's)
        is its reference frame."""
        spec = PoseSpec.from_pose(pose, "target_pose")
        frame = _merge_frames(_frame_name(frame), spec.frame, "target_pose")
        spec = dataclasses.replace(spec, frame=None)
        settings.setdefault("description", f"move_to_pose({_short(pose)}, frame={frame})")
        return cls(MoveKind.POSE, targets=(spec,), frame=frame, **settings).validated()

    @classmethod
    def pose_components(cls, x: Any = None, y: Any = None, z: Any = None, roll: Any = None,
                        pitch: Any = None, yaw: Any = None, frame: Optional[str] = None,
                        **settings: Any) -> "MoveRequest":
        """Move and rotate: any component None keeps its current value (read in ``frame``)."""
        spec = PoseSpec(parse_partial_xyz(x, y, z), parse_partial_rpy(roll, pitch, yaw))
        settings.setdefault("description", f"move_and_rotate({x}, {y}, {z}, {roll}, {pitch}, {yaw}, "
                                           f"frame={frame})")
        return cls(MoveKind.POSE, targets=(spec,), frame=_frame_name(frame), **settings).validated()

    @classmethod
    def position(cls, x: Any = None, y: Any = None, z: Any = None, frame: Optional[str] = None,
                 **settings: Any) -> "MoveRequest":
        """Move to a position (None components = current), keeping the current orientation."""
        spec = PoseSpec(parse_partial_xyz(x, y, z))
        settings.setdefault("description", f"move_to_position({x}, {y}, {z}, frame={frame})")
        return cls(MoveKind.POSITION, targets=(spec,), frame=_frame_name(frame), **settings).validated()

    @classmethod
    def orientation(cls, roll: Any = None, pitch: Any = None, yaw: Any = None,
                    frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """Rotate to an orientation (None angles = current, in ``frame``), keeping the position."""
        spec = PoseSpec(rpy=parse_partial_rpy(roll, pitch, yaw))
        settings.setdefault("description", f"rotate_to_orientation({roll}, {pitch}, {yaw}, frame={frame})")
        return cls(MoveKind.ORIENTATION, targets=(spec,), frame=_frame_name(frame), **settings).validated()

    @classmethod
    def displacement_of(cls, dx: Any = 0.0, dy: Any = 0.0, dz: Any = 0.0,
                        frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """Move the end-effector by (dx, dy, dz) along the axes of ``frame``, orientation kept."""
        d = (_finite(dx, "dx"), _finite(dy, "dy"), _finite(dz, "dz"))
        settings.setdefault("cartesian", True)
        settings.setdefault("description", f"move_displacement({d[0]}, {d[1]}, {d[2]}, frame={frame})")
        return cls(MoveKind.DISPLACEMENT, displacement=d, frame=_frame_name(frame), **settings).validated()

    @classmethod
    def multi_positions(cls, xyz_list: Any, frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """A cartesian path through positions (None components = the previous waypoint's)."""
        if not _is_sequence(xyz_list) or len(xyz_list) == 0:
            raise TargetError(f"xyz_list: expected a non-empty list of [x, y, z], got {xyz_list!r}")
        specs = []
        for i, xyz in enumerate(xyz_list):
            if not _is_sequence(xyz) or len(xyz) != 3:
                raise TargetError(f"xyz_list[{i}]: expected 3 values [x, y, z] (None allowed), got {xyz!r}")
            specs.append(PoseSpec(parse_partial_xyz(*xyz, name=f"xyz_list[{i}]")))
        settings["cartesian"] = True
        settings.setdefault("description", f"move_to_multi_positions({len(specs)} waypoints, frame={frame})")
        return cls(MoveKind.MULTI_POSITION, targets=tuple(specs), frame=_frame_name(frame),
                   **settings).validated()

    @classmethod
    def multi_poses(cls, poses: Any, frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """A cartesian path through complete poses (any accepted format each)."""
        if not _is_sequence(poses) or len(poses) == 0:
            raise TargetError(f"waypoints_list: expected a non-empty list of poses, got {poses!r}")
        specs = tuple(PoseSpec.from_pose(p, f"waypoints_list[{i}]") for i, p in enumerate(poses))
        settings["cartesian"] = True
        settings.setdefault("description", f"move_to_multi_poses({len(specs)} waypoints, frame={frame})")
        return cls(MoveKind.MULTI_POSE, targets=specs, frame=_frame_name(frame), **settings).validated()

    # -------------------------------------------------------------- validation
    def validated(self) -> "MoveRequest":
        """Self, after checking every field; TargetError naming the field and value."""
        if not isinstance(self.kind, MoveKind):
            raise TargetError(f"kind: {self.kind!r} is not a MoveKind")
        _frame_name(self.frame, "reference_frame")
        _frame_name(self.link, "end-effector link")
        k = self.kind
        if k is MoveKind.NAMED and not (isinstance(self.named_pose, str) and self.named_pose):
            raise TargetError(f"named_pose: expected a pose name, got {self.named_pose!r}")
        if k is MoveKind.JOINT:
            if not self.joint_positions:
                raise TargetError("joint_pose: no joint values given")
            for i, v in enumerate(self.joint_positions):
                _optional(v, f"joint_pose[{i}]")
            if self.joint_names and len(self.joint_names) != len(self.joint_positions):
                raise TargetError(f"joint_pose: {len(self.joint_names)} names for "
                                  f"{len(self.joint_positions)} values")
        if k in _SINGLE_TARGET and len(self.targets) != 1:
            raise TargetError(f"{k.value} move: expected exactly one target, got {len(self.targets)}")
        if k in _MULTI_TARGET:
            if not self.targets:
                raise TargetError(f"{k.value} move: no waypoints")
            if not self.cartesian:
                raise TargetError(f"{k.value} move: multi-waypoint moves are cartesian (cartesian=False given)")
        for i, t in enumerate(self.targets):
            if not isinstance(t, PoseSpec):
                raise TargetError(f"targets[{i}]: {t!r} is not a PoseSpec")
            parse_partial_xyz(*t.position, name=f"targets[{i}].position")
            parse_partial_rpy(*t.rpy, name=f"targets[{i}].rpy")
            if t.quaternion is not None:
                _unit_quaternion(t.quaternion, f"targets[{i}].quaternion")
            _frame_name(t.frame, f"targets[{i}].frame")
        if k is MoveKind.DISPLACEMENT:
            if len(self.displacement) != 3:
                raise TargetError(f"displacement: expected (dx, dy, dz), got {self.displacement!r}")
            for a, v in zip(("dx", "dy", "dz"), self.displacement, strict=False):
                _finite(v, a)
        if self.free_orientation and k is not MoveKind.POSITION:
            raise TargetError("free_orientation applies to position moves only")
        if self.free_position and k is not MoveKind.ORIENTATION:
            raise TargetError("free_position applies to orientation moves only")
        for i, c in enumerate(self.constraints):
            check_constraint(c, f"path constraint [{i}]")
        for name in ("velocity_scaling", "acceleration_scaling"):
            v = _finite(getattr(self, name), name)
            if not 0.0 < v <= 1.0:
                raise TargetError(f"{name}: {v} must be in (0, 1]")
        for name in ("planning_time", "cartesian_step"):
            v = _finite(getattr(self, name), name)
            if v <= 0.0:
                raise TargetError(f"{name}: {v} must be > 0")
        v = _finite(self.accept_fraction, "accept_fraction")
        if not 0.0 < v <= 1.0:
            raise TargetError(f"accept_fraction: {v} must be in (0, 1]")
        v = _finite(self.goal_joint_tolerance, "goal_joint_tolerance")
        if v < 0.0:
            raise TargetError(f"goal_joint_tolerance: {v} must be >= 0 (0 = the driver's default)")
        for name in ("max_cartesian_speed", "goal_position_tolerance", "goal_orientation_tolerance"):
            v = getattr(self, name)
            if v is not None and _finite(v, name) <= 0.0:
                raise TargetError(f"{name}: {v} must be > 0 (or None)")
        if self.planner is not None and not (isinstance(self.planner, str) and self.planner):
            raise TargetError(f"planner: expected a planner name, got {self.planner!r}")
        return self

    def with_settings(self, **changes: Any) -> "MoveRequest":
        """A copy with some fields replaced (validated)."""
        return dataclasses.replace(self, **changes).validated()

    # -------------------------------------------------------------- transport
    def to_dict(self) -> Dict[str, Any]:
        """Plain JSON-able data (for a ROS message field, a log, a file); see from_dict."""
        d = dataclasses.asdict(self)
        d["kind"] = self.kind.value
        d["constraints"] = [dict(type=type(c).__name__, **dataclasses.asdict(c)) for c in self.constraints]
        return d

    @classmethod
    def from_dict(cls, data: Dict[str, Any]) -> "MoveRequest":
        """Inverse of to_dict (validated; TargetError for a malformed dict)."""
        try:
            d = dict(data)
            d["kind"] = MoveKind(d["kind"])
            d["targets"] = tuple(PoseSpec(tuple(t["position"]), tuple(t["rpy"]),
                                          None if t.get("quaternion") is None else tuple(t["quaternion"]),
                                          t.get("frame")) for t in d.get("targets", ()))
            kinds = {"OrientationConstraintSpec": OrientationConstraintSpec,
                     "PositionConstraintSpec": PositionConstraintSpec,
                     "JointConstraintSpec": JointConstraintSpec}
            cons = []
            for c in d.get("constraints", ()):
                c = dict(c)
                ctype = kinds[c.pop("type")]
                for key in ("orientation", "tolerance", "minimum", "maximum"):
                    if isinstance(c.get(key), list):
                        c[key] = tuple(c[key])
                cons.append(ctype(**c))
            d["constraints"] = tuple(cons)
            for key in ("joint_positions", "joint_names", "displacement"):
                if key in d:
                    d[key] = tuple(d[key])
            return cls(**d).validated()
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, TargetError):
                raise
            raise TargetError(f"move request: malformed data {data!r}: {exc!r}") from None


@dataclass(frozen=True)
class ServoRequest:
    """Servo the end-effector with a twist (velocity command) until stopped.

    twist: (vx, vy, vz, wx, wy, wz) [m/s, rad/s] along / about the axes of ``frame`` (None:
        the planning frame), applied at the origin of ``link`` (None: the end-effector).
    duration: servo for this long [s]; None: until the handle is cancelled, with the deadman.
    deadman_timeout: stop when no twist update (``MoveHandle.update_twist``) arrived for this
        long [s] (only when ``duration`` is None).
    max_linear_speed / max_angular_speed: the twist is scaled down to these [m/s, rad/s].
    singularity_threshold: stop when the smallest singular value of the Jacobian falls below it.
    collision_lookahead: the state this far ahead [s] must be collision free, else stop.
    """

    twist: Tuple[float, float, float, float, float, float]
    frame: Optional[str] = None
    link: Optional[str] = None
    duration: Optional[float] = None
    deadman_timeout: float = 0.5
    max_linear_speed: float = 0.25
    max_angular_speed: float = 0.8
    singularity_threshold: float = 0.02
    collision_lookahead: float = 0.15
    description: str = ""

    @classmethod
    def of(cls, twist: Any, frame: Optional[str] = None, duration: Any = None, **settings: Any) -> "ServoRequest":
        """From any twist format (see parse_twist); a TwistStamped's frame is used when
        ``frame`` is None."""
        tw, stamped = parse_twist(twist)
        frame = _merge_frames(_frame_name(frame, "frame"), stamped, "twist")
        settings.setdefault("description", f"servo({list(tw)}, frame={frame}, duration={duration})")
        return cls(tw, frame=frame, duration=None if duration is None else _finite(duration, "duration"),
                   **settings).validated()

    def validated(self) -> "ServoRequest":
        if not _is_sequence(self.twist) or len(self.twist) != 6:
            raise TargetError(f"twist: expected 6 numbers, got {self.twist!r}")
        [_finite(v, f"twist[{i}]") for i, v in enumerate(self.twist)]
        _frame_name(self.frame, "frame")
        _frame_name(self.link, "link")
        if self.duration is not None and _finite(self.duration, "duration") <= 0:
            raise TargetError(f"duration: {self.duration} must be > 0 s (or None)")
        for name in ("deadman_timeout", "max_linear_speed", "max_angular_speed", "singularity_threshold",
                     "collision_lookahead"):
            if _finite(getattr(self, name), name) <= 0:
                raise TargetError(f"{name}: {getattr(self, name)} must be > 0")
        return self


def _short(value: Any) -> str:
    if _is_sequence(value):
        return "[" + ", ".join(f"{float(v):.4g}" if isinstance(v, (numbers.Real, np.floating)) else repr(v)
                               for v in np.asarray(value).reshape(-1)[:16]) + "]"
    return type(value).__name__


def constraint_from_planning(c: Any) -> ConstraintSpec:
    """A spec of a planning-library constraint (``arm_commander.planning.constraints``), which
    is expressed in the planning frame; duck-typed so that this module needs no planning import."""
    name = type(c).__name__
    if name == "OrientationConstraint":
        q = tf.matrix_to_quaternion(np.asarray(c.orientation))
        return OrientationConstraintSpec(tuple(float(v) for v in q), tuple(c.tolerance), None, c.link)
    if name == "PositionConstraint":
        if getattr(c, "box_pose", None) is not None:
            raise TargetError("position constraint with a box_pose: give a PositionConstraintSpec "
                              "with a frame instead")
        return PositionConstraintSpec(tuple(c.minimum), tuple(c.maximum), None, c.link)
    if name == "JointConstraint":
        return JointConstraintSpec(c.joint, c.minimum, c.maximum)
    raise TargetError(f"path constraint: {c!r} is not a constraint")
