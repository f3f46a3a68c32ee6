"""Execution of planned trajectories through the driver's FollowJointTrajectory action.

One :class:`TrajectoryExecutor` per node. :meth:`TrajectoryExecutor.execute` blocks the calling
thread (a goal thread of the move action, never a ROS callback) until the driver's goal ends,
is cancelled, or times out. Results are matched by the driver goal's handle (actionlib goal id),
so the result of another client's trajectory goal can never be mistaken for ours.

Time: the deadline of a goal is in ROS time (sim time under /use_sim_time: a slow or fast
simulation stretches it accordingly), guarded by a wall-clock watchdog that gives up when the
ROS clock stops advancing.
"""
from __future__ import annotations

import enum
import threading
import time
from dataclasses import dataclass
from typing import Callable, Optional

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from arm_commander_pkg.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal


def action_server_connected(client: actionlib.ActionClient) -> bool:
    """Whether ``client`` is connected to its action server now (never blocks).

    actionlib's ``wait_for_server(timeout)`` measures the timeout in ROS time, so with sim time
    and a stopped clock (the simulator died) it never returns; this is the same check without
    the loop."""
    status = client.last_status_msg
    if not status:
        return False
    server = status._connection_header.get("callerid")
    return bool(client.pub_goal.impl.has_connection(server) and client.pub_cancel.impl.has_connection(server)
                and any(c.callerid_pub == server for c in client.result_sub.impl.connections)
                and any(c.callerid_pub == server for c in client.feedback_sub.impl.connections))


def wait_for_action_server(client: actionlib.ActionClient, timeout: float) -> bool:
    """Wait at most ``timeout`` wall seconds for ``client`` to connect to its server."""
    deadline = time.monotonic() + timeout
    while not action_server_connected(client):
        if time.monotonic() >= deadline or rospy.is_shutdown():
            return False
        time.sleep(0.01)
    return True


class ExecutionStatus(enum.Enum):
    SUCCEEDED = "succeeded"
    CANCELLED = "cancelled"          # we cancelled it and the driver confirmed the stop
    REJECTED = "rejected"            # the driver refused the trajectory
    ABORTED = "aborted"              # the driver aborted it (tolerances, protective stop, ...)
    TIMEOUT = "timeout"              # no result within the deadline (the goal was cancelled)
    UNAVAILABLE = "unavailable"      # no driver action server


@dataclass(frozen=True)
class ExecutionResult:
    status: ExecutionStatus
    message: str
    driver_error_code: int = 0
    execution_time: float = 0.0      # ROS time from sending to the end [s]
    result_stamp: float = 0.0        # header stamp of the driver's result (its ROS time), 0 = none




class TrajectoryExecutor:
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

    def wait_for_server(self, timeout: float) -> bool:
        """True when the driver's action server is connected (waits at most ``timeout`` s)."""
        return wait_for_action_server(self._client, timeout)

    def server_connected(self) -> bool:
        return action_server_connected(self._client)

    def execute(self, trajectory_msg, cancel, on_progress: Optional[Callable[[float], None]] = None,
                goal_tolerance=()) -> ExecutionResult:
        """Send ``trajectory_msg`` (JointTrajectory) and wait for its end.

        ``cancel`` (a CancelToken, or anything with ``is_set()``) set by another thread cancels
        the driver goal; the call then waits (at most ``cancel_timeout`` wall seconds) for the
        driver to confirm the stop. ``on_progress`` gets the fraction of the trajectory's
        duration elapsed (from the driver's feedback stamps). ``goal_tolerance``: JointTolerance
        messages of the goal (empty: the driver's defaults).
        """
        if not self.server_connected():
            return ExecutionResult(ExecutionStatus.UNAVAILABLE,
                                   f"the driver's trajectory action {self.action_name} is not available")
        duration = trajectory_msg.points[-1].time_from_start.to_sec() if trajectory_msg.points else 0.0
        done = threading.Event()
        start_ros = rospy.get_time()

        def on_transition(handle):
            # DONE = the result has arrived (a terminal status alone may precede it).
            if handle.get_comm_state() == actionlib.CommState.DONE:
                done.set()

        def on_feedback(_handle, feedback):
            if on_progress is not None and duration > 0:
                elapsed = feedback.header.stamp.to_sec() - start_ros if not feedback.header.stamp.is_zero() \
                    else rospy.get_time() - start_ros
                on_progress(max(0.0, min(1.0, elapsed / duration)))

        goal = FollowJointTrajectoryGoal(trajectory=trajectory_msg, goal_tolerance=list(goal_tolerance))
        goal.goal_time_tolerance = rospy.Duration.from_sec(self._goal_time_tolerance)
        handle = self._client.send_goal(goal, transition_cb=on_transition, feedback_cb=on_feedback)
        remove_cancel_hook = None
        if hasattr(cancel, "on_set"):
            # Cancel the driver goal from the cancelling thread at once (publishing is cheap);
            # the loop below then waits for the driver's confirmation.
            remove_cancel_hook = cancel.on_set(handle.cancel)
        try:
            return self._wait(handle, done, cancel, duration, start_ros)
        finally:
            if remove_cancel_hook is not None:
                remove_cancel_hook()

    def _wait(self, handle, done: threading.Event, cancel, duration: float, start_ros: float) -> ExecutionResult:
        deadline_ros = start_ros + duration + self._deadline_margin
        last_ros, last_change_wall = rospy.get_time(), time.monotonic()
        timed_out = ""
        while not done.wait(0.02):
            if cancel.is_set():
                break
            now_ros = rospy.get_time()
            if now_ros != last_ros:
                last_ros, last_change_wall = now_ros, time.monotonic()
            if now_ros > deadline_ros:
                timed_out = (f"the driver did not finish the {duration:.2f} s trajectory within "
                             f"{duration + self._deadline_margin:.2f} s")
                break
            if time.monotonic() - last_change_wall > self._clock_stall_timeout:
                timed_out = f"the ROS clock stopped for {self._clock_stall_timeout:g} s during execution"
                break
            if rospy.is_shutdown():
                timed_out = "ROS is shutting down"
                break
        if not done.is_set():
            handle.cancel()
            if not done.wait(self.cancel_timeout):
                why = timed_out or "cancelled"
                return ExecutionResult(ExecutionStatus.TIMEOUT,
                                       f"{why}; the driver did not confirm the stop within "
                                       f"{self.cancel_timeout:g} s", 0, rospy.get_time() - start_ros)
        status = handle.get_goal_status()
        result = handle.get_result()
        code = int(result.error_code) if result is not None else 0
        text = (result.error_string if result is not None else "") or handle.get_goal_status_text()
        elapsed = rospy.get_time() - start_ros
        action_result = getattr(handle.comm_state_machine, "latest_result", None)
        stamp = action_result.header.stamp.to_sec() if action_result is not None else 0.0

        def res(st, message, c=code, t=elapsed):
            return ExecutionResult(st, message, c, t, stamp)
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
