"""An in-process core joining a shared workspace (the keywords ``shared_workspace``, ``arm_name``
of :class:`~.core.InProcessCore`): register the arm's sphere model (unless the caller already
registered one, e.g. a robot placed by hand), feed its joint states, gate its moves, and give its
servo and tracking sessions a zone."""
from __future__ import annotations

from typing import Any, Optional

from arm_commander.moves.shared_moves import StateFeed, StreamZone, WorkspaceGate
from arm_commander.planning.arm_spheres import SphereModel

__all__ = ["join_workspace", "stream_zone"]


def join_workspace(core: Any, workspace: Any, arm_name: Optional[str], wait_timeout: float) -> WorkspaceGate:
    """The core's :class:`WorkspaceGate` (its arm registered, its joint states fed) in ``workspace``
    (a SharedWorkspace or its ROS client) as ``arm_name`` (default: the robot config's
    ``robot_name``); a blocked move waits ``wait_timeout`` robot seconds, then fails naming the arm."""
    arm = arm_name if arm_name is not None else core.robot_config.robot_name
    robot = core.move_group.robot
    model = SphereModel.from_robot(robot)
    gate = WorkspaceGate(workspace, arm, wait_timeout, sphere_model=model)
    if arm not in workspace.arms():
        workspace.register(arm, model)
    core.joint_states.add_listener(StateFeed(workspace, arm, robot.joint_names))
    return gate


def stream_zone(context: Any) -> Optional[StreamZone]:
    """A zone for a servo / tracking session on a move context (None without a shared workspace):
    velocity streaming has no plan to reserve, so it reserves a zone moving with the arm."""
    gate = getattr(context, "workspace", None)
    return None if gate is None else gate.stream_zone()
