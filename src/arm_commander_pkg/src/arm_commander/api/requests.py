"""Typed move and servo requests of the GeneralCommander, and their validation.

A :class:`MoveRequest` is what a GeneralCommander hands to its core: one self-contained,
immutable, picklable (and JSON-able, :meth:`MoveRequest.to_dict`) description of a move. It
carries the *partial* target exactly as the caller gave it: a ``None`` component means "the
current value at the time the move is planned", which only the core knows. Resolution of
frames, named poses and ``None`` components is done by the core (``arm_commander.moves``),
never here. Pose values are parsed by :mod:`arm_commander.api.poses`; path constraints are the
specs of :mod:`arm_commander.api.constraints`.

Every validation error is a :class:`~.poses.TargetError` naming the field and the value.
"""
from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from arm_commander.api.constraints import (
    ConstraintSpec,
    JointConstraintSpec,
    OrientationConstraintSpec,
    PositionConstraintSpec,
    check_constraint,
)
from arm_commander.api.poses import (
    QUATERNION_NORM_TOLERANCE,
    TargetError,
    Twist,
    frame_name,
    merge_frames,
    parse_partial_rpy,
    parse_partial_xyz,
    parse_pose,
    parse_twist,
)
from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import unit_quaternion
from arm_commander.validation.checks import (
    check_name,
    finite_float,
    is_number,
    is_sequence,
    optional_float,
    short_repr,
    unique_names,
)
from arm_commander.validation.planning_limits import MAX_PLANNING_TIME, MAX_WAYPOINTS, MIN_CARTESIAN_STEP

__all__ = ["MoveKind", "PoseSpec", "MoveRequest", "ServoRequest", "DEFAULT_PLANNING_TIME",
           "DEFAULT_CARTESIAN_STEP"]

#: Planning time budget of a move when the caller sets none [s].
DEFAULT_PLANNING_TIME = 5.0
#: Distance between interpolated end-effector poses of a cartesian path [m].
DEFAULT_CARTESIAN_STEP = 0.01

OptFloat = Optional[float]
Quat = Tuple[float, float, float, float]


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
    quaternion: Optional[Quat] = None
    frame: Optional[str] = None

    @classmethod
    def from_pose(cls, value: Any, name: str = "pose") -> "PoseSpec":
        """A complete target from any accepted pose format."""
        T, frame = parse_pose(value, name)
        p, q = tf.matrix_to_pose(T)
        return cls((float(p[0]), float(p[1]), float(p[2])), (None, None, None),
                   (float(q[0]), float(q[1]), float(q[2]), float(q[3])), frame)

    def filled(self, current: np.ndarray) -> np.ndarray:
        """This target as a 4x4 pose, its None components taken from ``current`` (both in the
        target's frame); all angles None keep the current rotation as is (no rpy round trip)."""
        T = np.array(current, dtype=float)
        for i, v in enumerate(self.position):
            if v is not None:
                T[i, 3] = v
        if self.quaternion is not None:
            T[:3, :3] = tf.quaternion_to_matrix(self.quaternion)
        elif any(v is not None for v in self.rpy):
            now = tf.matrix_to_rpy(T[:3, :3])
            T[:3, :3] = tf.rpy_to_matrix([float(c) if v is None else v for c, v in zip(now, self.rpy, strict=True)])
        return T

    @property
    def complete(self) -> bool:
        """Whether no component is left to the current value."""
        return None not in self.position and (self.quaternion is not None or None not in self.rpy)

    def check(self, name: str) -> None:
        """TargetError naming ``name`` for a malformed component."""
        parse_partial_xyz(*self.position, name=f"{name}.position")
        parse_partial_rpy(*self.rpy, name=f"{name}.rpy")
        if self.quaternion is not None:
            unit_quaternion(self.quaternion, f"{name}.quaternion", error=TargetError,
                            norm_tolerance=QUATERNION_NORM_TOLERANCE)
        frame_name(self.frame, f"{name}.frame")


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
#: Settings that are fractions (0, 1].
_FRACTIONS = ("velocity_scaling", "acceleration_scaling", "accept_fraction")
#: Settings that must be > 0, with their documented bounds (validation/planning_limits.py):
#: name -> (minimum or None, maximum or None).
_BOUNDED: Dict[str, Tuple[Optional[float], Optional[float]]] = {
    "planning_time": (None, MAX_PLANNING_TIME), "cartesian_step": (MIN_CARTESIAN_STEP, None)}
#: Settings that must be > 0 or None (= not set).
_OPTIONAL_POSITIVE = ("max_cartesian_speed", "goal_position_tolerance", "goal_orientation_tolerance")
_CONSTRAINT_TYPES = {cls.__name__: cls for cls in (OrientationConstraintSpec, PositionConstraintSpec,
                                                   JointConstraintSpec)}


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
        planning_time: planner time budget [s], at most MAX_PLANNING_TIME (60 s).
        planner: OMPL planner name (None: default).
        goal_joint_tolerance: per-joint final position tolerance of the execution [rad]
            (0: the driver's default).
        goal_position_tolerance / goal_orientation_tolerance: the executed end pose must be
            this close to the target [m, rad] (None: not checked).
        cartesian_step: end-effector step of cartesian interpolation [m], at least
            MIN_CARTESIAN_STEP (1e-4 m); at most MAX_CARTESIAN_STEPS (5,000) steps a path.
        At most MAX_WAYPOINTS (1,000) targets (validation/planning_limits.py).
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
            raise TargetError(f"named_pose: expected a pose name (str), got {short_repr(name)}")
        settings.setdefault("description", f"move_to_named_pose({name!r})")
        return cls(MoveKind.NAMED, named_pose=name, **settings).validated()

    @classmethod
    def joint(cls, positions: Any, **settings: Any) -> "MoveRequest":
        """Move to joint positions: a sequence (group order; None = current) or a mapping
        joint name -> value (the joints not named keep their current value)."""
        names: Tuple[str, ...]
        if isinstance(positions, dict):
            names = tuple(positions)
            for n in names:
                if not isinstance(n, str):
                    raise TargetError(f"joint_pose: joint names must be strings, got {short_repr(n)}")
            values = tuple(optional_float(positions[n], f"joint_pose[{n!r}]", error=TargetError) for n in names)
        elif is_sequence(positions):
            names = ()
            values = tuple(optional_float(v, f"joint_pose[{i}]", error=TargetError) for i, v in enumerate(positions))
        else:
            raise TargetError(f"joint_pose: expected a list of joint values or a dict name -> value, "
                              f"got {short_repr(positions)}")
        if not values:
            raise TargetError("joint_pose: no joint values given")
        settings.setdefault("description", f"move_to_joint_pose({list(values)})")
        return cls(MoveKind.JOINT, joint_positions=values, joint_names=names, **settings).validated()

    @classmethod
    def pose(cls, pose: Any, frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """Move to a complete pose in any accepted format; ``frame`` (or the PoseStamped's)
        is its reference frame."""
        spec = PoseSpec.from_pose(pose, "target_pose")
        frame = merge_frames(frame_name(frame), spec.frame, "target_pose")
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
        return cls(MoveKind.POSE, targets=(spec,), frame=frame_name(frame), **settings).validated()

    @classmethod
    def position(cls, x: Any = None, y: Any = None, z: Any = None, frame: Optional[str] = None,
                 **settings: Any) -> "MoveRequest":
        """Move to a position (None components = current), keeping the current orientation."""
        spec = PoseSpec(parse_partial_xyz(x, y, z))
        settings.setdefault("description", f"move_to_position({x}, {y}, {z}, frame={frame})")
        return cls(MoveKind.POSITION, targets=(spec,), frame=frame_name(frame), **settings).validated()

    @classmethod
    def orientation(cls, roll: Any = None, pitch: Any = None, yaw: Any = None,
                    frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """Rotate to an orientation (None angles = current, in ``frame``), keeping the position."""
        spec = PoseSpec(rpy=parse_partial_rpy(roll, pitch, yaw))
        settings.setdefault("description", f"rotate_to_orientation({roll}, {pitch}, {yaw}, frame={frame})")
        return cls(MoveKind.ORIENTATION, targets=(spec,), frame=frame_name(frame), **settings).validated()

    @classmethod
    def displacement_of(cls, dx: Any = 0.0, dy: Any = 0.0, dz: Any = 0.0,
                        frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """Move the end-effector by (dx, dy, dz) along the axes of ``frame``, orientation kept."""
        d = (finite_float(dx, "dx", error=TargetError), finite_float(dy, "dy", error=TargetError),
             finite_float(dz, "dz", error=TargetError))
        settings.setdefault("cartesian", True)
        settings.setdefault("description", f"move_displacement({d[0]}, {d[1]}, {d[2]}, frame={frame})")
        return cls(MoveKind.DISPLACEMENT, displacement=d, frame=frame_name(frame), **settings).validated()

    @classmethod
    def multi_positions(cls, xyz_list: Any, frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """A cartesian path through positions (None components = the start pose's, as published)."""
        if not is_sequence(xyz_list) or len(xyz_list) == 0:
            raise TargetError(f"xyz_list: expected a non-empty list of [x, y, z], got {short_repr(xyz_list)}")
        _check_waypoint_count(len(xyz_list), "xyz_list")
        specs = []
        for i, xyz in enumerate(xyz_list):
            if not is_sequence(xyz) or len(xyz) != 3:
                raise TargetError(f"xyz_list[{i}]: expected 3 values [x, y, z] (None allowed), got {short_repr(xyz)}")
            specs.append(PoseSpec(parse_partial_xyz(xyz[0], xyz[1], xyz[2], name=f"xyz_list[{i}]")))
        settings["cartesian"] = True
        settings.setdefault("description", f"move_to_multi_positions({len(specs)} waypoints, frame={frame})")
        return cls(MoveKind.MULTI_POSITION, targets=tuple(specs), frame=frame_name(frame),
                   **settings).validated()

    @classmethod
    def multi_poses(cls, poses: Any, frame: Optional[str] = None, **settings: Any) -> "MoveRequest":
        """A cartesian path through complete poses (any accepted format each)."""
        if not is_sequence(poses) or len(poses) == 0:
            raise TargetError(f"waypoints_list: expected a non-empty list of poses, got {short_repr(poses)}")
        _check_waypoint_count(len(poses), "waypoints_list")
        specs = tuple(PoseSpec.from_pose(p, f"waypoints_list[{i}]") for i, p in enumerate(poses))
        settings["cartesian"] = True
        settings.setdefault("description", f"move_to_multi_poses({len(specs)} waypoints, frame={frame})")
        return cls(MoveKind.MULTI_POSE, targets=specs, frame=frame_name(frame), **settings).validated()

    # -------------------------------------------------------------- validation
    def validated(self) -> "MoveRequest":
        """Self, after checking every field; TargetError naming the field and value."""
        if not isinstance(self.kind, MoveKind):
            raise TargetError(f"kind: {short_repr(self.kind)} is not a MoveKind")
        frame_name(self.frame, "reference_frame")
        frame_name(self.link, "end-effector link")
        self._check_target()
        self._check_settings()
        return self

    def _check_target(self) -> None:
        """The target fields of the request's kind (see the class docstring)."""
        k = self.kind
        if k is MoveKind.NAMED and not (isinstance(self.named_pose, str) and self.named_pose):
            raise TargetError(f"named_pose: expected a pose name, got {short_repr(self.named_pose)}")
        if k is MoveKind.JOINT:
            self._check_joint_target()
        self._check_pose_targets()
        if k is MoveKind.DISPLACEMENT:
            if not is_sequence(self.displacement) or len(self.displacement) != 3:
                raise TargetError(f"displacement: expected (dx, dy, dz), got {short_repr(self.displacement)}")
            for a, v in zip(("dx", "dy", "dz"), self.displacement, strict=True):
                finite_float(v, a, error=TargetError)
        if self.free_orientation and k is not MoveKind.POSITION:
            raise TargetError("free_orientation applies to position moves only")
        if self.free_position and k is not MoveKind.ORIENTATION:
            raise TargetError("free_position applies to orientation moves only")

    def _check_pose_targets(self) -> None:
        k = self.kind
        if not is_sequence(self.targets):
            raise TargetError(f"targets: expected a tuple of PoseSpec, got {short_repr(self.targets)}")
        _check_waypoint_count(len(self.targets), "targets")
        if k in _SINGLE_TARGET and len(self.targets) != 1:
            raise TargetError(f"{k.value} move: expected exactly one target, got {len(self.targets)}")
        if k in _MULTI_TARGET:
            if not self.targets:
                raise TargetError(f"{k.value} move: no waypoints")
            if not self.cartesian:
                raise TargetError(f"{k.value} move: multi-waypoint moves are cartesian (cartesian=False given)")
        for i, t in enumerate(self.targets):
            if not isinstance(t, PoseSpec):
                raise TargetError(f"targets[{i}]: {short_repr(t)} is not a PoseSpec")
            t.check(f"targets[{i}]")

    def _check_joint_target(self) -> None:
        if not self.joint_positions:
            raise TargetError("joint_pose: no joint values given")
        for i, v in enumerate(self.joint_positions):
            optional_float(v, f"joint_pose[{i}]", error=TargetError)
        if self.joint_names:
            if len(self.joint_names) != len(self.joint_positions):
                raise TargetError(f"joint_pose: {len(self.joint_names)} names for "
                                  f"{len(self.joint_positions)} values")
            # A joint named twice must not reach the planner with "the last value wins".
            unique_names(self.joint_names, "joint_pose names", error=TargetError)

    def _check_settings(self) -> None:
        """Constraints, scalings, time budgets and tolerances."""
        for i, c in enumerate(self.constraints):
            check_constraint(c, f"path constraint [{i}]")
        for name in _FRACTIONS:
            finite_float(getattr(self, name), name, error=TargetError, positive=True, maximum=1.0)
        for name, (low, high) in _BOUNDED.items():
            finite_float(getattr(self, name), name, error=TargetError, positive=True, minimum=low, maximum=high)
        # 0 = the driver's default tolerance.
        finite_float(self.goal_joint_tolerance, "goal_joint_tolerance", error=TargetError, non_negative=True)
        for name in _OPTIONAL_POSITIVE:
            optional_float(getattr(self, name), name, error=TargetError, positive=True)
        if self.planner is not None:
            check_name(self.planner, "planner", error=TargetError)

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
            d["constraints"] = tuple(_constraint_from_dict(c) for c in d.get("constraints", ()))
            for key in ("joint_positions", "joint_names", "displacement"):
                if key in d:
                    d[key] = tuple(d[key])
            return cls(**d).validated()
        except TargetError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise TargetError(f"move request: malformed data {short_repr(data)}: {exc!r}") from None


def _check_waypoint_count(count: int, name: str) -> None:
    """TargetError when a request has more than MAX_WAYPOINTS targets (checked before parsing them)."""
    if count > MAX_WAYPOINTS:
        raise TargetError(f"{name}: {count} waypoints, more than the maximum of {MAX_WAYPOINTS}")


def _constraint_from_dict(data: Dict[str, Any]) -> ConstraintSpec:
    c = dict(data)
    ctype = _CONSTRAINT_TYPES[c.pop("type")]
    for key in ("orientation", "tolerance", "minimum", "maximum"):
        if isinstance(c.get(key), list):
            c[key] = tuple(c[key])
    return ctype(**c)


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

    twist: Twist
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
        frame = merge_frames(frame_name(frame, "frame"), stamped, "twist")
        settings.setdefault("description", f"servo({list(tw)}, frame={frame}, duration={duration})")
        return cls(tw, frame=frame, duration=optional_float(duration, "duration", error=TargetError),
                   **settings).validated()

    def validated(self) -> "ServoRequest":
        """Self, after checking every field; TargetError naming the field and value."""
        if not is_sequence(self.twist) or len(self.twist) != 6:
            raise TargetError(f"twist: expected 6 numbers, got {short_repr(self.twist)}")
        for i, v in enumerate(self.twist):
            finite_float(v, f"twist[{i}]", error=TargetError)
        frame_name(self.frame, "frame")
        frame_name(self.link, "link")
        optional_float(self.duration, "duration", error=TargetError, positive=True)
        for name in ("deadman_timeout", "max_linear_speed", "max_angular_speed", "singularity_threshold",
                     "collision_lookahead"):
            finite_float(getattr(self, name), name, error=TargetError, positive=True)
        return self


def _short(value: Any) -> str:
    """A compact text of a pose value for a command description (numbers to 4 digits)."""
    if is_sequence(value):
        return "[" + ", ".join(f"{float(v):.4g}" if is_number(v) else short_repr(v)
                               for v in np.asarray(value).reshape(-1)[:16]) + "]"
    return type(value).__name__
