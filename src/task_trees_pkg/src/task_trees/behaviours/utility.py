"""Utility behaviours of the published task_trees: Print, PrintPose, PrintPosesInFrame,
SimAttachObject and SimDetachObject.

`Print` and `PrintPose*` log through `task_trees.tools.logging_tools.logger` and are transparent:
SUCCESS, or FAILURE under a Selector (so the Selector goes on to its next child), as published.
The Sim*Object behaviours are commander behaviours: they wait for an idle commander, evaluate
their condition once and change the commander's planning scene at once (no move command):
SUCCESS, or FAILURE naming the reason (e.g. attaching an object the scene does not have).
"""
from __future__ import annotations

from typing import Any, Callable, Optional, Union

import py_trees
from py_trees.common import Status

from task_trees.behaviours import binding
from task_trees.behaviours.base import ConditionalCommanderBehaviour, Policy, default_policy_for
from task_trees.behaviours.conditions import Condition, ConditionForm
from task_trees.tools.logging_tools import logger


def _transparent(behaviour: py_trees.behaviour.Behaviour) -> Status:
    return Status.FAILURE if default_policy_for(behaviour) is Policy.FAILURE_IF_FALSE else Status.SUCCESS


class Print(py_trees.behaviour.Behaviour):
    """Log a message (a string or a function returning one) and, with `print_tree`, the ascii
    tree of the parent's subtree."""

    def __init__(self, msg: Any, print_tree: bool = False, name: str = "print_behaviour") -> None:
        super().__init__(name)
        if not (isinstance(msg, str) or binding.is_function(msg)):
            raise TypeError(f"Print '{name}': msg must be a string or a function returning one, got {msg!r}")
        self.msg = msg
        self.print_tree = bool(print_tree)

    def update(self) -> Status:
        try:
            text = binding.evaluate(self.msg)
        except Exception as exc:  # noqa: BLE001 - a tracing behaviour must not stop the tree
            text = f"<the message function raised {type(exc).__name__}: {exc}>"
        logger.info(f"{self.name}: {text}")
        if self.print_tree and self.parent is not None:
            logger.info(py_trees.display.ascii_tree(self.parent))
        return _transparent(self)


class PrintPose(py_trees.behaviour.Behaviour):
    """Log the end-effector pose (xyzrpy, in the commander's default frame) and the joint values."""

    def __init__(self, arm_commander: Any = None, name: str = "print_pose_behaviour") -> None:
        super().__init__(name)
        if arm_commander is None:
            raise ValueError(f"{type(self).__name__} '{name}': arm_commander is required")
        self.arm_commander = arm_commander

    def update(self) -> Status:
        logger.info(f"{self.name}: xyzrpy: {self.arm_commander.pose_in_frame_as_xyzrpy()}")
        logger.info(f"{self.name}: joints: {self.arm_commander.current_joint_positions_as_list()}")
        return Status.SUCCESS


class PrintPosesInFrame(PrintPose):
    """PrintPose, plus the end-effector pose in `reference_frame` (a name or a function), or in
    the frame of every object of the scene when it is None."""

    def __init__(self, arm_commander: Any = None, scene: Any = None, reference_frame: Any = None,
                 name: str = "print_pose_behaviour") -> None:
        super().__init__(arm_commander, name=name)
        if reference_frame is None and scene is None:
            raise ValueError(f"{type(self).__name__} '{name}': give a reference_frame or a scene")
        self.the_scene = scene
        self.reference_frame = reference_frame

    def update(self) -> Status:
        super().update()
        frame = binding.evaluate(self.reference_frame)
        frames = [frame] if frame is not None else list(self.the_scene.objects)
        for name in frames:
            logger.info(f"{self.name}: in {name}: {self.arm_commander.pose_in_frame_as_xyzrpy(reference_frame=name)}")
        return Status.SUCCESS


class _SceneObjectBehaviour(ConditionalCommanderBehaviour):
    published_positional: tuple[str, ...] = ("arm_commander", "object_name", "post_fn")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, object_name: Any,
                 post_fn: Optional[Callable[[], Any]] = None, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        if not (isinstance(object_name, str) and object_name) and not binding.is_function(object_name):
            raise ValueError(f"{type(self).__name__} '{name}': object_name must be a name or a function, "
                             f"got {object_name!r}")
        if post_fn is not None and not binding.is_function(post_fn):
            raise TypeError(f"{type(self).__name__} '{name}': post_fn must be a function, got {post_fn!r}")
        self.object_name = object_name
        self.post_fn = post_fn

    def _object(self) -> str:
        name = binding.evaluate(self.object_name)
        if not isinstance(name, str) or not name:
            raise ValueError(f"object_name: expected an object name, got {name!r}")
        return name

    def _finish(self) -> Status:
        if self.post_fn is not None:
            self.post_fn()
        return Status.SUCCESS

    def describe_parameters(self) -> dict[str, str]:
        return {"object_name": binding.describe(self.object_name)}


class SimAttachObject(_SceneObjectBehaviour):
    """Attach a collision object of the planning scene to the end-effector, then call `post_fn`."""

    def update_when_ready(self) -> Status:
        name = self._object()
        if self.arm_commander.attach_object_to_end_effector(name) is False:
            return self.fail(f"the commander could not attach '{name}' to the end-effector")
        return self._finish()


class SimDetachObject(_SceneObjectBehaviour):
    """Detach an object from the end-effector (and with `to_remove`, remove it from the scene),
    then call `post_fn`."""

    published_positional: tuple[str, ...] = ("arm_commander", "object_name", "post_fn", "to_remove")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, to_remove: bool = False, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.to_remove = bool(to_remove)

    def update_when_ready(self) -> Status:
        name = self._object()
        self.arm_commander.detach_object_from_end_effector(name)
        if self.to_remove:
            self.arm_commander.remove_object(name)
        return self._finish()
