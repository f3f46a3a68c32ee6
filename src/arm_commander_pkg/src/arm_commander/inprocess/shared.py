"""An in-process core joining a shared workspace (the keywords ``shared_workspace``, ``arm_name``
of :class:`~.core.InProcessCore`): register the arm's sphere model (unless the caller already
registered one, e.g. a robot placed by hand), feed its joint states, and gate its moves."""
from __future__ import annotations

from typing import Any, Optional

from arm_commander.moves.shared_moves import StateFeed, WorkspaceGate
from arm_commander.planning.arm_spheres import SphereModel

__all__ = ["join_workspace", "servo_refusal"]


def join_workspace(core: Any, workspace: Any, arm_name: Optional[str], wait_timeout: float) -> WorkspaceGate:
    """The core's :class:`WorkspaceGate` (its arm registered, its joint states fed) in ``workspace``
    (a SharedWorkspace or its ROS client) as ``arm_name`` (default: the robot config's
    ``robot_name``); a blocked move waits ``wait_timeout`` robot seconds, then fails naming the arm."""
    arm = arm_name if arm_name is not None else core.robot_config.robot_name
    gate = WorkspaceGate(workspace, arm, wait_timeout)
    robot = core.move_group.robot
    if arm not in workspace.arms():
        workspace.register(arm, SphereModel.from_robot(robot))
    core.joint_states.add_listener(StateFeed(workspace, arm, robot.joint_names))
    return gate


def servo_refusal(context: Any) -> str:
    """Why a servo / tracking session may not start on a move context ("" when it may: no shared
    workspace). Velocity streaming has no plan to reserve, so it is refused when the workspace is shared."""
    gate = getattr(context, "workspace", None)
    return "" if gate is None else gate.servo_refusal()
