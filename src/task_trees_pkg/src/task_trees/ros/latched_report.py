"""A latched, typed report of what a task manager has done, for runners, dashboards and bags.

`LatchedReportPublisher(topic, msg_class, snapshot, to_message)` calls ``snapshot()`` (cheap:
e.g. copies of an application's records, any value that compares by ==) from a rospy timer,
never from a tree tick, and publishes ``to_message(snapshot)`` latched on ``topic`` whenever the
snapshot differs from the last one published (a late subscriber gets the latest report at once).
A snapshot or conversion that raises is logged (throttled) and skipped; the timer goes on.
"""
from __future__ import annotations

import threading
from typing import Any, Callable

import rospy

__all__ = ["LatchedReportPublisher"]

_NOTHING = object()


class LatchedReportPublisher:
    """Publishes ``to_message(snapshot())`` latched on ``topic`` at start and on every change
    (polled every ``period`` s of ROS time; the timer survives a clock jump)."""

    def __init__(self, topic: str, msg_class: Any, snapshot: Callable[[], Any], to_message: Callable[[Any], Any],
                 period: float = 0.5) -> None:
        self.topic = rospy.resolve_name(topic)
        self._snapshot = snapshot
        self._to_message = to_message
        self._pub = rospy.Publisher(topic, msg_class, queue_size=1, latch=True)
        self._lock = threading.Lock()
        self._last: Any = _NOTHING
        self.poll()
        self._timer = rospy.Timer(rospy.Duration.from_sec(period), lambda _event: self.poll(), reset=True)

    def poll(self) -> bool:
        """Publish the snapshot if it changed; whether it was published."""
        try:
            value = self._snapshot()
            with self._lock:
                if self._last is not _NOTHING and value == self._last:
                    return False
            msg = self._to_message(value)
        except Exception as exc:  # noqa: BLE001 - a report must not end the timer
            rospy.logwarn_throttle(10.0, f"report {self.topic}: snapshot failed: {type(exc).__name__}: {exc}")
            return False
        with self._lock:
            self._last = value
        self._pub.publish(msg)
        return True

    def shutdown(self) -> None:
        self._timer.shutdown()
