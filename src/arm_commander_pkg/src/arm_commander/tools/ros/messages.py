"""Look-alike messages (:mod:`arm_commander.tools.messages`, :mod:`arm_commander.api.poses`)
to the genuine generated ROS messages of the same type, field by field."""
from __future__ import annotations

from typing import Any

import actionlib_msgs.msg
import genpy
import geometry_msgs.msg
import moveit_msgs.msg
import rospy
import shape_msgs.msg
import std_msgs.msg

__all__ = ["to_message", "MESSAGE_CLASSES"]

#: Look-alike class name -> genuine message class.
MESSAGE_CLASSES = {
    "Header": std_msgs.msg.Header,
    **{n: getattr(geometry_msgs.msg, n) for n in ("Point", "Quaternion", "Pose", "PoseStamped", "Vector3",
                                                   "Transform", "TransformStamped", "PointStamped")},
    **{n: getattr(shape_msgs.msg, n) for n in ("SolidPrimitive", "MeshTriangle", "Mesh")},
    **{n: getattr(moveit_msgs.msg, n) for n in ("BoundingVolume", "JointConstraint", "PositionConstraint",
                                                 "OrientationConstraint", "VisibilityConstraint", "Constraints",
                                                 "MoveItErrorCodes")},
    "GoalStatus": actionlib_msgs.msg.GoalStatus,
}


def _stamp(value: Any) -> Any:
    if isinstance(value, genpy.Time):
        return value
    return rospy.Time.from_sec(float(value))


def to_message(value: Any) -> Any:
    """``value`` with every look-alike message (nested, in lists) replaced by the genuine one;
    genuine messages and plain values are returned as they are."""
    if isinstance(value, genpy.Message):
        return value
    if isinstance(value, (list, tuple)):
        return [to_message(v) for v in value]
    cls = MESSAGE_CLASSES.get(type(value).__name__)
    if cls is None or not hasattr(value, "__dataclass_fields__"):
        return value
    msg = cls()
    for slot in cls.__slots__:
        if not hasattr(value, slot):
            continue  # e.g. GoalStatus.goal_id, Header.seq: the message's default
        field = getattr(value, slot)
        setattr(msg, slot, _stamp(field) if slot == "stamp" else to_message(field))
    return msg
