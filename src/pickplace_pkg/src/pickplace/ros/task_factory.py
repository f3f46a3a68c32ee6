"""The factory the generic task server (task_trees_pkg/task_server) calls to serve pick-and-place:

    factory:=pickplace.ros.task_factory:build_pickplace_task_manager

``build_pickplace_task_manager(arm_commander, **factory_args)`` wires the ROS-free tree
(`pickplace.tree.build_pickplace_manager`) to the ROS edge of this process:

* the objects: `RosObjectSource` over the perception node's pickplace_pkg/DetectedObjects topic
  (the newest message as a `pickplace.targets.Observation`, poses and velocities in the world
  frame; the tree's frame feeder turns them into the commander's moving frames);
* the belt: `RosBeltSource` over the conveyor's pickplace_pkg/ConveyorState topic (its speed;
  unknown when the state is older than ``belt_stale_after`` s, then the tree uses the objects'
  own velocities);
* the report: a latched pickplace_pkg/PickReport topic (``report_topic``) with the record of
  every object (detected, picked, placed, missed and why, grasp attempts, tracking error at
  grasp) and the totals (`pickplace.pick_report.pick_report`), re-published on every change
  (task_trees.ros.latched_report, a timer, never a tick).

The callbacks only store the newest message; the tree reads it in its own threads. Every name
comes from the factory arguments (launch/pickplace.launch sets them); relative names resolve in
the server node's namespace.
"""
from __future__ import annotations

import threading
from typing import Any, Dict, Optional

import rospy
from pickplace_pkg.msg import ConveyorState, DetectedObjects, PickReport

from arm_commander.geometry import transforms as tf
from pickplace.pick_report import pick_report
from pickplace.ros.report_msg import report_message
from pickplace.targets import Observation, ObservedObject
from pickplace.tree import build_pickplace_manager
from task_trees.manager.task_manager import TaskManager
from task_trees.ros.latched_report import LatchedReportPublisher

__all__ = ["build_pickplace_task_manager", "RosObjectSource", "RosBeltSource", "observation_from_msg",
           "report_of"]


def observation_from_msg(msg: Any) -> Observation:
    """A DetectedObjects message as the tree's Observation (yaw about z from each pose)."""
    objects = []
    for obj in msg.objects:
        p, q, v, s = obj.pose.position, obj.pose.orientation, obj.linear_velocity, obj.size
        yaw = float(tf.quaternion_to_rpy([q.x, q.y, q.z, q.w])[2])
        objects.append(ObservedObject(int(obj.id), (p.x, p.y, p.z), yaw, (v.x, v.y, v.z), (s.x, s.y, s.z),
                                      shape=obj.shape or "box", colour=obj.colour))
    return Observation(msg.header.stamp.to_sec(), tuple(objects))


class RosObjectSource:
    """The perception node's newest DetectedObjects as an `ObjectSource`. Messages in another
    frame than ``world_frame`` are dropped (and said so, throttled): the tree plans in world."""

    def __init__(self, topic: str, world_frame: str) -> None:
        self.topic = rospy.resolve_name(topic)
        self.world_frame = world_frame
        self._lock = threading.Lock()
        self._latest: Optional[Observation] = None
        self._sub = rospy.Subscriber(topic, DetectedObjects, self._on_objects, queue_size=2)

    def _on_objects(self, msg: Any) -> None:
        frame = msg.header.frame_id.lstrip("/")
        if frame and frame != self.world_frame:
            rospy.logwarn_throttle(10.0, f"pickplace: {self.topic} is in frame {frame!r}, not "
                                   f"{self.world_frame!r}: ignored")
            return
        observation = observation_from_msg(msg)
        with self._lock:
            self._latest = observation

    def latest(self) -> Optional[Observation]:
        with self._lock:
            return self._latest

    def shutdown(self) -> None:
        self._sub.unregister()


class RosBeltSource:
    """The conveyor's ConveyorState as a `BeltSource`: its speed (0 when not running), None before
    the first message or when the newest is older than ``stale_after`` s of ROS time."""

    def __init__(self, topic: str, stale_after: float = 2.0) -> None:
        self.topic = rospy.resolve_name(topic)
        self.stale_after = stale_after
        self._lock = threading.Lock()
        self._latest: Any = None
        self._received = 0.0
        self._sub = rospy.Subscriber(topic, ConveyorState, self._on_state, queue_size=2)

    def _on_state(self, msg: Any) -> None:
        with self._lock:
            self._latest, self._received = msg, rospy.get_time()

    def belt_speed(self) -> Optional[float]:
        with self._lock:
            msg, received = self._latest, self._received
        if msg is None or abs(rospy.get_time() - received) > self.stale_after:
            return None
        return float(msg.speed) if msg.running else 0.0

    def shutdown(self) -> None:
        self._sub.unregister()


def report_of(manager: Any) -> Dict[str, Any]:
    """The report topic's content: every object's record and the totals."""
    return pick_report(manager.book.records())


def build_pickplace_task_manager(arm_commander: Any, *, scene_config: str = "", robot: str = "",
                                 name: str = "pickplace", tick_rate_hz: float = 50.0,
                                 objects_topic: str = "objects", conveyor_state_topic: str = "conveyor/state",
                                 report_topic: str = "pick_report", report_period: float = 0.5,
                                 belt_stale_after: float = 2.0, frame_period: float = 0.05,
                                 world_frame: str = "") -> TaskManager:
    """The pick-and-place TaskManager (unstarted) with its ROS sensors (see the module docstring).

    scene_config: the task scene YAML ('' = config/pickplace_scene.yaml); robot: the scene's
    per-robot overrides to apply ('' = none); world_frame: the frame objects must be given in
    ('' = the commander's world reference frame). Must be called after rospy.init_node (the
    generic task server does)."""
    world = world_frame or arm_commander.get_world_reference_frame()
    objects = RosObjectSource(objects_topic, world)
    belt = RosBeltSource(conveyor_state_topic, belt_stale_after)
    manager = build_pickplace_manager(arm_commander, objects, belt, scene_config or None, clock=rospy.get_time,
                                      robot=robot or None, name=name, tick_rate_hz=tick_rate_hz,
                                      frame_period=frame_period)
    report = LatchedReportPublisher(report_topic, PickReport, lambda: report_of(manager), report_message,
                                    period=report_period)
    manager.ros_edge = {"objects": objects, "belt": belt, "report": report}

    def close() -> None:
        report.shutdown()
        belt.shutdown()
        objects.shutdown()
    rospy.on_shutdown(close)
    rospy.loginfo(f"pickplace: task manager {name!r} (robot {robot or 'default'}); objects on {objects.topic} "
                  f"(in {world!r}), belt on {belt.topic}, report on {report.topic}")
    return manager
