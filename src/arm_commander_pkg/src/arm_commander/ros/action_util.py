"""actionlib helpers shared by the commander node and its clients: connection checks that never
block on a stopped ROS clock, and (re-exported from :mod:`arm_commander.validation.ros.callbacks`,
where every ROS edge may import them) the shared goal and service callback wrappers.
"""
from __future__ import annotations

import time

import actionlib
import rospy

from arm_commander.validation.ros.callbacks import (
    MAX_STRING_LENGTH,
    end_goal_with_error,
    error_response,
    fail_goal,
    guarded_cancel,
    guarded_goal,
    guarded_service,
    string_problem,
)

__all__ = ["MAX_STRING_LENGTH", "action_server_connected", "wait_for_action_server", "guarded_goal",
           "guarded_service", "guarded_cancel", "fail_goal", "end_goal_with_error", "error_response", "string_problem"]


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
