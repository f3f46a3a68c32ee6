"""The servo action of the commander node (arm_commander_pkg/Servo): a
:class:`~.servo.ServoSession` (ROS-free) streaming joint velocities to the driver's velocity
controller (``joint_group_vel_controller/command``, std_msgs/Float64MultiArray, the robot's joint
order), with twist updates from the ServoTwist topic (addressed by goal id).

A session first switches the driver's controllers (``controller_manager/switch_controller``,
STRICT: start the velocity controller, stop the trajectory controller) and switches back when
it ends, however it ends (succeeded, cancelled, aborted, failed); each switch waits at most
``switch_timeout`` wall seconds. A driver without a velocity controller (an empty name in the
robot config's ``driver`` section) refuses servo goals.

Same goal rules as the move action: malformed goals are rejected with the reason, a goal while
another motion runs is rejected as busy, every result goes to its own goal handle.
"""
from __future__ import annotations

import dataclasses
import threading
from typing import Dict, Sequence

import actionlib
import rospy
from arm_commander_pkg.msg import ServoAction, ServoFeedback, ServoResult, ServoTwist
from controller_manager_msgs.srv import SwitchController, SwitchControllerRequest
from std_msgs.msg import Float64MultiArray

from arm_commander.api.core import MoveHandle, MovePhase, MoveResult
from arm_commander.api.poses import TargetError
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.moves.execution import wait_until_at_rest
from arm_commander.moves.robot_state import RobotStateMonitor
from arm_commander.moves.servo import ServoIO, ServoSession
from arm_commander.planning.driver_interfaces import DriverInterfaces
from arm_commander.ros.move_convert import request_from_servo_goal, servo_goal_from_request

__all__ = ["ServoActionServer", "request_from_servo_goal", "servo_goal_from_request", "servo_result_msg"]

S, C = GeneralCommanderStates, CommanderErrorCode

def servo_result_msg(result: MoveResult, final_time: float = 0.0) -> ServoResult:
    msg = ServoResult(state=result.state.name, error_code=int(result.error_code), message=result.message,
                      moved=bool(result.moved), final_time=float(final_time))
    if result.final_positions is not None:
        msg.final_joint_positions = [float(v) for v in result.final_positions]
    return msg


class ServoActionServer:
    """The ``servo`` action of the node plus its twist-update topic."""

    def __init__(self, name: str, twist_topic: str, driver: DriverInterfaces, group, buffer, arbiter,
                 robot_state: RobotStateMonitor, switch_timeout: float = 5.0):
        self.group = group
        self.buffer = buffer
        self.arbiter = arbiter
        self.driver = driver
        self.robot_state = robot_state
        self.switch_timeout = switch_timeout
        self._sessions: Dict[str, ServoSession] = {}
        self._lock = threading.Lock()
        self._command_pub = (rospy.Publisher(driver.velocity_command, Float64MultiArray, queue_size=10,
                                             tcp_nodelay=True) if driver.can_servo else None)
        self._twist_sub = rospy.Subscriber(twist_topic, ServoTwist, self._on_twist, queue_size=20)
        self.server = actionlib.ActionServer(name, ServoAction, self._on_goal, self._on_cancel, auto_start=False)
        self.server.start()

    # ------------------------------------------------------------------ ServoIO
    def _stream(self, names: Sequence[str], positions, velocities, t: float, start_time=None) -> None:
        if self._command_pub is None:
            return
        if positions is None:   # brake: zero velocity (the driver's ramp brings the arm to rest)
            velocities = [0.0] * len(names)
        self._command_pub.publish(Float64MultiArray(data=[float(v) for v in velocities]))

    def _switch(self, start: str, stop: str) -> str:
        """One STRICT controller switch, bounded by ``switch_timeout``; why it failed ("" = done)."""
        service = rospy.resolve_name(self.driver.switch_controller)
        try:
            rospy.wait_for_service(service, timeout=self.switch_timeout)
            request = SwitchControllerRequest(start_controllers=[start], stop_controllers=[stop],
                                              strictness=SwitchControllerRequest.STRICT, start_asap=False,
                                              timeout=self.switch_timeout)
            ok = rospy.ServiceProxy(service, SwitchController)(request).ok
        except (rospy.ROSException, rospy.ServiceException) as exc:
            return f"switching the controllers (start {start}, stop {stop}) through {service} failed: {exc}"
        return "" if ok else f"{service} refused to start {start} and stop {stop} (STRICT)"

    def _prepare(self) -> str:
        d = self.driver
        return self._switch(d.velocity_controller, d.trajectory_controller)

    def _release(self) -> str:
        d = self.driver
        return self._switch(d.trajectory_controller, d.velocity_controller)

    def _state_problem(self, q) -> str:
        validity = self.group.state_validity(q)
        return "" if validity.valid else validity.describe()

    def _io(self) -> ServoIO:
        return ServoIO(robot=self.group.robot, joint_states=self.buffer,
                       frame_pose=lambda frame, q: self.group.frame_pose(frame, None, q),
                       state_problem=self._state_problem, stream=self._stream,
                       wait_until_at_rest=lambda timeout: wait_until_at_rest(self.buffer, timeout,
                                                                              stop=rospy.is_shutdown),
                       prepare=self._prepare, release=self._release,
                       robot_stopped=self.robot_state.blocking_reason)

    # ------------------------------------------------------------------ callbacks (never block)
    def _on_goal(self, gh: actionlib.ServerGoalHandle) -> None:
        goal_id = gh.get_goal_id().id
        try:
            request = request_from_servo_goal(gh.get_goal())
            link = request.link or self.group.end_effector_link
            if link not in self.group.robot.link_names:
                raise TargetError(f"servo: unknown link {link!r}")
            if request.frame is not None and not self.group.has_frame(request.frame):
                raise TargetError(f"servo: unknown frame {request.frame!r}")
            if not self.driver.can_servo:
                raise ValueError("servo: the robot config's driver section names no velocity controller")
        except (TargetError, ValueError) as exc:
            code = C.UNKNOWN_NAME if "unknown" in str(exc) else C.INVALID_INPUT
            gh.set_rejected(servo_result_msg(MoveResult(S.ERROR, code, str(exc))), str(exc))
            return
        busy = self.arbiter.acquire(goal_id, request.description)
        if busy is not None:
            gh.set_rejected(servo_result_msg(MoveResult(S.ERROR, C.NOT_READY, busy)), busy)
            return
        if request.link is None:
            request = dataclasses.replace(request, link=link)
        handle = MoveHandle(goal_id, request)
        session = ServoSession(handle, request, self._io())
        with self._lock:
            self._sessions[goal_id] = session
        last_phase = [None]

        def phase_watch() -> None:
            # MoveHandle has no phase callback: forward phase changes as feedback until done.
            while not handle.done():
                phase = handle.phase
                if phase is not last_phase[0] and phase in (MovePhase.EXECUTING, MovePhase.STOPPING):
                    last_phase[0] = phase
                    gh.publish_feedback(ServoFeedback(phase=phase.name))
                handle.wait(0.05)

        handle.add_done_callback(lambda result: self._finish(gh, goal_id, result))
        gh.set_accepted("servoing")
        threading.Thread(target=phase_watch, name=f"servo-feedback-{goal_id[-12:]}", daemon=True).start()
        session.start()

    def _finish(self, gh, goal_id: str, result: MoveResult) -> None:
        with self._lock:
            self._sessions.pop(goal_id, None)
        self.arbiter.release(goal_id)
        latest = self.buffer.latest()
        msg = servo_result_msg(result, 0.0 if latest is None else latest.time)
        text = f"{result.error_code.name}: {result.message}"
        if result.state is S.SUCCEEDED:
            gh.set_succeeded(msg, text)
        elif result.error_code is C.CANCELLED:
            gh.set_canceled(msg, text)
        else:
            gh.set_aborted(msg, text)

    def _on_cancel(self, gh: actionlib.ServerGoalHandle) -> None:
        with self._lock:
            session = self._sessions.get(gh.get_goal_id().id)
        if session is not None:
            session.cancel()

    def _on_twist(self, msg: ServoTwist) -> None:
        with self._lock:
            session = self._sessions.get(msg.goal_id)
        if session is None:
            rospy.logwarn_throttle(5.0, f"commander: twist for {msg.goal_id!r}, which is not a running servo goal")
            return
        try:
            session.update_twist(list(msg.twist))
        except ValueError as exc:
            rospy.logwarn_throttle(5.0, f"commander: servo twist ignored: {exc}")

    def cancel_all(self) -> None:
        with self._lock:
            sessions = list(self._sessions.values())
        for s in sessions:
            s.cancel()
