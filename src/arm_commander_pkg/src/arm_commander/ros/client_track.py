"""Moving targets in the ROS core: custom frames with a velocity (the node's frame services) and
tracking moves as goals of the commander node's ``track`` action, one TrackHandle per goal.

:class:`TrackClient` sends the goal through the ROS core's :class:`~.client_motion.MotionClient`
(so the result comes from that goal handle only, the handle ends once this process's joint state
is as new as the node's final one, and a lost node ends it), turns the node's feedback into the
handle's :class:`~arm_commander.api.tracking.TrackFeedback` and publishes new relative targets
on the node's TrackTarget topic. :class:`TrackingCore` is the RosCore's part of it.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict

import actionlib
import rospy
from arm_commander_pkg.msg import CustomFrame, TrackAction, TrackTarget
from arm_commander_pkg.srv import AddCustomFrame, UpdateCustomFrame
from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import PoseStamped as PoseStampedMsg

from arm_commander.api.handles import MovePhase
from arm_commander.api.poses import TargetError
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.api.tracking import TrackHandle, TrackRequest
from arm_commander.geometry.poses import check_transform
from arm_commander.moves.frame_motion import check_stamp, check_velocity
from arm_commander.planning.errors import InvalidInputError
from arm_commander.ros.action_util import action_server_connected, wait_for_action_server
from arm_commander.ros.client_motion import MotionClient, _Goal
from arm_commander.ros.convert import pose_from_matrix
from arm_commander.ros.track_convert import track_goal_from_request

__all__ = ["TrackClient", "TrackingCore"]

S, C = GeneralCommanderStates, CommanderErrorCode


class TrackClient:
    """The track action client of a RosCore (see the module docstring)."""

    def __init__(self, names: Dict[str, str], motion: MotionClient, connect_timeout: float = 5.0) -> None:
        self.motion = motion
        self.ns = motion.ns
        self._client = actionlib.ActionClient(names["track"], TrackAction)
        self._target_pub = rospy.Publisher(names["track_target"], TrackTarget, queue_size=10)
        wait_for_action_server(self._client, connect_timeout)

    def start(self, rid: str, request: Any) -> TrackHandle:
        """A handle for ``request`` sent as a Track goal; a bad request or a missing node ends it
        at once (nothing is sent)."""
        goal_state = _Goal()
        handle = TrackHandle(rid, request, cancel_fn=goal_state.cancel,
                             target_fn=lambda T: self._target(rid, goal_state, T))
        try:
            if not isinstance(request, TrackRequest):
                raise TargetError(f"track: expected a TrackRequest, got {type(request).__name__}")
            goal = track_goal_from_request(request.validated())
        except (TargetError, ValueError) as exc:
            handle._finish(self.motion._result(S.ABORTED, C.INVALID_INPUT, str(exc)))
            return handle
        if not action_server_connected(self._client) and not wait_for_action_server(self._client, 5.0):
            handle._finish(self.motion._result(S.ERROR, C.NOT_READY,
                                               f"the commander node's track action at {self.ns} is not available"))
            return handle
        handle._set_phase(MovePhase.EXECUTING)
        self.motion._send(rid, handle, goal_state, self._client, goal)
        return handle

    def _target(self, rid: str, goal_state: _Goal, T) -> None:
        with goal_state.lock:
            gh = goal_state.gh
        if gh is None:
            raise ValueError(f"track {rid}: not started")
        self._target_pub.publish(TrackTarget(goal_id=gh.comm_state_machine.action_goal.goal_id.id,
                                             pose=pose_from_matrix(T)))

    def shutdown(self) -> None:
        self._target_pub.unregister()


class TrackingCore:
    """The RosCore's custom frames (with velocities) and tracking moves (a mixin over its
    ``_changing_call``, ``motion`` and ``tracking``)."""

    tracking: TrackClient

    def add_custom_frame(self, name, pose, parent_frame=None, velocity=None, stamp=None) -> None:
        T = check_transform(pose, f"custom frame {name!r} pose", error=InvalidInputError)
        msg = CustomFrame(name=_name(name), pose=PoseStampedMsg(pose=pose_from_matrix(T)))
        msg.pose.header.frame_id = parent_frame or ""
        self._changing_call("add_frame", AddCustomFrame, "add custom frame", frame=msg,  # type: ignore[attr-defined]
                            **_motion(name, velocity, stamp))

    def update_custom_frame(self, name, pose=None, parent_frame=None, velocity=None, stamp=None) -> None:
        T = None if pose is None else check_transform(pose, f"custom frame {name!r} pose", error=InvalidInputError)
        self._changing_call("update_frame", UpdateCustomFrame, "update custom frame",  # type: ignore[attr-defined]
                            name=_name(name), set_pose=T is not None,
                            pose=pose_from_matrix(T) if T is not None else PoseMsg(),
                            parent_frame=parent_frame or "", **_motion(name, velocity, stamp))

    def track(self, request: TrackRequest) -> TrackHandle:
        rid = f"{self.core_id}-track{next(self._moves)}"  # type: ignore[attr-defined]
        if isinstance(request, TrackRequest) and request.link is None and \
                self._ee != self._node_ee:  # type: ignore[attr-defined]
            request = dataclasses.replace(request, link=self._ee)  # type: ignore[attr-defined]
        return self.tracking.start(rid, request)


def _name(name) -> str:
    return name if isinstance(name, str) else repr(name)


def _motion(name, velocity, stamp) -> dict:
    v = check_velocity(velocity, f"custom frame {_name(name)!r} velocity")
    t = check_stamp(stamp, f"custom frame {_name(name)!r} stamp")
    return {"velocity": [] if v is None else [float(x) for x in v], "stamp": 0.0 if t is None else t}
