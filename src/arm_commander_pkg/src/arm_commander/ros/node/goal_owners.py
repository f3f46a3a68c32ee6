"""Goals of the commander node whose client has gone (the task server or any action client killed
in the middle of a move) are cancelled, so that the arm stops instead of finishing a motion no
one waits for (issue 10: "a trajectory with no living owner must be stopped", the commander's
half; the driver does the same for the commander's trajectory goals).

The owner of a goal is the node that sent it (rospy stamps the received ActionGoal with the
connection header's ``callerid``). Every action client subscribes to the action's ``status``
topic; a process that exits or is killed closes that connection, which the server's status
publisher (5 Hz) notices on its next write. An owner that was connected to the status topic and
no longer is, for ``grace`` wall seconds, is gone: its goals are cancelled (logged with the
reason). An owner never seen on the status topic (a bare goal publisher) is left alone.
A wall-clock thread does the checks: it keeps running when the ROS clock stops.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Dict

import actionlib
import rospy

__all__ = ["GoalOwnerWatch", "goal_owner"]


def goal_owner(handle: actionlib.ServerGoalHandle) -> str:
    """The node that sent the goal of ``handle`` ("" when rospy did not record it)."""
    goal = getattr(getattr(handle, "status_tracker", None), "goal", None)
    header = getattr(goal, "_connection_header", None) or {}
    return str(header.get("callerid", ""))


class GoalOwnerWatch:
    """Cancels the goals of ``server`` whose owner left its status topic (module docstring)."""

    def __init__(self, server: actionlib.ActionServer, cancel: Callable[[str, str], None], *,
                 name: str = "commander", period: float = 0.1, grace: float = 0.3) -> None:
        self._server = server   # its status publisher exists once the server is started
        self._cancel = cancel
        self._name = name
        self._period = float(period)
        self._grace = float(grace)
        self._lock = threading.Lock()
        self._goals: Dict[str, list] = {}   # goal id -> [owner, seen on status, lost since]
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name=f"{name}-goal-owners", daemon=True)
        self._thread.start()

    def track(self, goal_id: str, handle: actionlib.ServerGoalHandle) -> None:
        owner = goal_owner(handle)
        if owner and owner != rospy.get_name():
            with self._lock:
                self._goals[goal_id] = [owner, False, None]

    def forget(self, goal_id: str) -> None:
        with self._lock:
            self._goals.pop(goal_id, None)

    def shutdown(self) -> None:
        self._closed = True

    def _lost(self, now: float) -> Dict[str, str]:
        """Goal id -> owner, for the goals whose owner has been gone for ``grace`` s."""
        lost: Dict[str, str] = {}
        with self._lock:
            for goal_id, entry in self._goals.items():
                owner, seen, since = entry
                if self._server.status_pub.impl.has_connection(owner):
                    entry[1], entry[2] = True, None
                elif seen:
                    entry[2] = since = since if since is not None else now
                    if now - since >= self._grace:
                        lost[goal_id] = owner
            for goal_id in lost:
                self._goals.pop(goal_id, None)
        return lost

    def _loop(self) -> None:
        while not self._closed and not rospy.is_shutdown():
            time.sleep(self._period)
            if getattr(self._server, "status_pub", None) is None:
                continue
            try:
                for goal_id, owner in self._lost(time.monotonic()).items():
                    reason = f"the goal's client {owner} is gone (it left {self._server.status_pub.resolved_name})"
                    rospy.logwarn(f"{self._name}: goal {goal_id} orphaned: {reason}; cancelling it")
                    self._cancel(goal_id, reason)
            except Exception as exc:  # noqa: BLE001 - the watch must survive surprises
                rospy.logerr_throttle(10.0, f"{self._name}: goal owner watch failed: {type(exc).__name__}: {exc}")

