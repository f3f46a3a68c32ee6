"""Names of the commander node's interfaces, shared by the node and its clients (the ROS core).

Keys are fixed; values are relative to the node's private namespace (``~``) in the node and to
the commander namespace (e.g. ``/commander`` or ``/arm1/commander``) in clients. The node reads
overrides from its ``~names`` parameter; a client given other names passes the same mapping.
"""
from __future__ import annotations

from typing import Dict, Mapping, Optional

from arm_commander.validation.checks import check_name

#: key -> name relative to the commander's namespace.
DEFAULT_NAMES: Dict[str, str] = {
    "move": "move", "servo": "servo", "servo_twist": "servo/twist", "track": "track", "track_target": "track/target",
    "add_object": "scene/add_object", "move_object": "scene/move_object",
    "remove_object": "scene/remove_object", "clear_objects": "scene/clear",
    "list_objects": "scene/list_objects", "get_object": "scene/get_object",
    "attach_object": "scene/attach_object", "detach_object": "scene/detach_object",
    "set_workspace_walls": "scene/set_workspace_walls", "clear_workspace_walls": "scene/clear_workspace_walls",
    "add_frame": "frames/add", "update_frame": "frames/update", "remove_frame": "frames/remove",
    "list_frames": "frames/list", "get_frame_pose": "frames/get_pose", "frame_registry": "frames/registry",
    "set_cell_frame": "frames/set_cell_frame",
    "list_named_poses": "named_poses/list", "add_named_pose": "named_poses/add",
    "remove_named_pose": "named_poses/remove", "save_named_poses": "named_poses/save",
    "load_named_poses": "named_poses/load",
    "compute_fk": "kinematics/compute_fk", "compute_ik": "kinematics/compute_ik",
    "check_state_validity": "kinematics/check_state_validity", "get_robot_info": "get_robot_info",
    "scene_markers": "scene_markers", "display_planned_path": "display_planned_path",
    "planned_path_marker": "planned_path_marker", "reset_robot": "reset_robot", "status": "status",
    "list_end_effector_commands": "end_effector/list", "set_end_effector": "end_effector/set",
    "get_end_effector_state": "end_effector/get_state",
}


def merged(overrides: Optional[Mapping[str, str]], source: str) -> Dict[str, str]:
    """DEFAULT_NAMES with ``overrides``; ValueError naming an unknown key."""
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(DEFAULT_NAMES))
    if unknown:
        raise ValueError(f"{source}: unknown interface name key(s) {unknown} (known: {sorted(DEFAULT_NAMES)})")
    # An empty name would only fail later, inside rospy, without saying which key it was.
    return {**DEFAULT_NAMES, **{k: check_name(str(v), f"{source}: names.{k}") for k, v in overrides.items()}}


def under(namespace: str, names: Mapping[str, str]) -> Dict[str, str]:
    """The names under ``namespace`` (absolute names stay as they are)."""
    ns = namespace.rstrip("/")
    return {k: v if v.startswith("/") else f"{ns}/{v}" for k, v in names.items()}
