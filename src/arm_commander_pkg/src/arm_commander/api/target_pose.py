"""The target pose of a move as the published arm_commander returned it from its move_* calls.

The published ``move_to_pose``, ``move_to_position``, ``rotate_to_orientation``,
``move_and_rotate`` and ``move_displacement`` returned the target as a PoseStamped (components
left None filled in from the pose at the call), ``move_to_multi_positions`` /
``move_to_multi_poses`` the list of waypoint Poses in the planning frame, the start pose first;
named and joint moves returned None. Our moves return a :class:`~.states.CommandOutcome`, which
carries the same target (``outcome.target``, ``outcome.pose``, ``outcome.header``,
``outcome.position``, ``outcome.orientation``, ``outcome.waypoints``), computed here when the
command is issued, as the published one did.
"""
from __future__ import annotations

import logging
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from arm_commander.api.poses import Header, Pose, PoseStamped, pose_from_matrix
from arm_commander.api.requests import MoveKind, MoveRequest

__all__ = ["target_of"]

_log = logging.getLogger(__name__)

_SINGLE = (MoveKind.POSE, MoveKind.POSITION, MoveKind.ORIENTATION)
_MULTI = (MoveKind.MULTI_POSE, MoveKind.MULTI_POSITION)


def target_of(request: MoveRequest, core: Any, link: str) -> Tuple[Optional[PoseStamped], Optional[List[Pose]]]:
    """(target PoseStamped, waypoint Poses or None) of ``request`` for ``link`` from the robot's
    current state; (None, None) for named and joint moves, and when a frame is unknown (the move
    itself then ends naming it)."""
    if request.kind not in _SINGLE + _MULTI + (MoveKind.DISPLACEMENT,):
        return None, None
    planning = core.planning_frame()
    cache: Dict[Tuple[str, str], np.ndarray] = {}

    def pose(name: str, frame: str) -> np.ndarray:
        if (name, frame) not in cache:
            cache[(name, frame)] = np.asarray(core.frame_pose(name, frame), dtype=float)
        return cache[(name, frame)]

    try:
        if request.kind is MoveKind.DISPLACEMENT:
            T = pose(link, planning).copy()
            axes = pose(request.frame, planning)[:3, :3] if request.frame not in (None, planning) else np.eye(3)
            T[:3, 3] += axes @ np.asarray(request.displacement, dtype=float)
            return PoseStamped(Header(planning, core.robot_time()), pose_from_matrix(T)), None
        if request.kind in _SINGLE:
            spec = request.targets[0]
            frame = spec.frame or request.frame or planning
            T = spec.filled(pose(link, frame))
            return PoseStamped(Header(frame, core.robot_time()), pose_from_matrix(T)), None
        waypoints = [pose_from_matrix(pose(link, planning))]
        for spec in request.targets:
            frame = spec.frame or request.frame or planning
            T = spec.filled(pose(link, frame))
            waypoints.append(pose_from_matrix(T if frame == planning else pose(frame, planning) @ T))
        return PoseStamped(Header(planning, core.robot_time()), waypoints[-1]), waypoints
    except Exception as exc:  # noqa: BLE001 (any core's lookup failure: the move reports it itself)
        _log.debug("target pose of %s not known: %s", request.description, exc)
        return None, None
