"""The servo action of the commander node (arm_commander_pkg/Servo): a
:class:`~.servo.ServoSession` (ROS-free) streaming joint velocities to the driver's velocity
controller (``joint_group_vel_controller/command``, std_msgs/Float64MultiArray), with twist
updates from the ServoTwist topic (addressed by goal id).

The command is in the velocity controller's joint order, read at each session's start from the
``<velocity_controller>/joints`` parameter (as ros_control's JointGroupVelocityController
reads it); without that parameter the commander's joint order is assumed (the driver's
controller is then configured elsewhere and must use the robot description's order). Joints
that differ from the commander's refuse the session, naming both lists.

A session first switches the driver's controllers (``controller_manager/switch_controller``,
STRICT: start the velocity controller, stop the trajectory controller) and switches back when
it ends, however it ends (succeeded, cancelled, aborted, failed) with BEST_EFFORT (start the
trajectory controller, stop the velocity controller if it still runs: after a protective stop
or an e-stop the driver's controller stopper already stopped it, and a STRICT switch would
leave no controller running). A start switch that fails on this side (a timeout: the driver may
have switched anyway) is switched back too. Each service call waits at most ``switch_timeout``
wall seconds in all (:mod:`arm_commander.ros.service_call`). A driver without a velocity
controller (an empty name in the robot config's ``driver`` section) refuses servo goals.

Same goal rules as the move action: malformed goals are rejected with the reason, a goal while
another motion runs is rejected as busy, every result goes to its own goal handle.
"""
from __future__ import annotations

import dataclasses
import threading
from typing import Any, Callable, Dict, List, Optional, Sequence

import actionlib
import rospy
from arm_commander_pkg.msg import ServoAction, ServoFeedback, ServoResult, ServoTwist
from std_msgs.msg import Float64MultiArray

from arm_commander.api.core import MoveHandle, MovePhase, MoveResult
from arm_commander.api.poses import TargetError
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.moves.execution import wait_until_at_rest
from arm_commander.moves.robot_state import RobotStateMonitor
from arm_commander.moves.servo import ServoIO, ServoSession
from arm_commander.moves.shared_moves import zoned_io
from arm_commander.planning.driver_interfaces import DriverInterfaces
from arm_commander.ros.action_util import fail_goal, guarded_cancel, guarded_goal, wall_status_heartbeat
from arm_commander.ros.controller_switch import BEST_EFFORT, STRICT, switch_controllers
from arm_commander.ros.move_convert import request_from_servo_goal, servo_goal_from_request
from arm_commander.validation.checks import short_repr, short_text
from arm_commander.validation.ros.goal_owners import OrphanWatchdog, OwnerProbe, goal_owner

__all__ = ["ServoActionServer", "request_from_servo_goal", "servo_goal_from_request", "servo_result_msg",
           "velocity_order"]

S, C = GeneralCommanderStates, CommanderErrorCode


def velocity_order(commander_joints: Sequence[str], controller_joints: Optional[Sequence[str]]
                   ) -> "tuple[Optional[List[int]], str]":
    """For each of the velocity controller's joints, its index in the commander's order
    (None = the same order); (None, why) when the two name different joints."""
    if controller_joints is None or list(controller_joints) == list(commander_joints):
        return None, ""
    if sorted(controller_joints) != sorted(commander_joints) or len(set(controller_joints)) != len(controller_joints):
        return None, (f"the velocity controller's joints {list(controller_joints)} are not the commander's "
                      f"{list(commander_joints)}")
    index = {n: i for i, n in enumerate(commander_joints)}
    return [index[n] for n in controller_joints], ""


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
        # A shared workspace's zone for each session (None: no shared workspace): see moves/shared_moves.py.
        self.zone_factory: Optional[Callable[[], Any]] = None
        self._sessions: Dict[str, ServoSession] = {}
        self._order: Optional[List[int]] = None   # the velocity controller's order (None: the commander's)
        self._lock = threading.Lock()
        self._command_pub = (rospy.Publisher(driver.velocity_command, Float64MultiArray, queue_size=10,
                                             tcp_nodelay=True) if driver.can_servo else None)
        self._twist_sub = rospy.Subscriber(twist_topic, ServoTwist, self._on_twist, queue_size=20)
        self.server = actionlib.ActionServer(name, ServoAction, self._on_goal, self._on_cancel, auto_start=False)
        self.server.start()
        self.owners = OrphanWatchdog(OwnerProbe(self.server.status_pub), self._cancel_orphan,
                                     name="commander: servo")
        wall_status_heartbeat(self.server)

    # ------------------------------------------------------------------ ServoIO
    def _stream(self, names: Sequence[str], positions, velocities, t: float, start_time=None) -> None:
        if self._command_pub is None:
            return
        if positions is None:   # brake: zero velocity (the driver's ramp brings the arm to rest)
            velocities = [0.0] * len(names)
        values = [float(v) for v in velocities]
        order = self._order
        if order is not None:
            values = [values[i] for i in order]
        self._command_pub.publish(Float64MultiArray(data=values))

    def _joint_order(self) -> str:
        """Read ``<velocity_controller>/joints`` (see the module docstring); why servo cannot run."""
        param = rospy.resolve_name(f"{self.driver.velocity_controller}/joints")
        try:
            joints = rospy.get_param(param) if rospy.has_param(param) else None
        except (KeyError, rospy.ROSException, OSError) as exc:
            return f"servo: cannot read {param}: {exc}"
        if joints is not None and not (isinstance(joints, list) and all(isinstance(j, str) for j in joints)):
            return f"servo: {param} is not a list of joint names: {joints!r}"
        order, why = velocity_order(self.group.robot.joint_names, joints)
        self._order = order
        return f"servo: {why} ({param})" if why else ""

    def _prepare(self) -> str:
        d = self.driver
        why = self._joint_order()
        if why:
            return why
        why = switch_controllers(d, d.velocity_controller, d.trajectory_controller, STRICT, self.switch_timeout)
        if why:
            # The switch may have happened anyway (a timeout on this side): switch back, best effort.
            back = self._release()
            return why + (f"; switching back failed too: {back}" if back else "")
        return ""

    def _release(self) -> str:
        d = self.driver
        return switch_controllers(d, d.trajectory_controller, d.velocity_controller, BEST_EFFORT, self.switch_timeout)

    def _state_problem(self, q) -> str:
        validity = self.group.state_validity(q)
        return "" if validity.valid else validity.describe()

    def _io(self) -> ServoIO:
        io = ServoIO(robot=self.group.robot, joint_states=self.buffer,
                     frame_pose=lambda frame, q: self.group.frame_pose(frame, None, q),
                     state_problem=self._state_problem, stream=self._stream,
                     wait_until_at_rest=lambda timeout: wait_until_at_rest(self.buffer, timeout,
                                                                            stop=rospy.is_shutdown),
                     prepare=self._prepare, release=self._release,
                     robot_stopped=self.robot_state.blocking_reason)
        return zoned_io(io, None if self.zone_factory is None else self.zone_factory())

    def _error_result(self, reason: str) -> ServoResult:
        """The result of a goal whose callback or session failed (guarded_goal)."""
        return servo_result_msg(MoveResult(S.ERROR, C.INTERNAL, reason))

    # ------------------------------------------------------------------ callbacks (never block)
    @guarded_goal("commander: servo", result_attr="_error_result")
    def _on_goal(self, gh: actionlib.ServerGoalHandle) -> None:
        goal_id = gh.get_goal_id().id
        try:
            request = request_from_servo_goal(gh.get_goal())
            link = request.link or self.group.end_effector_link
            if link not in self.group.robot.link_names:
                raise TargetError(f"servo: unknown link {short_repr(link)}")
            if request.frame is not None and not self.group.has_frame(request.frame):
                raise TargetError(f"servo: unknown frame {short_repr(request.frame)}")
            if not self.driver.can_servo:
                raise ValueError("servo: the robot config's driver section names no velocity controller")
        except (TargetError, ValueError) as exc:
            code = C.UNKNOWN_NAME if "unknown" in str(exc) else C.INVALID_INPUT
            message = short_text(exc)
            gh.set_rejected(servo_result_msg(MoveResult(S.ABORTED, code, message)), message)
            return
        busy = self.arbiter.acquire(goal_id, request.description)
        if busy is not None:
            gh.set_rejected(servo_result_msg(MoveResult(S.ERROR, C.NOT_READY, busy)), busy)
            return
        try:
            self._start(gh, goal_id, request, link)
        except BaseException:
            with self._lock:
                self._sessions.pop(goal_id, None)
            self.arbiter.release(goal_id)  # never left taken by a session that did not start
            raise

    def _start(self, gh: actionlib.ServerGoalHandle, goal_id: str, request, link: str) -> None:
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
        self.owners.track(goal_id, goal_owner(gh))
        threading.Thread(target=phase_watch, name=f"servo-feedback-{goal_id[-12:]}", daemon=True).start()
        session.start()

    def _finish(self, gh, goal_id: str, result: MoveResult) -> None:
        self.owners.forget(goal_id)
        with self._lock:
            self._sessions.pop(goal_id, None)
        self.arbiter.release(goal_id)
        try:
            self._send(gh, result)
        except Exception as exc:  # noqa: BLE001 - the goal ends with the reason, never stays ACTIVE
            fail_goal(gh, "commander: servo", exc, self._error_result, "result")

    def _send(self, gh, result: MoveResult) -> None:
        latest = self.buffer.latest()
        msg = servo_result_msg(result, 0.0 if latest is None else latest.time)
        text = f"{result.error_code.name}: {result.message}"
        if result.state is S.SUCCEEDED:
            gh.set_succeeded(msg, text)
        elif result.error_code is C.CANCELLED:
            gh.set_canceled(msg, text)
        else:
            gh.set_aborted(msg, text)

    @guarded_cancel("commander: servo")
    def _on_cancel(self, gh: actionlib.ServerGoalHandle) -> None:
        with self._lock:
            session = self._sessions.get(gh.get_goal_id().id)
        if session is not None:
            session.cancel()

    def _cancel_orphan(self, goal_id: str, _reason: str) -> None:
        """The goal's client is gone (OrphanWatchdog): stop servoing, as for a cancel."""
        with self._lock:
            session = self._sessions.get(goal_id)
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
