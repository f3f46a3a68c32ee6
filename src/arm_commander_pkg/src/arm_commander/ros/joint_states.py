"""The robot state from /joint_states, in the planning group's joint order, fed into a
:class:`~.core.JointStateBuffer` (the node's and the ROS core's alike).

The driver publishes every joint (and could publish others, e.g. a gripper); messages that do
not name every group joint are ignored with a throttled warning instead of corrupting the state.
Sample times are the message stamps (robot time: sim time under /use_sim_time).
"""
from __future__ import annotations

import threading
import time
from typing import List, Optional, Sequence

import numpy as np
import rospy
from sensor_msgs.msg import JointState

from arm_commander.api.core import JointStateBuffer, JointStateSample
from arm_commander.moves.execution import StaleStateError

__all__ = ["JointStateMonitor", "StaleStateError"]


class JointStateMonitor:
    """Subscribes to ``topic`` and pushes every sample of the ``joint_names`` group into ``buffer``."""

    def __init__(self, topic: str, joint_names: Sequence[str], buffer: Optional[JointStateBuffer] = None):
        self._names = tuple(joint_names)
        self._index: Optional[List[int]] = None
        self._index_for: Optional[tuple] = None
        self.buffer = buffer if buffer is not None else JointStateBuffer()
        self._lock = threading.Lock()
        self._received_wall: Optional[float] = None
        self._topic = rospy.resolve_name(topic)
        self._sub = rospy.Subscriber(topic, JointState, self._on_msg, queue_size=5, tcp_nodelay=True)

    @property
    def topic(self) -> str:
        return self._topic

    @property
    def joint_names(self) -> tuple:
        return self._names

    def _on_msg(self, msg: JointState) -> None:
        key = tuple(msg.name)
        if key != self._index_for:
            missing = [n for n in self._names if n not in msg.name]
            if missing:
                rospy.logwarn_throttle(10.0, f"commander: {self._topic} lacks joint(s) {missing}; message ignored")
                return
            self._index, self._index_for = [msg.name.index(n) for n in self._names], key
        index = self._index
        if len(msg.position) != len(msg.name):
            rospy.logwarn_throttle(10.0, f"commander: {self._topic}: {len(msg.position)} positions for "
                                         f"{len(msg.name)} names; message ignored")
            return
        pos = tuple(float(msg.position[i]) for i in index)
        if not all(np.isfinite(pos)):
            rospy.logwarn_throttle(10.0, f"commander: {self._topic}: non-finite positions {pos}; ignored")
            return
        vel = (tuple(float(msg.velocity[i]) for i in index) if len(msg.velocity) == len(msg.name)
               else (0.0,) * len(index))
        with self._lock:
            self._received_wall = time.monotonic()
        try:
            self.buffer.push(JointStateSample(msg.header.stamp.to_sec(), self._names, pos, vel))
        except Exception as exc:  # a listener of the buffer must not break the state monitor
            rospy.logerr_throttle(10.0, f"commander: joint state listener failed: {exc}")

    def latest(self) -> Optional[JointStateSample]:
        return self.buffer.latest()

    def age_wall(self) -> Optional[float]:
        """Wall seconds since the latest sample arrived (None before the first)."""
        with self._lock:
            return None if self._received_wall is None else time.monotonic() - self._received_wall

    def current(self, max_age_wall: float) -> JointStateSample:
        """The latest sample, received at most ``max_age_wall`` wall seconds ago.

        Raises StaleStateError saying how old it is (or that there was none)."""
        sample, age = self.buffer.latest(), self.age_wall()
        if sample is None or age is None:
            raise StaleStateError(f"no joint state received on {self._topic} yet")
        if age > max_age_wall:
            raise StaleStateError(f"the latest joint state on {self._topic} is {age:.2f} s old "
                                  f"(limit {max_age_wall:g} s): is the driver running?")
        return sample

    def current_q(self, max_age_wall: float) -> np.ndarray:
        return np.array(self.current(max_age_wall).position, dtype=float)

    def wait_for_state(self, timeout: float) -> Optional[JointStateSample]:
        """Block (never in a callback) until a first sample arrives or ``timeout`` wall seconds pass."""
        deadline = time.monotonic() + timeout
        while not rospy.is_shutdown():
            s = self.buffer.wait_for_sample(-float("inf"), min(0.1, max(0.0, deadline - time.monotonic())))
            if s is not None:
                return s
            if time.monotonic() >= deadline:
                return None
        return None

    def unregister(self) -> None:
        self._sub.unregister()
