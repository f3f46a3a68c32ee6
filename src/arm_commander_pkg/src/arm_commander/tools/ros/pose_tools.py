"""``arm_commander.tools.pose_tools`` returning genuine geometry_msgs (same names and arguments).

``list_to_pose_stamped`` stamps ``rospy.Time.now()`` once this process has a ROS node (as the
published did; it required one), else time 0 ("the latest" to tf).
"""
from __future__ import annotations

import functools

import rospy

from arm_commander.tools import pose_tools as _free
from arm_commander.tools.ros.messages import to_message

__all__ = list(_free.__all__)


def _returning_messages(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return to_message(fn(*args, **kwargs))
    return wrapper


for _name in __all__:
    globals()[_name] = _returning_messages(getattr(_free, _name))


@functools.wraps(_free.list_to_pose_stamped)
def list_to_pose_stamped(pose, frame):  # noqa: F811  (the stamped variant replaces the loop's)
    msg = to_message(_free.list_to_pose_stamped(pose, frame))
    if rospy.core.is_initialized():
        msg.header.stamp = rospy.Time.now()
    return msg
