"""The track action of the commander node (arm_commander_pkg/Track): a
:class:`~arm_commander.moves.track.TrackSession` (ROS-free) over the node's move group, streaming
through the servo action's driver side (the same velocity controller, controller switch and joint
order: :class:`~.servo_action.ServoActionServer`), with new relative targets from the TrackTarget
topic (addressed by goal id) and feedback (converged, errors) at ``feedback_rate`` [Hz, wall].

Same goal rules as the servo action: a malformed goal is rejected with the reason, a goal while
another motion runs is rejected as busy, every result goes to its own goal handle, a goal whose
client node is gone is stopped. A cancel stops the tracking: the goal ends SUCCEEDED when it had
converged (the caller's normal stop), else CANCELLED.
"""
from __future__ import annotations

import threading
from typing import Dict

import actionlib
import rospy
from arm_commander_pkg.msg import TrackAction, TrackTarget

from arm_commander.api.handles import MovePhase, MoveResult
from arm_commander.api.poses import TargetError
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.moves.track import TrackSession, start_tracking
from arm_commander.ros.action_util import fail_goal, guarded_cancel, guarded_goal, wall_status_heartbeat
from arm_commander.ros.convert import matrix_from_pose
from arm_commander.ros.track_convert import request_from_track_goal, track_feedback_msg, track_result_msg
from arm_commander.validation.checks import short_text
from arm_commander.validation.ros.goal_owners import OrphanWatchdog, OwnerProbe, goal_owner

__all__ = ["TrackActionServer"]

S, C = GeneralCommanderStates, CommanderErrorCode


class TrackActionServer:
    """The ``track`` action of the node plus its target-update topic."""

    def __init__(self, name: str, target_topic: str, servo, group, buffer, arbiter, feedback_rate: float = 20.0):
        self.servo = servo          # ServoActionServer: its ServoIO drives the robot
        self.group = group
        self.buffer = buffer
        self.arbiter = arbiter
        self.feedback_period = 1.0 / feedback_rate
        self._sessions: Dict[str, TrackSession] = {}
        self._lock = threading.Lock()
        self._target_sub = rospy.Subscriber(target_topic, TrackTarget, self._on_target, queue_size=20)
        self.server = actionlib.ActionServer(name, TrackAction, self._on_goal, self._on_cancel, auto_start=False)
        self.server.start()
        self.owners = OrphanWatchdog(OwnerProbe(self.server.status_pub), self._cancel, name="commander: track")
        wall_status_heartbeat(self.server)

    def _error_result(self, reason: str):
        return track_result_msg(MoveResult(S.ERROR, C.INTERNAL, reason), False)

    # ------------------------------------------------------------------ callbacks (never block)
    @guarded_goal("commander: track", result_attr="_error_result")
    def _on_goal(self, gh: actionlib.ServerGoalHandle) -> None:
        goal_id = gh.get_goal_id().id
        try:
            request = request_from_track_goal(gh.get_goal())
            if not self.servo.driver.can_servo:
                raise ValueError("track: the robot config's driver section names no velocity controller")
        except (TargetError, ValueError) as exc:
            message = short_text(exc)
            gh.set_rejected(track_result_msg(MoveResult(S.ABORTED, C.INVALID_INPUT, message), False), message)
            return
        busy = self.arbiter.acquire(goal_id, request.description)
        if busy is not None:
            gh.set_rejected(track_result_msg(MoveResult(S.ERROR, C.NOT_READY, busy), False), busy)
            return
        try:
            gh.set_accepted("tracking")
            self.owners.track(goal_id, goal_owner(gh))
            handle = start_tracking(goal_id, request, self.group, self.servo._io(),
                                    on_session=lambda session: self._register(goal_id, session))
            handle.add_done_callback(lambda result: self._finish(gh, goal_id, handle, result))
            threading.Thread(target=self._feedback_loop, args=(gh, handle), name=f"track-feedback-{goal_id[-12:]}",
                             daemon=True).start()
        except BaseException:
            with self._lock:
                self._sessions.pop(goal_id, None)
            self.arbiter.release(goal_id)  # never left taken by a session that did not start
            raise

    def _register(self, goal_id: str, session: TrackSession) -> None:
        with self._lock:
            self._sessions[goal_id] = session

    def _feedback_loop(self, gh, handle) -> None:
        """Feedback while the goal runs (the phase, converged and the errors)."""
        while not handle.done() and not rospy.is_shutdown():
            phase = "STOPPING" if handle.phase is MovePhase.STOPPING else "EXECUTING"
            try:
                gh.publish_feedback(track_feedback_msg(handle.feedback(), phase))
            except Exception as exc:  # noqa: BLE001 - a feedback failure must not end the goal
                rospy.logwarn_throttle(5.0, f"commander: track feedback failed: {exc}")
            handle.wait(self.feedback_period)

    def _finish(self, gh, goal_id: str, handle, result: MoveResult) -> None:
        self.owners.forget(goal_id)
        with self._lock:
            self._sessions.pop(goal_id, None)
        self.arbiter.release(goal_id)
        try:
            latest = self.buffer.latest()
            msg = track_result_msg(result, handle.feedback().ever_converged, 0.0 if latest is None else latest.time)
            text = f"{result.error_code.name}: {result.message}"
            if result.state is S.SUCCEEDED:
                gh.set_succeeded(msg, text)
            elif result.error_code is C.CANCELLED:
                gh.set_canceled(msg, text)
            else:
                gh.set_aborted(msg, text)
        except Exception as exc:  # noqa: BLE001 - the goal ends with the reason, never stays ACTIVE
            fail_goal(gh, "commander: track", exc, self._error_result, "result")

    @guarded_cancel("commander: track")
    def _on_cancel(self, gh: actionlib.ServerGoalHandle) -> None:
        self._cancel(gh.get_goal_id().id, "cancelled")

    def _cancel(self, goal_id: str, _reason: str = "") -> None:
        with self._lock:
            session = self._sessions.get(goal_id)
        if session is not None:
            session.cancel()

    def _on_target(self, msg: TrackTarget) -> None:
        with self._lock:
            session = self._sessions.get(msg.goal_id)
        if session is None:
            rospy.logwarn_throttle(5.0, f"commander: track target for {msg.goal_id!r}, not a running track goal")
            return
        try:
            session.update_target(matrix_from_pose(msg.pose, "track target pose"))
        except ValueError as exc:
            rospy.logwarn_throttle(5.0, f"commander: track target ignored: {exc}")

    def cancel_all(self) -> None:
        with self._lock:
            sessions = list(self._sessions.values())
        for s in sessions:
            s.cancel()
