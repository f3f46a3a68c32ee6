"""Track goals, feedback and results <-> :mod:`arm_commander.api.tracking`, shared by the commander
node's track action and the ROS core's client (the one place the Track.action fields are mapped).

:func:`request_from_track_goal` is the validation of goals from any client: every error is a
TargetError naming the field and the value.
"""
from __future__ import annotations

from typing import Optional

from arm_commander_pkg.msg import TrackFeedback as TrackFeedbackMsg
from arm_commander_pkg.msg import TrackGoal, TrackResult
from geometry_msgs.msg import PoseStamped

from arm_commander.api.handles import MoveResult
from arm_commander.api.poses import TargetError
from arm_commander.api.tracking import TrackFeedback, TrackRequest
from arm_commander.planning.errors import InvalidInputError
from arm_commander.ros.convert import matrix_from_pose, pose_from_matrix

__all__ = ["TRACK_DEFAULTS", "request_from_track_goal", "track_goal_from_request", "track_feedback_msg",
           "feedback_from_msg", "track_result_msg"]

#: Defaults of the Track goal's optional numbers (0 in the goal = this value; timeout 0 = none).
TRACK_DEFAULTS = {"position_tolerance": 0.005, "orientation_tolerance": 0.03, "settle_time": 0.2,
                  "stale_after": 0.5, "gain": 4.0, "max_linear_speed": 0.6, "max_angular_speed": 1.5,
                  "lookahead": 0.5, "singularity_threshold": 0.02, "collision_lookahead": 0.15}


def request_from_track_goal(goal) -> TrackRequest:
    """The validated TrackRequest of a Track goal (TargetError naming the bad field)."""
    settings = {k: (float(getattr(goal, k)) or v) for k, v in TRACK_DEFAULTS.items()}
    try:
        T = matrix_from_pose(goal.pose.pose, "track goal pose")
    except InvalidInputError as exc:
        raise TargetError(str(exc)) from None
    timeout = float(goal.timeout)
    return TrackRequest.of(T, goal.pose.header.frame_id or None, link=goal.link or None,
                           timeout=timeout if timeout != 0.0 else None,
                           description=goal.description or f"track({goal.pose.header.frame_id})", **settings)


def track_goal_from_request(request: TrackRequest) -> TrackGoal:
    """The Track goal carrying every field of ``request``."""
    pose = PoseStamped(pose=pose_from_matrix(request.pose))
    pose.header.frame_id = request.reference_frame
    goal = TrackGoal(pose=pose, link=request.link or "", description=request.description,
                     timeout=0.0 if request.timeout is None else float(request.timeout))
    for key in TRACK_DEFAULTS:
        setattr(goal, key, float(getattr(request, key)))
    return goal


def track_feedback_msg(feedback: TrackFeedback, phase: str) -> TrackFeedbackMsg:
    return TrackFeedbackMsg(phase=phase, converged=feedback.converged, ever_converged=feedback.ever_converged,
                            position_error=feedback.position_error, orientation_error=feedback.orientation_error,
                            target_speed=feedback.target_speed, time=feedback.time,
                            target_updates=feedback.target_updates)


def feedback_from_msg(msg) -> Optional[TrackFeedback]:
    """The TrackFeedback of a Track feedback message (None for other feedback)."""
    if not hasattr(msg, "ever_converged"):
        return None
    return TrackFeedback(bool(msg.converged), bool(msg.ever_converged), float(msg.position_error),
                         float(msg.orientation_error), float(msg.target_speed), float(msg.time),
                         int(msg.target_updates))


def track_result_msg(result: MoveResult, converged: bool, final_time: float = 0.0) -> TrackResult:
    msg = TrackResult(state=result.state.name, error_code=int(result.error_code), message=result.message,
                      moved=bool(result.moved), converged=bool(converged), final_time=float(final_time))
    if result.final_positions is not None:
        msg.final_joint_positions = [float(v) for v in result.final_positions]
    return msg
