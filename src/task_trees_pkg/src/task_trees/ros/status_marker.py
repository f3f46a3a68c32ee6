"""status_marker node: the task server's status as a text marker for RViz.

It subscribes to the task server's status topic (task_trees_pkg/TaskStatus) and publishes a
visualization_msgs/Marker TEXT_VIEW_FACING (latched) with the task, its state, its progress, the
running behaviour and the message (`task_trees.views.status_text`), coloured by state.
It republishes every ``~period`` s, so an RViz started later, or a fixed frame that appears later,
still shows it.

Private parameters:
  status_topic (str)     the task server's status topic (default 'task_status')
  marker_topic (str)     where the marker goes (default 'task_status_marker')
  frame (str)            frame of the text (default 'world')
  position ([x, y, z])   where the text stands in ``frame`` (default [0, 0, 1.5])
  text_height (m)        height of a capital letter (default 0.08)
  period (s)             republication period (default 1.0; 0 = only on news)
"""
from __future__ import annotations

import threading

import rospy
from std_msgs.msg import ColorRGBA
from task_trees_pkg.msg import TaskStatus
from visualization_msgs.msg import Marker

from arm_commander.validation.checks import finite_float, finite_vector
from task_trees.ros.status_msg import status_fields
from task_trees.views.status_text import IDLE_TEXT, status_colour, status_text

__all__ = ["StatusMarker", "main"]


class StatusMarker:
    """Turns status reports into a text marker (see the module docstring)."""

    def __init__(self, status_topic: str, marker_topic: str, frame: str, position, text_height: float,
                 period: float) -> None:
        self._frame = frame
        self._position = finite_vector(position, 3, "~position")
        self._height = finite_float(text_height, "~text_height", positive=True)
        self._lock = threading.Lock()
        self._status: dict = {}
        self._pub = rospy.Publisher(marker_topic, Marker, queue_size=5, latch=True)
        self._sub = rospy.Subscriber(status_topic, TaskStatus, self._on_status, queue_size=20)
        self._timer = rospy.Timer(rospy.Duration.from_sec(period), lambda _e: self.publish(), reset=True) \
            if period > 0 else None

    def _on_status(self, msg: TaskStatus) -> None:
        status = status_fields(msg)
        with self._lock:
            self._status = status
        self.publish()

    def marker(self) -> Marker:
        """The text marker of the latest status report."""
        with self._lock:
            status = dict(self._status)
        m = Marker(ns="task_status", id=0, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD)
        m.header.frame_id = self._frame
        m.header.stamp = rospy.Time.now()
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in self._position)
        m.pose.orientation.w = 1.0
        m.scale.z = self._height
        m.color = ColorRGBA(*status_colour(status))
        m.text = status_text(status) if status else IDLE_TEXT
        return m

    def publish(self) -> None:
        try:
            self._pub.publish(self.marker())
        except rospy.ROSException:  # shutting down
            pass


def main() -> int:
    """The status_marker node (parameters: see the module docstring)."""
    rospy.init_node("status_marker")
    try:
        StatusMarker(rospy.get_param("~status_topic", "task_status"),
                     rospy.get_param("~marker_topic", "task_status_marker"),
                     rospy.get_param("~frame", "world"), rospy.get_param("~position", [0.0, 0.0, 1.5]),
                     rospy.get_param("~text_height", 0.08), float(rospy.get_param("~period", 1.0)))
    except ValueError as exc:
        rospy.logfatal(f"status_marker: {exc}")
        return 2
    rospy.spin()
    return 0
