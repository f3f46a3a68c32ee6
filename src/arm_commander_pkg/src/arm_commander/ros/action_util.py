"""actionlib helpers shared by the commander node and its clients: connection checks that never
block on a stopped ROS clock, a wall-clock status heartbeat for our servers, the client-side
heartbeat watch, and the ROS-clock jump watch."""
from __future__ import annotations

import threading
import time
from typing import Callable, List, Optional

import actionlib
import rospy

from arm_commander.api.clock_jumps import ClockJump, ClockJumpDetector

__all__ = ["action_server_connected", "wait_for_action_server", "wall_status_heartbeat", "StatusHeartbeat",
           "RosClockWatch"]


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


def wall_status_heartbeat(server: actionlib.ActionServer, period: float = 0.2) -> threading.Thread:
    """Publish ``server``'s goal status every ``period`` WALL seconds (call after ``start()``).

    actionlib's status timer is a rospy.Timer in ROS time: with sim time it stops when the clock
    source dies, and it ends for good when ROS time jumps back (a restarted sim driver; rospy
    raises ROSTimeMovedBackwardsException in a Timer without reset). Clients take a missing
    heartbeat for a dead server (:class:`StatusHeartbeat`), so ours beats in wall time."""
    timer = getattr(server, "status_timer", None)
    if timer is not None:
        timer.shutdown()
    server.status_timer = None

    def beat() -> None:
        while not rospy.is_shutdown():
            time.sleep(period)
            try:
                server.publish_status_async(None)
            except Exception as exc:  # shutting down: the publisher is closed
                if rospy.is_shutdown():
                    return
                rospy.logwarn_throttle(10.0, f"status heartbeat of {server.ns}: {exc}")

    thread = threading.Thread(target=beat, name=f"status-heartbeat-{server.ns}", daemon=True)
    thread.start()
    return thread


class StatusHeartbeat:
    """Wall-clock liveness of an action server seen from its client: the server's status messages
    (a heartbeat at ~5 Hz) and connections. ``problem()`` says why the server counts as gone
    ("" when it is there): not connected (a killed node's connections close at once), or no
    status for ``timeout`` wall seconds (a hung node)."""

    def __init__(self, client: actionlib.ActionClient, name: str, timeout: float = 1.0) -> None:
        self.client = client
        self.name = name
        self.timeout = timeout
        self._lock = threading.Lock()
        self._last_msg = None
        self._last_wall = time.monotonic()
        self._server = ""

    def _poll(self) -> float:
        msg = self.client.last_status_msg
        with self._lock:
            if msg is not None and msg is not self._last_msg:
                self._last_msg, self._last_wall = msg, time.monotonic()
                self._server = msg._connection_header.get("callerid", "") or self._server
            return time.monotonic() - self._last_wall

    @property
    def server(self) -> str:
        """The node serving the action (once seen), else the action's name."""
        self._poll()
        return self._server or self.name

    def problem(self) -> str:
        age = self._poll()
        if not action_server_connected(self.client):
            return f"the action server {self.server} ({self.name}) is gone: not connected"
        if age > self.timeout:
            return (f"the action server {self.server} ({self.name}) is gone: no status heartbeat for "
                    f"{age:.2f} s (limit {self.timeout:g} s of wall time)")
        return ""

    def wait_problem(self, done: Callable[[], bool], poll: float = 0.05) -> str:
        """Block until ``done()`` or the server counts as gone; "" or the problem. Call only
        where blocking is allowed (a goal thread)."""
        self._poll()
        while not done():
            problem = self.problem()
            if problem or rospy.is_shutdown():
                return problem or "ROS is shutting down"
            time.sleep(poll)
        return ""


class RosClockWatch:
    """Backward jumps of ROS time (a restarted sim clock), watched in wall time: a daemon thread
    reads ``rospy.get_time()`` every ``period`` wall seconds and calls every listener with the
    :class:`~arm_commander.api.clock_jumps.ClockJump`; :meth:`poll` checks at once (e.g. when a
    goal arrives)."""

    def __init__(self, period: float = 0.05) -> None:
        self.detector = ClockJumpDetector()
        self._listeners: List[Callable[[ClockJump], None]] = []
        self._lock = threading.Lock()
        self._period = period
        threading.Thread(target=self._loop, name="ros-clock-watch", daemon=True).start()

    def add_listener(self, fn: Callable[[ClockJump], None]) -> None:
        with self._lock:
            self._listeners.append(fn)

    def poll(self) -> Optional[ClockJump]:
        jump = self.detector.update(rospy.get_time())
        if jump is not None:
            with self._lock:
                listeners = list(self._listeners)
            for fn in listeners:
                try:
                    fn(jump)
                except Exception as exc:  # one listener must not keep the others from hearing it
                    rospy.logerr(f"clock jump listener failed: {type(exc).__name__}: {exc}")
        return jump

    def _loop(self) -> None:
        while not rospy.is_shutdown():
            time.sleep(self._period)
            self.poll()
