"""The commander node's TrajectoryExecutor: the driver's FollowJointTrajectory action (see
:mod:`arm_commander.moves.execution` for the protocol).

:meth:`FollowJointTrajectoryExecutor.execute` blocks the calling thread (a goal thread of the
move action, never a ROS callback) until the driver's goal ends, is cancelled, or times out.
Results are matched by the driver goal's handle (actionlib goal id), so the result of another
client's trajectory goal can never be mistaken for ours.

Time: the deadline of a goal is in ROS time (sim time under /use_sim_time: a slow or fast
simulation stretches it accordingly), guarded by a wall-clock watchdog that gives up when the
ROS clock stops advancing.
"""
from __future__ import annotations

import threading
import time
from typing import Optional

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from arm_commander_pkg.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal, JointTolerance

from arm_commander.moves.backends import CancelToken
from arm_commander.moves.execution import ExecutionResult, ExecutionStatus, ProgressFn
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
    """

    def __init__(self, action_name: str, *, goal_time_tolerance: float = 0.0,
                 deadline_margin: float = 5.0, clock_stall_timeout: float = 5.0,
                 cancel_timeout: float = 5.0):
        self.action_name = rospy.resolve_name(action_name)
        self._client = actionlib.ActionClient(action_name, FollowJointTrajectoryAction)
        self._goal_time_tolerance = goal_time_tolerance
        self._deadline_margin = deadline_margin
        self._clock_stall_timeout = clock_stall_timeout
        self.cancel_timeout = cancel_timeout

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
                on_progress: Optional[ProgressFn] = None) -> ExecutionResult:
        """Send ``trajectory`` and wait for its end (see the protocol). ``on_progress`` gets the
        fraction of the trajectory's duration elapsed, from the driver's feedback stamps."""
        if not self.server_connected():
            return ExecutionResult(ExecutionStatus.UNAVAILABLE,
                                   f"the driver's trajectory action {self.action_name} is not available")
        msg = trajectory_to_msg(trajectory)
        duration = msg.points[-1].time_from_start.to_sec() if msg.points else 0.0
        done = threading.Event()
        start_ros = rospy.get_time()

        def on_transition(handle):
            # DONE = the result has arrived (a terminal status alone may precede it).
            if handle.get_comm_state() == actionlib.CommState.DONE:
                done.set()

        def on_feedback(_handle, feedback):
            if on_progress is not None and duration > 0:
                stamp = feedback.header.stamp
                elapsed = (stamp.to_sec() if not stamp.is_zero() else rospy.get_time()) - start_ros
                on_progress(max(0.0, min(1.0, elapsed / duration)))

        tolerance = ([JointTolerance(name=n, position=goal_joint_tolerance) for n in msg.joint_names]
                     if goal_joint_tolerance > 0 else [])
        goal = FollowJointTrajectoryGoal(trajectory=msg, goal_tolerance=tolerance)
        goal.goal_time_tolerance = rospy.Duration.from_sec(self._goal_time_tolerance)
        handle = self._client.send_goal(goal, transition_cb=on_transition, feedback_cb=on_feedback)
        # Cancel the driver goal from the cancelling thread at once (publishing is cheap); the
        # wait below then waits for the driver's confirmation.
        remove_cancel_hook = cancel.on_set(handle.cancel)
        try:
            timed_out = self._wait(done, cancel, duration, start_ros)
            if not done.is_set():
                handle.cancel()
                if not done.wait(self.cancel_timeout):
                    return ExecutionResult(ExecutionStatus.TIMEOUT,
                                           f"{timed_out or 'cancelled'}; the driver did not confirm the stop within "
                                           f"{self.cancel_timeout:g} s", 0, rospy.get_time() - start_ros)
            return self._result(handle, cancel, timed_out, start_ros)
        finally:
            remove_cancel_hook()

    def _wait(self, done: threading.Event, cancel: CancelToken, duration: float, start_ros: float) -> str:
        """Wait until the result arrives or ``cancel`` is set; why it stopped waiting otherwise
        (the deadline, a stopped ROS clock, shutdown)."""
        deadline_ros = start_ros + duration + self._deadline_margin
        last_ros, last_change_wall = rospy.get_time(), time.monotonic()
        while not done.wait(0.02):
            if cancel.is_set():
                return ""
            now_ros = rospy.get_time()
            if now_ros != last_ros:
                last_ros, last_change_wall = now_ros, time.monotonic()
            if now_ros > deadline_ros:
                return (f"the driver did not finish the {duration:.2f} s trajectory within "
                        f"{duration + self._deadline_margin:.2f} s")
            if time.monotonic() - last_change_wall > self._clock_stall_timeout:
                return f"the ROS clock stopped for {self._clock_stall_timeout:g} s during execution"
            if rospy.is_shutdown():
                return "ROS is shutting down"
        return ""

    @staticmethod
    def _result(handle, cancel: CancelToken, timed_out: str, start_ros: float) -> ExecutionResult:
        """The ExecutionResult of a goal whose result has arrived."""
        status = handle.get_goal_status()
        result = handle.get_result()
        code = int(result.error_code) if result is not None else 0
        text = (result.error_string if result is not None else "") or handle.get_goal_status_text()
        elapsed = rospy.get_time() - start_ros
        action_result = getattr(handle.comm_state_machine, "latest_result", None)
        stamp = action_result.header.stamp.to_sec() if action_result is not None else 0.0

        def res(st: ExecutionStatus, message: str, t: float = elapsed) -> ExecutionResult:
            return ExecutionResult(st, message, code, t, stamp)
        if timed_out:
            return res(ExecutionStatus.TIMEOUT, f"{timed_out}; the driver goal was cancelled")
        if status == GoalStatus.SUCCEEDED:
            return res(ExecutionStatus.SUCCEEDED, text or "trajectory executed")
        if status in (GoalStatus.PREEMPTED, GoalStatus.RECALLED):
            if cancel.is_set():
                return res(ExecutionStatus.CANCELLED, f"stopped by the driver: {text}")
            return res(ExecutionStatus.ABORTED, f"preempted by the driver: {text}")
        if status == GoalStatus.REJECTED:
            return res(ExecutionStatus.REJECTED, text or "rejected", t=0.0)
        if status == GoalStatus.LOST:
            return res(ExecutionStatus.ABORTED, "the driver lost the trajectory goal")
        return res(ExecutionStatus.ABORTED, text or "aborted by the driver")
