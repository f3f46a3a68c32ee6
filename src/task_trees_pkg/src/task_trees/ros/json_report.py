"""A latched JSON report of what a task manager has done, for runners and dashboards.

`JsonReportPublisher(topic, snapshot)` calls ``snapshot()`` (a JSON-serialisable dict, cheap:
e.g. copies of an application's records) from a rospy timer, never from a tree tick, and
publishes it latched on a std_msgs/String topic whenever it differs from the last one published
(a late subscriber gets the latest report at once). A snapshot that raises is logged (throttled)
and skipped; the timer goes on.
"""
from __future__ import annotations

import json
import threading
from typing import Any, Callable, Dict

import rospy
from std_msgs.msg import String

__all__ = ["JsonReportPublisher"]


class JsonReportPublisher:
    """Publishes ``snapshot()`` latched on ``topic`` at start and on every change (polled every
    ``period`` s of ROS time; the timer survives a clock jump)."""

    def __init__(self, topic: str, snapshot: Callable[[], Dict[str, Any]], period: float = 0.5) -> None:
        self.topic = rospy.resolve_name(topic)
        self._snapshot = snapshot
        self._pub = rospy.Publisher(topic, String, queue_size=1, latch=True)
        self._lock = threading.Lock()
        self._last = ""
        self.poll()
        self._timer = rospy.Timer(rospy.Duration.from_sec(period), lambda _event: self.poll(), reset=True)

    def poll(self) -> bool:
        """Publish the snapshot if it changed; whether it was published."""
        try:
            text = json.dumps(self._snapshot(), sort_keys=True)
        except Exception as exc:  # noqa: BLE001 - a report must not end the timer
            rospy.logwarn_throttle(10.0, f"report {self.topic}: snapshot failed: {type(exc).__name__}: {exc}")
            return False
        with self._lock:
            if text == self._last:
                return False
            self._last = text
        self._pub.publish(String(data=text))
        return True

    def shutdown(self) -> None:
        self._timer.shutdown()
