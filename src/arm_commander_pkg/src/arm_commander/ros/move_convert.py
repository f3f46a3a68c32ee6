"""MoveRequest <-> arm_commander_pkg/MoveGoal and ServoRequest <-> ServoGoal: the conversions the
commander node and its clients (the ROS core) share.

The move action's goal carries every field of a :class:`~.targets.MoveRequest`, so the ROS core
sends exactly what the GeneralCommander built and the node plans exactly what the in-process
core would plan. "Not given" components travel as ``*_given`` flags; optional positive numbers
(max_cartesian_speed, goal tolerances) travel as 0 = None, which is unambiguous because a given
value must be > 0.

:func:`request_from_goal` is also the validation of goals from any other client: every error
is a TargetError naming the field and the value (the node rejects the goal with it).
"""
from __future__ import annotations

from typing import Optional, Sequence

from arm_commander_pkg.msg import (
    JointConstraint,
    MoveGoal,
    MoveTarget,
    OrientationConstraint,
    PathConstraints,
    PositionConstraint,
    ServoGoal,
)
from geometry_msgs.msg import Quaternion

from arm_commander.api.constraints import JointConstraintSpec, OrientationConstraintSpec, PositionConstraintSpec
from arm_commander.api.poses import TargetError
from arm_commander.api.requests import (
    DEFAULT_CARTESIAN_STEP,
    DEFAULT_PLANNING_TIME,
    MoveKind,
    MoveRequest,
    PoseSpec,
    ServoRequest,
)
from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import pose_matrix
from arm_commander.validation.checks import finite_float, short_repr
from arm_commander.validation.planning_limits import MAX_WAYPOINTS

KIND_TO_MSG = {
    MoveKind.NAMED: MoveGoal.NAMED, MoveKind.JOINT: MoveGoal.JOINT, MoveKind.POSE: MoveGoal.POSE,
    MoveKind.POSITION: MoveGoal.POSITION, MoveKind.ORIENTATION: MoveGoal.ORIENTATION,
    MoveKind.DISPLACEMENT: MoveGoal.DISPLACEMENT, MoveKind.MULTI_POSE: MoveGoal.MULTI_POSE,
    MoveKind.MULTI_POSITION: MoveGoal.MULTI_POSITION,
}
MSG_TO_KIND = {v: k for k, v in KIND_TO_MSG.items()}

#: Size bounds of a goal's lists, checked before anything is converted (a goal with a million
#: values is refused at once, its echo cut): joints per list (a manipulator has at most a few
#: dozen), targets (waypoints) of one goal, and constraints per kind.
MAX_GOAL_JOINTS = 64
MAX_GOAL_TARGETS = MAX_WAYPOINTS  # the planning limit: one number for both paths
MAX_GOAL_CONSTRAINTS = 64


def _none_to_zero(value: Optional[float]) -> float:
    return 0.0 if value is None else float(value)


def _zero_to_none(value: float) -> Optional[float]:
    return None if value == 0.0 else float(value)


def _or_default(value: float, default: float) -> float:
    return default if value == 0.0 else float(value)


def _opt_str(value: str) -> Optional[str]:
    return value if value else None


# ------------------------------------------------------------------------------ request -> goal

def _target_msg(spec: PoseSpec) -> MoveTarget:
    msg = MoveTarget()
    msg.position = [0.0 if v is None else float(v) for v in spec.position]
    msg.position_given = [v is not None for v in spec.position]
    msg.rpy = [0.0 if v is None else float(v) for v in spec.rpy]
    msg.rpy_given = [v is not None for v in spec.rpy]
    if spec.quaternion is not None:
        msg.has_quaternion = True
        msg.quaternion = Quaternion(*[float(v) for v in spec.quaternion])
    else:
        msg.quaternion = Quaternion(0.0, 0.0, 0.0, 1.0)
    msg.frame = spec.frame or ""
    return msg


def _box_pose_list(box_pose: Optional[Sequence[float]]) -> list:
    """A spec's box pose as the message carries it: [] or 7 numbers (xyz + quaternion xyzw)."""
    if box_pose is None:
        return []
    p, q = tf.matrix_to_pose(pose_matrix(list(box_pose), "box_pose", error=TargetError))
    return [float(v) for v in (*p, *q)]


def constraints_msg(constraints: Sequence) -> PathConstraints:
    msg = PathConstraints()
    for c in constraints:
        if isinstance(c, OrientationConstraintSpec):
            msg.orientations.append(OrientationConstraint(
                link=c.link or "", frame=c.frame or "",
                orientation=[] if c.orientation is None else [float(v) for v in c.orientation],
                tolerance=[float(v) for v in c.tolerance]))
        elif isinstance(c, PositionConstraintSpec):
            msg.positions.append(PositionConstraint(link=c.link or "", frame=c.frame or "",
                                                    minimum=[float(v) for v in c.minimum],
                                                    maximum=[float(v) for v in c.maximum],
                                                    box_pose=_box_pose_list(c.box_pose)))
        elif isinstance(c, JointConstraintSpec):
            msg.joints.append(JointConstraint(joint=c.joint, minimum=float(c.minimum), maximum=float(c.maximum)))
        else:
            raise TargetError(f"path constraint: {c!r} is not a constraint spec")
    return msg


def goal_from_request(request: MoveRequest) -> MoveGoal:
    """The MoveGoal carrying every field of ``request``."""
    goal = MoveGoal(kind=KIND_TO_MSG[request.kind])
    goal.named_pose = request.named_pose or ""
    goal.joint_names = list(request.joint_names)
    goal.joint_positions = [0.0 if v is None else float(v) for v in request.joint_positions]
    given = [v is not None for v in request.joint_positions]
    goal.joint_given = [] if all(given) else given
    goal.targets = [_target_msg(t) for t in request.targets]
    goal.displacement = [float(v) for v in request.displacement] if request.kind is MoveKind.DISPLACEMENT else []
    goal.frame = request.frame or ""
    goal.link = request.link or ""
    goal.cartesian = bool(request.cartesian)
    goal.free_orientation = bool(request.free_orientation)
    goal.free_position = bool(request.free_position)
    goal.constraints = constraints_msg(request.constraints)
    goal.velocity_scaling = float(request.velocity_scaling)
    goal.acceleration_scaling = float(request.acceleration_scaling)
    goal.max_cartesian_speed = _none_to_zero(request.max_cartesian_speed)
    goal.planning_time = float(request.planning_time)
    goal.planner = request.planner or ""
    goal.goal_joint_tolerance = float(request.goal_joint_tolerance)
    goal.goal_position_tolerance = _none_to_zero(request.goal_position_tolerance)
    goal.goal_orientation_tolerance = _none_to_zero(request.goal_orientation_tolerance)
    goal.cartesian_step = float(request.cartesian_step)
    goal.accept_fraction = float(request.accept_fraction)
    goal.description = request.description
    return goal


# ------------------------------------------------------------------------------ goal -> request

def _target_spec(msg: MoveTarget, name: str) -> PoseSpec:
    if len(msg.position_given) != 3 or len(msg.rpy_given) != 3:
        raise TargetError(f"{name}: position_given and rpy_given must have 3 entries")
    position = tuple(float(v) if g else None for v, g in zip(msg.position, msg.position_given, strict=False))
    rpy = tuple(float(v) if g else None for v, g in zip(msg.rpy, msg.rpy_given, strict=False))
    quaternion = None
    if msg.has_quaternion:
        q = msg.quaternion
        quaternion = (float(q.x), float(q.y), float(q.z), float(q.w))
        if any(rpy_v is not None for rpy_v in rpy):
            raise TargetError(f"{name}: give either a quaternion or rpy components, not both")
    return PoseSpec(position, rpy, quaternion, _opt_str(msg.frame))


def _constraint_specs(msg: PathConstraints) -> tuple:
    specs: list = []
    for c in msg.orientations:
        specs.append(OrientationConstraintSpec(
            orientation=tuple(float(v) for v in c.orientation) if len(c.orientation) else None,
            tolerance=tuple(float(v) for v in c.tolerance), frame=_opt_str(c.frame), link=_opt_str(c.link)))
    for i, c in enumerate(msg.positions):
        if len(c.box_pose) not in (0, 7):
            raise TargetError(f"constraints.positions[{i}].box_pose: expected [] or 7 numbers (xyz + quaternion "
                              f"xyzw), got {len(c.box_pose)}")
        specs.append(PositionConstraintSpec(tuple(float(v) for v in c.minimum), tuple(float(v) for v in c.maximum),
                                            _opt_str(c.frame), _opt_str(c.link),
                                            tuple(float(v) for v in c.box_pose) if len(c.box_pose) else None))
    for c in msg.joints:
        specs.append(JointConstraintSpec(c.joint, float(c.minimum), float(c.maximum)))
    return tuple(specs)


def check_list_sizes(goal, bounds: dict) -> None:
    """TargetError naming the first list field of ``goal`` longer than its bound in ``bounds``
    (field path -> maximum length; "a.b" for a field of a sub-message)."""
    for path, maximum in bounds.items():
        value = goal
        for part in path.split("."):
            value = getattr(value, part)
        if len(value) > maximum:
            raise TargetError(f"{path}: {len(value)} entries, more than the maximum of {maximum}")


_MOVE_BOUNDS = {"joint_names": MAX_GOAL_JOINTS, "joint_positions": MAX_GOAL_JOINTS, "joint_given": MAX_GOAL_JOINTS,
                "targets": MAX_GOAL_TARGETS, "displacement": 3, "constraints.joints": MAX_GOAL_CONSTRAINTS,
                "constraints.orientations": MAX_GOAL_CONSTRAINTS, "constraints.positions": MAX_GOAL_CONSTRAINTS}
_SERVO_BOUNDS = {"twist": 6}


def request_from_goal(goal: MoveGoal) -> MoveRequest:
    """The validated MoveRequest of a goal; TargetError naming the bad field and value."""
    check_list_sizes(goal, _MOVE_BOUNDS)
    kind = MSG_TO_KIND.get(goal.kind)
    if kind is None:
        known = ", ".join(f"{v}={k.name}" for k, v in KIND_TO_MSG.items())
        raise TargetError(f"kind: {goal.kind} is not a move kind (known: {known})")
    positions = [float(v) for v in goal.joint_positions]
    if len(goal.joint_given):
        if len(goal.joint_given) != len(positions):
            raise TargetError(f"joint_given: {len(goal.joint_given)} flags for {len(positions)} joint positions")
        joint_values = tuple(v if g else None for v, g in zip(positions, goal.joint_given, strict=False))
    else:
        joint_values = tuple(positions)
    if kind is MoveKind.DISPLACEMENT:
        if len(goal.displacement) != 3:
            raise TargetError(f"displacement: expected [dx, dy, dz], got {short_repr(list(goal.displacement))}")
        displacement = tuple(float(v) for v in goal.displacement)
    else:
        displacement = (0.0, 0.0, 0.0)
    for i, v in enumerate(goal.joint_positions):
        finite_float(v, f"joint_positions[{i}]", error=TargetError)
    request = MoveRequest(
        kind=kind,
        named_pose=goal.named_pose or None,
        joint_positions=joint_values if kind is MoveKind.JOINT else (),
        joint_names=tuple(goal.joint_names),
        targets=tuple(_target_spec(t, f"targets[{i}]") for i, t in enumerate(goal.targets)),
        displacement=displacement,
        frame=_opt_str(goal.frame),
        link=_opt_str(goal.link),
        cartesian=bool(goal.cartesian) or kind in (MoveKind.MULTI_POSE, MoveKind.MULTI_POSITION),
        free_orientation=bool(goal.free_orientation),
        free_position=bool(goal.free_position),
        constraints=_constraint_specs(goal.constraints),
        velocity_scaling=_or_default(goal.velocity_scaling, 1.0),
        acceleration_scaling=_or_default(goal.acceleration_scaling, 1.0),
        max_cartesian_speed=_zero_to_none(goal.max_cartesian_speed),
        planning_time=_or_default(goal.planning_time, DEFAULT_PLANNING_TIME),
        planner=_opt_str(goal.planner),
        goal_joint_tolerance=float(goal.goal_joint_tolerance),
        goal_position_tolerance=_zero_to_none(goal.goal_position_tolerance),
        goal_orientation_tolerance=_zero_to_none(goal.goal_orientation_tolerance),
        cartesian_step=_or_default(goal.cartesian_step, DEFAULT_CARTESIAN_STEP),
        accept_fraction=_or_default(goal.accept_fraction, 1.0),
        description=goal.description or f"{kind.value} move",
    )
    return request.validated()


# ------------------------------------------------------------------------------ servo

#: Defaults of the Servo goal's optional numbers (0 in the goal = this value).
SERVO_DEFAULTS = {"deadman_timeout": 0.5, "max_linear_speed": 0.25, "max_angular_speed": 0.8,
                  "singularity_threshold": 0.02, "collision_lookahead": 0.15}


def request_from_servo_goal(goal) -> ServoRequest:
    """The validated ServoRequest of a Servo goal (TargetError naming the bad field)."""
    check_list_sizes(goal, _SERVO_BOUNDS)
    settings = {k: (float(getattr(goal, k)) or v) for k, v in SERVO_DEFAULTS.items()}
    if len(goal.twist) != 6:
        raise TargetError(f"twist: expected 6 numbers [vx, vy, vz, wx, wy, wz], got {short_repr(list(goal.twist))}")
    return ServoRequest.of(list(goal.twist), frame=goal.frame or None,
                           duration=float(goal.duration) if goal.duration != 0.0 else None,
                           link=goal.link or None, description=goal.description or "servo", **settings)


def servo_goal_from_request(request: ServoRequest) -> ServoGoal:
    """The Servo goal carrying every field of ``request``."""
    return ServoGoal(twist=[float(v) for v in request.twist], frame=request.frame or "", link=request.link or "",
                     duration=0.0 if request.duration is None else float(request.duration),
                     deadman_timeout=float(request.deadman_timeout),
                     max_linear_speed=float(request.max_linear_speed),
                     max_angular_speed=float(request.max_angular_speed),
                     singularity_threshold=float(request.singularity_threshold),
                     collision_lookahead=float(request.collision_lookahead), description=request.description)
