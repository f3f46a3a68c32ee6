"""The range finder over ROS (report A.2, "the sensor listener"): a sensor_msgs/Range subscriber
that writes each reading to the blackboard key the CGRAS behaviours read
(``/<manager name>/range_finder``, through `cgras.sensors.RangeFinderBlackboardWriter`).

Readings follow REP 117 as the driver publishes them: -inf (closer than min_range) and +inf
(nothing within max_range) pass through; NaN counts as "no reading" (+inf); a finite value out of
[min_range, max_range] is clamped to the nearer infinity, so the behaviours never act on a value
the sensor does not vouch for. The callback only stores a float: it never blocks.
"""
from __future__ import annotations

import math
from typing import Optional

import rospy
from sensor_msgs.msg import Range

from cgras.sensors import RangeFinderBlackboardWriter

__all__ = ["RangeListener", "range_value"]


def range_value(msg: Range) -> float:
    """The distance [m] a Range message means, with REP 117 infinities (see module docstring)."""
    r = float(msg.range)
    if math.isnan(r):
        return math.inf
    if math.isinf(r):
        return r
    if msg.min_range > 0 and r < msg.min_range:
        return -math.inf
    if msg.max_range > 0 and r > msg.max_range:
        return math.inf
    return r


class RangeListener:
    """Subscribes `topic` (resolved in the caller's namespace) and writes the blackboard key of
    the task manager namespace `namespace` (e.g. manager.namespace)."""

    def __init__(self, topic: str, namespace: str, queue_size: int = 5) -> None:
        self.writer = RangeFinderBlackboardWriter(namespace)
        self.last_stamp: Optional[float] = None
        self._sub = rospy.Subscriber(topic, Range, self._on_range, queue_size=queue_size)
        self.topic = self._sub.resolved_name

    @property
    def count(self) -> int:
        return self.writer.count

    def _on_range(self, msg: Range) -> None:
        stamp = msg.header.stamp.to_sec()
        self.writer.write(range_value(msg), stamp if stamp > 0 else None)
        self.last_stamp = stamp

    def shutdown(self) -> None:
        self._sub.unregister()
