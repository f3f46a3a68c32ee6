"""The frames half of the ROS core: which frames the commander node has (its latched frame
registry) and their poses from tf2.

tf2 keeps removed frames cached, so which scene objects, attached objects and custom frames
exist right now comes from the registry; after a change made through this core a lookup waits
until /tf carries it (the registry's stamp, the "fence"). Poses of robot links are computed from
the latest joint state with the robot model when the core has one (what MoveIt's
move_group_interface does with its RobotState); frames carried by the robot are left to the
node, as it computes them from its joint state when it detaches or plans, so both agree.
A node's ``~frame_prefix`` is undone here: the registry and the API use the commander's own
names, tf2 lookups the prefixed ones (:mod:`arm_commander.ros.frame_prefix`).
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Dict, Optional, Sequence, TypeVar

import numpy as np
import rospy
import tf2_ros
from arm_commander_pkg.msg import FrameRegistry

from arm_commander.ros.convert import matrix_from_transform
from arm_commander.ros.frame_prefix import tf_name, unprefixed_parents

__all__ = ["FrameView", "FRAME_REGISTRY_WAIT"]

FRAME_REGISTRY_WAIT = 5.0   # wall s: a change made through this core shows in the registry
T = TypeVar("T")


class FrameView:
    """The node's frame registry and tf2, as seen by one RosCore.

    Args:
        registry_topic: the node's latched FrameRegistry topic.
        planning_frame: the node's planning frame.
        tf_timeout: wall seconds to wait for tf data of a frame (then the caller asks the node).
        frame_prefix: the node's ``~frame_prefix`` (its own frames' prefix on /tf and in the registry).
    """

    def __init__(self, registry_topic: str, planning_frame: str, tf_timeout: float, frame_prefix: str = "") -> None:
        self.planning_frame = planning_frame
        self.frame_prefix = frame_prefix
        self.tf_timeout = tf_timeout
        self._registry: Optional[FrameRegistry] = None
        self._cond = threading.Condition()
        self._fence = rospy.Time(0)
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self._sub = rospy.Subscriber(registry_topic, FrameRegistry, self._on_registry, queue_size=10)

    def unregister(self) -> None:
        self._sub.unregister()

    def _on_registry(self, msg: FrameRegistry) -> None:
        with self._cond:
            if self._registry is None or msg.version >= self._registry.version:
                self._registry = msg
            self._cond.notify_all()

    def have_registry(self) -> bool:
        with self._cond:
            return self._registry is not None

    def wait_for_registry(self, timeout: float) -> None:
        with self._cond:
            if self._registry is None:
                self._cond.wait(timeout)

    def changing(self, call: Callable[[], T], what: str) -> T:
        """``call()`` (a service call that changes frames), then wait until the registry shows a
        newer version, and make later tf lookups of registry frames wait for the broadcast that
        carries it."""
        with self._cond:
            before = self._registry.version if self._registry is not None else 0
        response = call()
        deadline = time.monotonic() + FRAME_REGISTRY_WAIT
        with self._cond:
            while self._registry is None or self._registry.version <= before:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    rospy.logwarn_throttle(10.0, f"RosCore: the frame registry did not update after {what}")
                    break
                self._cond.wait(remaining)
            if self._registry is not None and self._registry.stamp > self._fence:
                self._fence = self._registry.stamp
        return response

    def registry_frames(self) -> Dict[str, str]:
        """Registry frame -> its parent frame (objects: the planning frame; attached objects: their
        link; custom frames: their parent), in the commander's own (unprefixed) names."""
        with self._cond:
            reg = self._registry
        if reg is None:
            return {}
        out = {n: reg.planning_frame for n in reg.objects}
        out.update(zip(reg.attached_objects, reg.attached_links, strict=False))
        out.update(zip(reg.custom_frames, reg.custom_parents, strict=False))
        return unprefixed_parents(out, self.frame_prefix)

    def transform(self, parent: str, child: str) -> Optional[np.ndarray]:
        """T_parent_child from tf2, at least as new as the changes made through this core; None
        when tf2 does not have it within tf_timeout. Names are the commander's own: its frames are
        looked up by their prefixed /tf names."""
        if self.frame_prefix:
            own = self.registry_frames()
            parent, child = tf_name(parent, own, self.frame_prefix), tf_name(child, own, self.frame_prefix)
        fence = self._fence
        deadline = time.monotonic() + self.tf_timeout
        while True:
            try:
                t = self.tf_buffer.lookup_transform(parent, child, rospy.Time(0))
                if t.header.stamp >= fence:
                    return matrix_from_transform(t.transform)
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                pass
            if time.monotonic() >= deadline or rospy.is_shutdown():
                return None
            time.sleep(0.005)

    def pose_in_planning(self, frame: str, q: np.ndarray, robot, links: Sequence[str]) -> Optional[np.ndarray]:
        """Pose of ``frame`` in the planning frame at the current state ``q``; None: ask the node.

        Robot frames: FK of ``q`` with ``robot`` (the RobotModel, or None: tf2 for links).
        Objects and custom frames hanging (through other such frames) from the planning frame:
        their transforms to their parents from tf2, composed. Frames carried by the robot
        (attached objects, custom frames on links): None (the node computes them)."""
        if frame == self.planning_frame:
            return np.eye(4)
        registry = self.registry_frames()
        if frame not in registry:
            if robot is not None:
                return robot.frame_pose(q, frame) if robot.has_frame(frame) else None
            return self.transform(self.planning_frame, frame) if frame in links else None
        chain = [frame]
        while chain[-1] in registry and len(chain) <= 64:
            chain.append(registry[chain[-1]])
        if chain[-1] != self.planning_frame:
            return None
        T_total = np.eye(4)
        for parent, child in reversed(list(zip(chain[1:], chain[:-1], strict=False))):
            T_rel = self.transform(parent, child)
            if T_rel is None:
                return None
            T_total = T_total @ T_rel
        return T_total
