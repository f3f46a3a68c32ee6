"""The move library: ConditionalCommanderBehaviours for the GeneralCommander's move commands.

Every target parameter accepts a constant, a logical name of the task scene (looked up through the
scene model given as `scene=` or else the one on the manager's blackboard) or a function evaluated
at tick time; see `task_trees.behaviours.binding`. Position and rotation targets may also be
compositional, as in the published task_trees: a list of such items merged component by component
(`['positions.default_z', random_xy]`: z from the scene, x and y from the function).
The published constructor keywords and positional orders are accepted too
(`target_xyz`, `target_rpy`, `target_pose`, `target_joint_pose`, `target_poses`,
`target_xyz_list`, `dxyz`, `condition_policy`, `scene`, `constraint_fn`; see
`task_trees.behaviours.published`). Targets are resolved afresh at every activation, never cached; `None`
components mean "the current value at use time". Each behaviour issues its command with
`wait=False` and returns RUNNING, or FAILURE (with the reason recorded) when the target cannot be
resolved; the base class then follows the command to SUCCESS or FAILURE (see
`ConditionalCommanderBehaviour`).

Constant targets are checked at construction, so a malformed literal fails when the tree is built.
"""
from __future__ import annotations

from typing import Any, Optional, Sequence, Union

from py_trees.common import Status

from task_trees.behaviours import binding
from task_trees.behaviours.base import Policy
from task_trees.behaviours.conditions import Condition, ConditionForm
from task_trees.behaviours.move_base import Frame, MoveBehaviour, SceneConditionalCommanderBehaviour

__all__ = ["Frame", "MoveBehaviour", "SceneConditionalCommanderBehaviour", "DoMoveNamedPose", "DoMoveJointPose",
           "DoMovePose", "DoMoveXYZ", "DoRotate", "DoMoveXYZRPY", "DoMoveDisplaceXYZ", "DoMoveMultiXYZ",
           "DoMoveMultiPose", "DoServo"]


class DoMoveNamedPose(MoveBehaviour):
    """Move to a named pose. The name (constant or function) is looked up in the task scene's
    named poses (joint values -> `move_to_joint_pose`); a name the scene does not define goes to
    the commander's own named poses (`move_to_named_pose`)."""

    published_positional: tuple[str, ...] = ("arm_commander", "scene", "named_pose")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, named_pose: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        if not (isinstance(named_pose, str) or binding.is_function(named_pose)):
            raise TypeError(f"{self._what('named_pose')}: expected a name or a function, got {named_pose!r}")
        self.named_pose = self._param("named_pose", named_pose)

    def update_when_ready(self) -> Status:
        pose_name = binding.evaluate(self.named_pose)
        if not isinstance(pose_name, str) or not pose_name:
            return self.fail(f"named_pose: expected a pose name, got {pose_name!r}")
        scene = self.scene_or_none()
        if scene is not None and scene.has_named_pose(pose_name):
            self.arm_commander.move_to_joint_pose(list(scene.named_pose(pose_name)), wait=False)
        else:
            self.arm_commander.move_to_named_pose(pose_name, wait=False)
        self.feedback_message = f"moving to named pose '{pose_name}'"
        return Status.RUNNING


class DoMoveJointPose(MoveBehaviour):
    """Move to joint values: a list (None = keep that joint), a scene named pose name, or a function."""

    published_aliases = {"target_joint_pose": "joint_pose"}
    published_positional: tuple[str, ...] = ("arm_commander", "target_joint_pose")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, joint_pose: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        if joint_pose is None:
            raise ValueError(f"{self._what('joint_pose')}: a target is required")
        if not isinstance(joint_pose, str) and not binding.is_function(joint_pose):
            binding.float_list(joint_pose, range(1, 64), self._what("joint_pose"))
        self.joint_pose = self._param("joint_pose", joint_pose)

    def update_when_ready(self) -> Status:
        target = binding.resolve(self.joint_pose, self._scene_lookup("named_pose"), self._what("joint_pose"))
        joints: Sequence[Optional[float]] = binding.float_list(target, range(1, 64), self._what("joint_pose"))
        if any(j is None for j in joints):
            joints = binding.fill_none(joints, self.arm_commander.current_joint_positions_as_list(),
                                       self._what("joint_pose"))
        self.arm_commander.move_to_joint_pose(joints, wait=False)
        self.feedback_message = f"moving to joints {joints}"
        return Status.RUNNING


class DoMovePose(MoveBehaviour):
    """Move to a pose: 6 floats xyzrpy (None = current value) or 7 floats xyzq (None only in xyz),
    a scene pose name, or a function; in `reference_frame`. A pose object (Pose, PoseStamped) goes
    to the commander as it is."""

    published_aliases = {"target_pose": "pose"}
    published_positional: tuple[str, ...] = ("arm_commander", "target_pose", "reference_frame")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, pose: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        if _is_pose_object(pose):
            self.pose = self._param("pose", pose)
            return
        self._check_constant(pose, (6, 7), "pose")
        if not isinstance(pose, str) and not binding.is_function(pose):
            _complete_pose(binding.float_list(pose, (6, 7), self._what("pose")), None, self._what("pose"))
        self.pose = self._param("pose", pose)

    def update_when_ready(self) -> Status:
        frame = self.resolve_frame()
        target = binding.resolve(self.pose, self._scene_lookup("pose"), self._what("pose"))
        if _is_pose_object(target):
            self.arm_commander.move_to_pose(target, reference_frame=frame, wait=False)
            self.feedback_message = f"moving to pose {target!r}"
            return Status.RUNNING
        values = binding.float_list(target, (6, 7), self._what("pose"))
        current = self._current_pose(frame) if any(v is None for v in values) else None
        pose = _complete_pose(values, current, self._what("pose"))
        self.arm_commander.move_to_pose(pose, reference_frame=frame, wait=False)
        self.feedback_message = f"moving to pose {pose} in {frame or 'the default frame'}"
        return Status.RUNNING


def _is_pose_object(value: Any) -> bool:
    """A Pose / PoseStamped-like object (geometry_msgs or ours), validated by the commander."""
    return hasattr(value, "pose") or (hasattr(value, "position") and hasattr(value, "orientation"))


def _complete_pose(values: list, current: Optional[list], what: str) -> list:
    """A new complete pose list; None components taken from `current` (xyzrpy)."""
    if len(values) == 7 and any(v is None for v in values[3:]):
        raise ValueError(f"{what}: a quaternion cannot be partial, got {values!r} (use xyzrpy with None)")
    if current is None:
        return list(values)
    return binding.fill_none(values[:3], current[:3], what) + (
        binding.fill_none(values[3:], current[3:], what) if len(values) == 6 else list(values[3:]))


class DoMoveXYZ(MoveBehaviour):
    """Move to a position [x, y, z] (None = current value), keeping the orientation; a scene
    position name, a function or a composite of these. A linear (cartesian) path by default, as
    in the published task_trees; `cartesian=False` plans a free path."""

    published_aliases = {"target_xyz": "position"}
    published_positional: tuple[str, ...] = ("arm_commander", "scene", "target_xyz", "reference_frame", "cartesian",
                                             "constraint_fn")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, position: Any, cartesian: bool = True,
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        binding.check_composite(position, 3, self._what("position"))
        self.position = self._param("position", position)
        self.cartesian = bool(cartesian)
        if not cartesian:
            self._param("cartesian", False)

    def update_when_ready(self) -> Status:
        frame = self.resolve_frame()
        x, y, z = binding.compose(self.position, self._scene_lookup("position"), 3, self._what("position"))
        self.add_constraints()
        # None goes to the commander, whose move_to_position takes the current value at command time.
        self.arm_commander.move_to_position(x=x, y=y, z=z, cartesian=self.cartesian, reference_frame=frame,
                                            wait=False)
        self.feedback_message = f"moving to position {[x, y, z]} in {frame or 'the default frame'}"
        return Status.RUNNING


class DoRotate(MoveBehaviour):
    """Rotate to [roll, pitch, yaw] (None = current value), keeping the position; a scene
    rotation name, a function or a composite of these."""

    published_aliases = {"target_rpy": "rotation"}
    published_positional: tuple[str, ...] = ("arm_commander", "scene", "target_rpy", "reference_frame")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, rotation: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        binding.check_composite(rotation, 3, self._what("rotation"))
        self.rotation = self._param("rotation", rotation)

    def update_when_ready(self) -> Status:
        frame = self.resolve_frame()
        roll, pitch, yaw = binding.compose(self.rotation, self._scene_lookup("rotation"), 3, self._what("rotation"))
        self.arm_commander.rotate_to_orientation(roll=roll, pitch=pitch, yaw=yaw, reference_frame=frame, wait=False)
        self.feedback_message = f"rotating to {[roll, pitch, yaw]} in {frame or 'the default frame'}"
        return Status.RUNNING


class DoMoveXYZRPY(MoveBehaviour):
    """Move to a position and a rotation given separately (each a list with None = current value,
    a scene name, a function or a composite of these), e.g. `position='above_box', rotation='alpha'`."""

    published_aliases = {"target_xyz": "position", "target_rpy": "rotation"}
    published_positional: tuple[str, ...] = ("arm_commander", "scene", "target_xyz", "target_rpy", "reference_frame",
                                             "constraint_fn")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, position: Any = None,
                 rotation: Any = None, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        if position is None and rotation is None:
            raise ValueError(f"{self._what('position/rotation')}: give a position, a rotation or both")
        for what, value in (("position", position), ("rotation", rotation)):
            if value is not None:
                binding.check_composite(value, 3, self._what(what))
                self._param(what, value)
        self.position, self.rotation = position, rotation

    def update_when_ready(self) -> Status:
        frame = self.resolve_frame()
        xyz: list = [None] * 3
        rpy: list = [None] * 3
        if self.position is not None:
            xyz = binding.compose(self.position, self._scene_lookup("position"), 3, self._what("position"))
        if self.rotation is not None:
            rpy = binding.compose(self.rotation, self._scene_lookup("rotation"), 3, self._what("rotation"))
        values = xyz + rpy
        pose = binding.fill_none(values, self._current_pose(frame), self._what("pose")) \
            if any(v is None for v in values) else values
        self.add_constraints()
        self.arm_commander.move_to_pose(pose, reference_frame=frame, wait=False)
        self.feedback_message = f"moving to xyzrpy {pose} in {frame or 'the default frame'}"
        return Status.RUNNING


class DoMoveDisplaceXYZ(MoveBehaviour):
    """Move by a displacement along a cartesian path, along the axes of `reference_frame`:
    (dx, dy, dz), each a number or a function (None = 0), or the published `dxyz`: a
    (compositional) 3-vector target, None components = 0."""

    published_positional: tuple[str, ...] = ("arm_commander", "scene", "dxyz", "reference_frame")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, dx: Any = 0.0, dy: Any = 0.0,
                 dz: Any = 0.0, dxyz: Any = None, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        self.dxyz = dxyz
        if dxyz is not None:
            if any(binding.is_function(v) or v for v in (dx, dy, dz)):
                raise TypeError(f"{self._what('dxyz')}: give dxyz (the published form) or dx/dy/dz, not both")
            binding.check_composite(dxyz, 3, self._what("dxyz"))
            self._param("dxyz", dxyz)
        for what, value in (("dx", dx), ("dy", dy), ("dz", dz)):
            if not binding.is_function(value) and value is not None:
                binding.float_list([value], (1,), self._what(what))
            self._param(what, value)
        self.dx, self.dy, self.dz = dx, dy, dz

    def update_when_ready(self) -> Status:
        values: list[Any] = []
        if self.dxyz is not None:
            merged = binding.compose(self.dxyz, self._scene_lookup("position"), 3, self._what("dxyz"))
            values = [0.0 if v is None else v for v in merged]
        for what, value in (("dx", self.dx), ("dy", self.dy), ("dz", self.dz)) if self.dxyz is None else ():
            v = binding.evaluate(value)
            (number,) = binding.float_list([0.0 if v is None else v], (1,), self._what(what))
            values.append(number)
        self.arm_commander.move_displacement(*values, reference_frame=self.resolve_frame(), wait=False)
        self.feedback_message = f"moving by {values}"
        return Status.RUNNING


def _waypoints(behaviour: MoveBehaviour, value: Any, lengths: Sequence[int], lookup_method: str,
               what: str) -> list[list[Optional[float]]]:
    """A new list of waypoints from a list (of constants, names or functions) or a function."""
    items = binding.evaluate(value)
    if isinstance(items, (str, bytes)) or not isinstance(items, (list, tuple)) or not items:
        raise ValueError(f"{behaviour._what(what)}: expected a non-empty list of waypoints, got {items!r}")
    lookup = behaviour._scene_lookup(lookup_method)
    if tuple(lengths) == (3,):   # positions may be compositional, as in the published DoMoveMultiXYZ
        return [binding.compose(item, lookup, 3, f"{behaviour._what(what)}[{i}]") for i, item in enumerate(items)]
    return [binding.float_list(binding.resolve(item, lookup, f"{behaviour._what(what)}[{i}]"), lengths,
                               f"{behaviour._what(what)}[{i}]") for i, item in enumerate(items)]


def _fill_from_previous(points: list, start: list, what: str) -> list[list[float]]:
    """None components of each waypoint from the waypoint before it (the first from `start`)."""
    filled: list[list[float]] = []
    previous = list(start)
    for i, point in enumerate(points):
        if len(point) == 7:
            if any(v is None for v in point):
                raise ValueError(f"{what}[{i}]: a 7-value (xyzq) waypoint cannot be partial: {point!r}")
            complete = list(point)
        else:
            complete = binding.fill_none(point, previous, f"{what}[{i}]")
        filled.append(complete)
        if len(complete) == len(previous):
            previous = complete
        else:
            previous = complete[:3] + previous[3:]
    return filled


class DoMoveMultiXYZ(MoveBehaviour):
    """Move through positions along a cartesian path. `positions` is a list whose items are
    [x, y, z] lists, scene position names or functions, or a function returning such a list.
    A None component is the same component of the waypoint before (the first: the current one).
    """

    published_aliases = {"target_xyz_list": "positions"}
    published_positional: tuple[str, ...] = ("arm_commander", "scene", "target_xyz_list", "reference_frame")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, positions: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        _check_waypoints(self, positions, (3,), "positions")
        self.positions = self._param("positions", positions)

    def update_when_ready(self) -> Status:
        frame = self.resolve_frame()
        points = _waypoints(self, self.positions, (3,), "position", "positions")
        start = self._current_pose(frame)[:3] if any(v is None for p in points for v in p) else [0.0] * 3
        xyz_list = _fill_from_previous(points, start, self._what("positions"))
        self.arm_commander.move_to_multi_positions(xyz_list, reference_frame=frame, wait=False)
        self.feedback_message = f"moving through {len(xyz_list)} positions"
        return Status.RUNNING


class DoMoveMultiPose(MoveBehaviour):
    """Move through poses along a cartesian path. `poses` is a list whose items are 6-value
    (xyzrpy, None = the waypoint before's value) or 7-value (xyzq) lists, scene pose names or
    functions, or a function returning such a list."""

    published_aliases = {"target_poses": "poses"}
    published_positional: tuple[str, ...] = ("arm_commander", "scene", "target_poses", "reference_frame")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, poses: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        _check_waypoints(self, poses, (6, 7), "poses")
        self.poses = self._param("poses", poses)

    def update_when_ready(self) -> Status:
        frame = self.resolve_frame()
        points = _waypoints(self, self.poses, (6, 7), "pose", "poses")
        start = self._current_pose(frame) if any(v is None for p in points for v in p) else [0.0] * 6
        poses = _fill_from_previous(points, start, self._what("poses"))
        self.arm_commander.move_to_multi_poses(poses, reference_frame=frame, wait=False)
        self.feedback_message = f"moving through {len(poses)} poses"
        return Status.RUNNING


def _check_waypoints(behaviour: MoveBehaviour, value: Any, lengths: Sequence[int], what: str) -> None:
    if binding.is_function(value):
        return
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"{behaviour._what(what)}: expected a non-empty list of waypoints or a function, "
                         f"got {value!r}")
    for i, item in enumerate(value):
        if tuple(lengths) == (3,):
            binding.check_composite(item, 3, f"{behaviour._what(what)}[{i}]")
        elif not isinstance(item, str) and not binding.is_function(item):
            binding.float_list(item, lengths, f"{behaviour._what(what)}[{i}]")


class DoServo(MoveBehaviour):
    """Servo the end-effector with a twist [vx, vy, vz, wx, wy, wz] (or a function returning one)
    for `duration` seconds in `reference_frame`, as one asynchronous commander command
    (`servo_robot(twist, frame=..., time=..., wait=False)`)."""

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, twist: Any, duration: Any,
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        self._check_constant(twist, (6,), "twist", allow_none=False)
        if not binding.is_function(duration):
            binding.float_list([duration], (1,), self._what("duration"), allow_none=False)
            if float(duration) <= 0:
                raise ValueError(f"{self._what('duration')}: expected > 0 s, got {duration!r}")
        self.twist = self._param("twist", twist)
        self.duration = self._param("duration", duration)

    def update_when_ready(self) -> Status:
        frame = self.resolve_frame()
        twist = binding.float_list(binding.evaluate(self.twist), (6,), self._what("twist"), allow_none=False)
        (duration,) = binding.float_list([binding.evaluate(self.duration)], (1,), self._what("duration"),
                                         allow_none=False)
        assert duration is not None  # allow_none=False
        if duration <= 0:
            return self.fail(f"duration: expected > 0 s, got {duration}")
        self.arm_commander.servo_robot(twist, frame=frame, time=duration, wait=False)
        self.feedback_message = f"servoing with {twist} for {duration:g} s"
        return Status.RUNNING
