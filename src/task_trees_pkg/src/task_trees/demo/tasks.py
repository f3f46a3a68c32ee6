"""A small generic task set built from the move library, for any arm: the demo/test application.

`build_demo_manager(arm_commander, **options)` is a task-manager factory for the generic task
server node (param `factory: task_trees.demo.tasks:build_demo_manager`). It registers:

================  =============================================  =================================
task              parameters (JSON object)                       subtree
================  =============================================  =================================
MoveNamedPoseTask {"named_pose": "home"}                         DoMoveNamedPose
MoveJointTask     {"joints": [j1, ..., jn]} (null = keep joint)   DoMoveJointPose
MoveXYZTask       {"position": [x, y, z]} (null = keep), optional DoMoveXYZ
                  "cartesian": bool, "reference_frame": str
MoveSequenceTask  {"named_poses": ["home", "zero", ...]}         DoMoveNamedPose per entry
================  =============================================  =================================

Targets are bound at tick time to the current task's parameters (`TaskParameter`), so one tree
serves every task of a class. Validators reject bad parameters naming the value before anything
moves (the task becomes INVALID).
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Optional

import py_trees

from arm_commander.validation.checks import is_number
from task_trees.behaviours.move import DoMoveJointPose, DoMoveNamedPose, DoMoveXYZ
from task_trees.manager.task_manager import TaskManager
from task_trees.scene.model import TaskSceneModel

TASK_NAMES = ("MoveNamedPoseTask", "MoveJointTask", "MoveXYZTask", "MoveSequenceTask")


class TaskParameter:
    """A tick-time bound parameter: the value of `key` in the parameters of the manager's
    current task (optionally item `index` of a list value)."""

    def __init__(self, manager: TaskManager, key: str, index: Optional[int] = None, default: Any = None) -> None:
        self.manager = manager
        self.key = key
        self.index = index
        self.default = default
        self.__name__ = f"task.parameters[{key!r}]" + (f"[{index}]" if index is not None else "")

    def __call__(self) -> Any:
        task = self.manager.current_task
        if task is None:
            raise LookupError(f"{self.__name__}: the manager has no current task")
        value = task.parameters.get(self.key, self.default)
        if self.index is not None:
            value = value[self.index]
        return value


def _is_number(x: Any) -> bool:
    return is_number(x) and math.isfinite(float(x))


def _check_vector(value: Any, length: int, what: str, allow_null: bool = True) -> Optional[str]:
    if not isinstance(value, list) or len(value) != length:
        return f"{what}: expected a list of {length} numbers{' or nulls' if allow_null else ''}, got {value!r}"
    for i, x in enumerate(value):
        if x is None and allow_null:
            continue
        if not _is_number(x):
            allowed = "a finite number or null" if allow_null else "a finite number"
            return f"{what}[{i}]: expected {allowed}, got {x!r} (in {value!r})"
    return None


def _check_keys(parameters: Mapping[str, Any], required: tuple, optional: tuple = ()) -> Optional[str]:
    missing = [k for k in required if k not in parameters]
    if missing:
        return f"missing parameter(s) {', '.join(missing)} (got {sorted(parameters)})"
    unknown = sorted(set(parameters) - set(required) - set(optional))
    if unknown:
        return f"unknown parameter(s) {', '.join(unknown)} (allowed: {', '.join(required + optional)})"
    return None


def build_demo_manager(arm_commander: Any, *, name: str = "demo", tick_rate_hz: float = 20.0,
                       scene_config: str = "", ready_timeout: float = 10.0,
                       velocity_scaling: Optional[float] = None) -> TaskManager:
    """An unstarted TaskManager with the demo task set over `arm_commander` (a GeneralCommander).

    `scene_config` (optional) is a task scene YAML whose named poses are valid `named_pose`
    values besides the commander's own; `velocity_scaling` (optional, in (0, 1]) is applied to
    the commander's moves."""
    scene = TaskSceneModel.load(scene_config) if scene_config else None
    if velocity_scaling is not None:
        arm_commander.set_max_velocity_scaling_factor(velocity_scaling)
    manager = TaskManager(name, tick_rate_hz=tick_rate_hz, arm_commander=arm_commander, scene=scene)
    tasks = _DemoTasks(manager, arm_commander, scene, ready_timeout)
    manager.register_task("MoveNamedPoseTask", tasks.named_subtree, tasks.validate_named)
    manager.register_task("MoveJointTask", tasks.joints_subtree, tasks.validate_joints)
    manager.register_task("MoveXYZTask", tasks.xyz_subtree, tasks.validate_xyz)
    manager.register_task("MoveSequenceTask", tasks.sequence_subtree, tasks.validate_sequence)
    return manager


class _DemoTasks:
    """The validators and subtree factories of the demo task set over one manager."""

    def __init__(self, manager: TaskManager, arm_commander: Any, scene: Optional[TaskSceneModel],
                 ready_timeout: float) -> None:
        self.manager = manager
        self.arm_commander = arm_commander
        self.scene = scene
        self.ready_timeout = ready_timeout
        self.n_joints = len(arm_commander.current_joint_positions_as_list())

    # ---------------------------------------------------------------- validators
    def known_pose_names(self) -> list:
        names = set(self.arm_commander.list_named_poses())
        if self.scene is not None:
            names |= set(self.scene.named_poses)
        return sorted(names)

    def pose_name_problem(self, value: Any, what: str) -> Optional[str]:
        if not isinstance(value, str) or not value:
            return f"{what}: expected a pose name, got {value!r}"
        if self.scene is not None and self.scene.has_named_pose(value):
            return None
        known = self.known_pose_names()
        if value not in known:
            return f"{what}: unknown named pose {value!r} (known: {', '.join(known)})"
        return None

    def validate_named(self, parameters: Mapping[str, Any]) -> Optional[str]:
        return (_check_keys(parameters, ("named_pose",))
                or self.pose_name_problem(parameters["named_pose"], "named_pose"))

    def validate_joints(self, parameters: Mapping[str, Any]) -> Optional[str]:
        return _check_keys(parameters, ("joints",)) or _check_vector(parameters["joints"], self.n_joints, "joints")

    def validate_xyz(self, parameters: Mapping[str, Any]) -> Optional[str]:
        problem = _check_keys(parameters, ("position",), ("cartesian", "reference_frame"))
        problem = problem or _check_vector(parameters["position"], 3, "position")
        if problem:
            return problem
        if "cartesian" in parameters and not isinstance(parameters["cartesian"], bool):
            return f"cartesian: expected true or false, got {parameters['cartesian']!r}"
        frame = parameters.get("reference_frame")
        if frame is not None and (not isinstance(frame, str) or not frame):
            return f"reference_frame: expected a frame name, got {frame!r}"
        return None

    def validate_sequence(self, parameters: Mapping[str, Any]) -> Optional[str]:
        problem = _check_keys(parameters, ("named_poses",))
        if problem:
            return problem
        poses = parameters["named_poses"]
        if not isinstance(poses, list) or not 1 <= len(poses) <= MAX_SEQUENCE:
            return f"named_poses: expected a list of 1 to {MAX_SEQUENCE} pose names, got {poses!r}"
        for i, pose in enumerate(poses):
            problem = self.pose_name_problem(pose, f"named_poses[{i}]")
            if problem:
                return problem
        return None

    # ---------------------------------------------------------------- subtrees
    def named_subtree(self) -> py_trees.behaviour.Behaviour:
        return DoMoveNamedPose("move_to_named_pose", arm_commander=self.arm_commander,
                               named_pose=TaskParameter(self.manager, "named_pose"),
                               ready_timeout=self.ready_timeout)

    def joints_subtree(self) -> py_trees.behaviour.Behaviour:
        return DoMoveJointPose("move_to_joints", arm_commander=self.arm_commander,
                               joint_pose=TaskParameter(self.manager, "joints"), ready_timeout=self.ready_timeout)

    def xyz_subtree(self) -> py_trees.behaviour.Behaviour:
        # cartesian is fixed per behaviour, so the task's flag selects one of two behaviours; the
        # conditions exclude each other, so a failed linear move does not fall back to a free one.
        manager = self.manager

        def wants_cartesian() -> bool:
            return bool(TaskParameter(manager, "cartesian", default=False)())

        frame = TaskParameter(manager, "reference_frame")
        linear = DoMoveXYZ("move_xyz_linear", wants_cartesian, arm_commander=self.arm_commander,
                           position=TaskParameter(manager, "position"), cartesian=True, reference_frame=frame,
                           ready_timeout=self.ready_timeout)
        free = DoMoveXYZ("move_xyz", lambda: not wants_cartesian(), arm_commander=self.arm_commander, cartesian=False,
                         position=TaskParameter(manager, "position"), reference_frame=frame,
                         ready_timeout=self.ready_timeout)
        return py_trees.composites.Selector("move_xyz_by_mode", memory=True, children=[linear, free])

    def sequence_subtree(self) -> py_trees.behaviour.Behaviour:
        manager = self.manager
        steps = []
        for i in range(MAX_SEQUENCE):
            def present(i: int = i) -> bool:
                return i < len(TaskParameter(manager, "named_poses", default=[])())
            steps.append(DoMoveNamedPose(f"move_to_pose_{i}", present, arm_commander=self.arm_commander,
                                         named_pose=TaskParameter(manager, "named_poses", index=i),
                                         ready_timeout=self.ready_timeout))
        return py_trees.composites.Sequence("move_through_named_poses", memory=True, children=steps)


MAX_SEQUENCE = 4   # MoveSequenceTask: the tree holds this many steps; each runs if the list is long enough
