"""The commander node's view of the driver's liveness and of its clock (wall time throughout).

* **Driver death**: :meth:`FollowJointTrajectoryExecutor.driver_problem` (action server not
  connected, or no joint state for ``driver_timeout`` wall s). A move in flight ends at once as
  DRIVER_LOST (the executor watches it itself); between moves this supervisor puts the node in
  ERROR: ``~status`` (std_msgs/String, latched) says ``ERROR: the driver /sim_driver is gone: ...``,
  moves are refused NOT_READY with that reason, one warning is logged. When fresh joint states
  flow and the action server is connected again, the status goes back to ``READY`` and moves
  are accepted, without a restart of the commander.
* **Clock jumps**: ROS time (:class:`~arm_commander.ros.action_util.RosClockWatch`) or a
  joint-state stamp (:class:`~arm_commander.api.joint_states.JointStateBuffer`) moving backwards
  is a restart of the clock source: the joint-state buffer and the previous move's end are
  cleared, one warning names the jump, moves in flight are aborted with it as the reason, and
  moves are accepted as soon as fresh joint states arrive.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Optional

import rospy
from std_msgs.msg import String

from arm_commander.api.clock_jumps import ClockJump
from arm_commander.api.joint_states import JointStateBuffer
from arm_commander.ros.action_util import RosClockWatch

__all__ = ["CommanderLiveness"]


class CommanderLiveness:
    """Supervisor thread (``period`` wall s) over the driver and the clock; see the module docstring."""

    def __init__(self, status_topic: str, driver_problem: Callable[[], str], buffer: JointStateBuffer,
                 abort_moves: Callable[[str], int], period: float = 0.1) -> None:
        self._driver_problem = driver_problem
        self._abort_moves = abort_moves
        self._pub = rospy.Publisher(status_topic, String, queue_size=2, latch=True)
        self._status: Optional[str] = None
        self._lock = threading.Lock()
        self._period = period
        self.clock = RosClockWatch()
        self.clock.add_listener(lambda jump: self._on_jump(jump, "ROS time", buffer))
        buffer.add_restart_listener(lambda jump: self._on_jump(jump, "the joint-state stamps", None))
        self._publish("READY" if not driver_problem() else f"ERROR: {driver_problem()}")
        threading.Thread(target=self._loop, name="commander-liveness", daemon=True).start()

    def not_ready(self) -> Optional[str]:
        """Why moves are refused now (None when they are not): the driver is gone."""
        return self._driver_problem() or None

    @property
    def status(self) -> str:
        with self._lock:
            return self._status or ""

    def _publish(self, status: str) -> None:
        with self._lock:
            if status == self._status:
                return
            self._status = status
        self._pub.publish(String(data=status))
        (rospy.logwarn if status.startswith("ERROR") else rospy.loginfo)(f"commander: {status}")

    def _on_jump(self, jump: ClockJump, seen_on: str, buffer: Optional[JointStateBuffer]) -> None:
        text = jump.describe(seen_on)
        if buffer is not None:
            buffer.restart(jump)  # its own listener (below) logs and aborts, once per restart
            return
        n = self._abort_moves(text)
        rospy.logwarn(f"commander: {text}" + (f"; {n} move(s) in flight aborted" if n else ""))

    def _loop(self) -> None:
        while not rospy.is_shutdown():
            time.sleep(self._period)
            try:
                problem = self._driver_problem()
            except Exception as exc:  # never let the supervisor die
                problem = f"driver check failed: {type(exc).__name__}: {exc}"
            self._publish(f"ERROR: {problem}" if problem else "READY")
