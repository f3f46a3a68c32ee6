"""The commander node's TrajectoryExecutor: the driver's control_msgs/FollowJointTrajectory
action (the UR driver's ``scaled_pos_joint_traj_controller/follow_joint_trajectory`` by default;
see :mod:`arm_commander.moves.execution` for the protocol).

With a :class:`~arm_commander.moves.robot_state.RobotStateMonitor` (the driver's robot mode,
safety mode, program state and speed scaling), a trajectory is not sent while the robot is
stopped (ROBOT_STOPPED, the reason named: "protective stop (safety mode PROTECTIVE_STOP)") nor
while an expected state topic has sent nothing (waited at most ``state_timeout`` wall seconds,
then ROBOT_STOPPED "no robot state on <topic>": the commander does not move blind), a
stop during the motion ends it ABORTED with that reason, and both progress and the time budget
run in trajectory time: the ROS time elapsed times the speed scaling (slider 0.5: twice the
time, the feedback says so).

:meth:`FollowJointTrajectoryExecutor.execute` blocks the calling thread (a goal thread of the
move action, never a ROS callback) until the driver's goal ends, is cancelled, or times out.
Results are matched by the driver goal's handle (actionlib goal id), so the result of another
client's trajectory goal can never be mistaken for ours.

Driver death: during a goal the executor watches the driver in WALL time (with sim time the
ROS clock stops when the driver dies): the action server disconnected (a killed driver's
connections close at once) or no joint state for ``driver_timeout`` wall seconds (a hung one)
ends the goal at once as DRIVER_LOST ("the driver /sim_driver is gone: ..."), without waiting
for a stop confirmation that cannot come; :meth:`FollowJointTrajectoryExecutor.driver_problem`
says the same between goals (the node's ERROR state and NOT_READY refusals).

Time: the deadline of a goal is in ROS time (sim time under /use_sim_time: a slow or fast
simulation stretches it accordingly), guarded by a wall-clock watchdog that gives up when the
ROS clock stops advancing.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Optional

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal, JointTolerance

from arm_commander.moves.backends import CancelToken
from arm_commander.moves.execution import ExecutionResult, ExecutionStatus, ProgressFn
from arm_commander.moves.outcomes import driver_error_text
from arm_commander.moves.robot_state import MIN_SCALING, RobotStateMonitor
from arm_commander.planning.time_parameterization import Trajectory
from arm_commander.ros.action_util import action_server_connected, wait_for_action_server
from arm_commander.ros.convert import trajectory_to_msg

__all__ = ["FollowJointTrajectoryExecutor", "ExecutionStatus", "ExecutionResult"]


class FollowJointTrajectoryExecutor:
    """Client of the driver's trajectory action (``action_name`` resolved in the node's namespace).

    Args:
        goal_time_tolerance: goal_time_tolerance of every goal [s] (0 = the driver's default).
        deadline_margin: ROS seconds after the trajectory's end before the goal counts as hung.
        clock_stall_timeout: wall seconds without the ROS clock advancing before giving up.
        cancel_timeout: wall seconds to wait for the driver's confirmation after a cancel.
        robot_state: the driver's robot state (None: moves are never held back by it).
        stop_report_timeout: wall seconds to wait, after the driver aborted a goal on its own,
            for the robot state that says why (a protective stop arrives on another topic).
        joint_state_age: wall seconds since the latest joint state (None before any), e.g.
            ``JointStateMonitor.age_wall``; None: joint-state silence is not watched.
        joint_state_topic: its topic, for messages.
        driver_timeout: wall seconds of joint-state silence that mean the driver is gone.
    """

    def __init__(self, action_name: str, *, goal_time_tolerance: float = 0.0,
                 deadline_margin: float = 5.0, clock_stall_timeout: float = 5.0,
                 cancel_timeout: float = 5.0, robot_state: Optional[RobotStateMonitor] = None,
                 stop_report_timeout: float = 1.0, state_timeout: float = 2.0,
                 joint_state_age: Optional[Callable[[], Optional[float]]] = None,
                 joint_state_topic: str = "joint_states", driver_timeout: float = 3.0):
        self.action_name = rospy.resolve_name(action_name)
        self.state_timeout = state_timeout
        self.robot_state = robot_state if robot_state is not None else RobotStateMonitor()
        self.stop_report_timeout = stop_report_timeout
        self._client = actionlib.ActionClient(action_name, FollowJointTrajectoryAction)
        self._goal_time_tolerance = goal_time_tolerance
        self._deadline_margin = deadline_margin
        self._clock_stall_timeout = clock_stall_timeout
        self.cancel_timeout = cancel_timeout
        self._joint_state_age = joint_state_age
        self._joint_state_topic = joint_state_topic
        self.driver_timeout = driver_timeout
        self._driver_node = ""  # the action server's node, once seen

    def driver_node(self) -> str:
        """The node serving the trajectory action (from its status messages; "" before any)."""
        status = self._client.last_status_msg
        if status is not None:
            self._driver_node = status._connection_header.get("callerid", "") or self._driver_node
        return self._driver_node or "(unknown node)"

    def driver_problem(self) -> str:
        """Why the driver counts as gone now ("" when it is there): its action server not
        connected, or no joint state for ``driver_timeout`` wall seconds (never blocks)."""
        if not self.server_connected():
            return (f"the driver {self.driver_node()} is gone: its trajectory action {self.action_name} "
                    "is not connected")
        age = self._joint_state_age() if self._joint_state_age is not None else None
        if age is not None and age > self.driver_timeout:
            return (f"the driver {self.driver_node()} is gone: no joint state on {self._joint_state_topic} "
                    f"for {age:.2f} s (limit {self.driver_timeout:g} s of wall time)")
        return ""

    @property
    def name(self) -> str:
        return self.action_name

    def wait_for_server(self, timeout: float) -> bool:
        """True when the driver's action server is connected (waits at most ``timeout`` s)."""
        return wait_for_action_server(self._client, timeout)

    def server_connected(self) -> bool:
        return action_server_connected(self._client)

    def available(self) -> bool:
        return self.server_connected()

    def execute(self, trajectory: Trajectory, cancel: CancelToken, *, goal_joint_tolerance: float = 0.0,
                on_progress: Optional[ProgressFn] = None,
                on_started: Optional[Callable[[], None]] = None) -> ExecutionResult:
        """Send ``trajectory`` and wait for its end (see the protocol). ``on_progress`` gets the
        fraction of the trajectory's duration elapsed (trajectory time: the driver's feedback,
        else ROS time x speed scaling) and the speed scaling; ``on_started`` runs (in actionlib's
        thread) when the driver reports the goal ACTIVE."""
        # A driver whose action is connecting (the commander's first move right after both started,
        # a driver respawning) gets the state timeout to connect before the move fails.
        if not self.server_connected() and not self.wait_for_server(self.state_timeout):
            return ExecutionResult(ExecutionStatus.UNAVAILABLE,
                                   f"the driver's trajectory action {self.action_name} is not available "
                                   f"(not connected within {self.state_timeout:g} s)")
        self.robot_state.wait_until_reported(self.state_timeout)
        stopped = self.robot_state.blocking_reason()
        if stopped:
            return ExecutionResult(ExecutionStatus.ROBOT_STOPPED, f"{stopped}; the trajectory was not sent")
        msg = trajectory_to_msg(trajectory)
        run = _Run(msg.points[-1].time_from_start.to_sec() if msg.points else 0.0, rospy.get_time(),
                   self.robot_state, on_progress, on_started)
        tolerance = ([JointTolerance(name=n, position=goal_joint_tolerance) for n in msg.joint_names]
                     if goal_joint_tolerance > 0 else [])
        goal = FollowJointTrajectoryGoal(trajectory=msg, goal_tolerance=tolerance)
        goal.goal_time_tolerance = rospy.Duration.from_sec(self._goal_time_tolerance)
        handle = self._client.send_goal(goal, transition_cb=run.on_transition, feedback_cb=run.on_feedback)
        # Cancel the driver goal from the cancelling thread at once (publishing is cheap); the
        # wait below then waits for the driver's confirmation.
        remove_cancel_hook = cancel.on_set(handle.cancel)
        try:
            why = self._wait(run, cancel)
            if run.driver_lost:
                handle.cancel()  # in case it is only hung: it must not resume the motion later
                return ExecutionResult(ExecutionStatus.DRIVER_LOST, why, 0, rospy.get_time() - run.start_ros)
            if not run.done.is_set():
                handle.cancel()
                if not run.done.wait(self.cancel_timeout):
                    return ExecutionResult(ExecutionStatus.TIMEOUT if not run.stop_reason else ExecutionStatus.ABORTED,
                                           f"{why or 'cancelled'}; the driver did not confirm the stop within "
                                           f"{self.cancel_timeout:g} s", 0, rospy.get_time() - run.start_ros)
            return self._result(handle, cancel, why, run)
        finally:
            remove_cancel_hook()

    def _wait(self, run: "_Run", cancel: CancelToken) -> str:
        """Wait until the result arrives or ``cancel`` is set; why it stopped waiting otherwise
        (a robot stop, the deadline in trajectory time, a stopped ROS clock, shutdown)."""
        last_ros, last_change_wall = rospy.get_time(), time.monotonic()
        budget = run.duration + self._deadline_margin
        while not run.done.wait(0.02):
            if cancel.is_set():
                return ""
            lost = self.driver_problem()
            if lost:
                run.driver_lost = True
                return lost
            now_ros = rospy.get_time()
            run.advance(now_ros)
            stopped = self.robot_state.blocking_reason()
            if stopped:
                run.stop_reason = stopped
                return stopped
            if now_ros != last_ros:
                last_ros, last_change_wall = now_ros, time.monotonic()
            if run.trajectory_time > budget:
                return (f"the driver did not finish the {run.duration:.2f} s trajectory within {budget:.2f} s "
                        f"of trajectory time ({now_ros - run.start_ros:.2f} s of ROS time at speed scaling "
                        f"{run.scaling:.2f})")
            if time.monotonic() - last_change_wall > self._clock_stall_timeout:
                return f"the ROS clock stopped for {self._clock_stall_timeout:g} s during execution"
            if rospy.is_shutdown():
                return "ROS is shutting down"
        return ""

    def _result(self, handle, cancel: CancelToken, why: str, run: "_Run") -> ExecutionResult:
        """The ExecutionResult of a goal whose result has arrived."""
        status = handle.get_goal_status()
        result = handle.get_result()
        code = int(result.error_code) if result is not None else 0
        text = driver_error_text(code, (result.error_string if result is not None else "")
                                 or handle.get_goal_status_text())
        elapsed = rospy.get_time() - run.start_ros
        action_result = getattr(handle.comm_state_machine, "latest_result", None)
        stamp = action_result.header.stamp.to_sec() if action_result is not None else 0.0

        def res(st: ExecutionStatus, message: str, t: float = elapsed) -> ExecutionResult:
            return ExecutionResult(st, message, code, t, stamp)
        if run.stop_reason:
            return res(ExecutionStatus.ABORTED, f"{run.stop_reason} (the driver: {text or 'stopped'})")
        if why:
            return res(ExecutionStatus.TIMEOUT, f"{why}; the driver goal was cancelled")
        if status == GoalStatus.SUCCEEDED:
            return res(ExecutionStatus.SUCCEEDED, text or "trajectory executed")
        if status == GoalStatus.REJECTED:
            return res(ExecutionStatus.REJECTED, self._with_stop(text or "rejected"), t=0.0)
        if status in (GoalStatus.PREEMPTED, GoalStatus.RECALLED) and cancel.is_set():
            return res(ExecutionStatus.CANCELLED, f"stopped by the driver: {text}")
        if status == GoalStatus.LOST:
            return res(ExecutionStatus.ABORTED, "the driver lost the trajectory goal")
        prefix = "preempted by the driver: " if status in (GoalStatus.PREEMPTED, GoalStatus.RECALLED) else ""
        return res(ExecutionStatus.ABORTED, self._with_stop(prefix + (text or "aborted by the driver")))

    def _with_stop(self, text: str) -> str:
        """``text`` led by the robot stop that explains it, if the robot state reports one soon
        (the driver's result and the safety mode travel on different connections)."""
        monitor = self.robot_state
        if monitor.wait_for(lambda s: bool(s.blocking_reason()), self.stop_report_timeout):
            # A halted program (or robot mode) often arrives before the safety mode that explains
            # it: give the safety mode a moment, so the report names the stop, not its effect.
            monitor.wait_for(lambda s: s.safety_stopped, min(0.5, self.stop_report_timeout))
            return f"{monitor.blocking_reason()} (the driver: {text})"
        return text


class _Run:
    """The client-side state of one trajectory goal: done flag, trajectory time, progress."""

    def __init__(self, duration: float, start_ros: float, robot_state: RobotStateMonitor,
                 on_progress: Optional[ProgressFn], on_started: Optional[Callable[[], None]] = None) -> None:
        self.duration = duration
        self.start_ros = start_ros
        self.done = threading.Event()
        self.stop_reason = ""
        self.driver_lost = False
        self.trajectory_time = 0.0
        self.scaling = robot_state.scaling()
        self._robot_state = robot_state
        self._last_ros = start_ros
        self._driver_time = 0.0
        self._on_progress = on_progress
        self._on_started = on_started

    def advance(self, now_ros: float) -> None:
        """Integrate trajectory time (ROS time x speed scaling, at least MIN_SCALING) up to now."""
        self.scaling = self._robot_state.scaling()
        dt = max(0.0, now_ros - self._last_ros)
        self._last_ros = now_ros
        self.trajectory_time = max(self.trajectory_time + dt * max(self.scaling, MIN_SCALING), self._driver_time)
        if self._on_progress is not None and self.duration > 0 and dt > 0:
            self._on_progress(max(0.0, min(1.0, self.trajectory_time / self.duration)), self.scaling)

    def on_transition(self, handle) -> None:
        state = handle.get_comm_state()
        if state == actionlib.CommState.ACTIVE and self._on_started is not None:
            started, self._on_started = self._on_started, None
            started()
        # DONE = the result has arrived (a terminal status alone may precede it).
        if state == actionlib.CommState.DONE:
            self.done.set()

    def on_feedback(self, _handle, feedback) -> None:
        # The scaled controller's desired point is in trajectory time: the best progress measure.
        desired = feedback.desired.time_from_start.to_sec()
        if desired > 0:
            self._driver_time = max(self._driver_time, desired)
