"""The factory the generic task server (task_trees_pkg/task_server) calls to serve CGRAS:

    factory:=cgras.ros.task_factory:build_cgras_task_manager

``build_cgras_task_manager(arm_commander, **factory_args)`` wires the ROS-free CGRAS tree
(`cgras.tree.build_cgras_manager`) to the ROS edge of this process:

* the camera: `cgras.ros.camera.RosCamera` over the driver's CaptureImage service and tf2;
* the range finder: `cgras.ros.range_listener.RangeListener` writing the manager's blackboard key;
* the calibration result: a latched cgras_pkg/TankCalibration topic (`calibration_topic`)
  carrying the scene's current tank pose (T_world_tank, its source) and the latest result (tags
  used and detected with their corners, reprojection error, the calibration image's path;
  `cgras.calibration_report`), re-published whenever a calibration produces a new result
  (polled in a rospy timer thread, never in a tick).

Why the generic server and not a CGRAS node: the server already owns the Task action, status,
introspection and shutdown; what CGRAS adds is only the wiring above, which is exactly what a
factory is for. Every name comes from the factory arguments (launch/cgras.launch sets them);
relative names resolve in the server node's namespace.
"""
from __future__ import annotations

import os
import tempfile
import threading
from typing import Any, Optional

import rospy
from cgras_pkg.msg import TankCalibration

from cgras.calibration_report import calibration_record
from cgras.ros.calibration_msg import calibration_message
from cgras.ros.camera import RosCamera
from cgras.ros.range_listener import RangeListener
from cgras.scene import DEFAULT_SCENE_PATH, CGRASSceneModel
from cgras.tree import build_cgras_manager
from task_trees.manager.task_manager import TaskManager

__all__ = ["build_cgras_task_manager", "CalibrationPublisher"]


class CalibrationPublisher:
    """Publishes the TankCalibration of `calibration_record(scene, latest result)` latched on
    `topic` at start and after each new result."""

    def __init__(self, manager: TaskManager, topic: str, period: float = 0.5) -> None:
        self.scene = manager.scene
        self.context = manager.cgras.context
        self._pub = rospy.Publisher(topic, TankCalibration, queue_size=1, latch=True)
        self._last: Any = object()
        self._lock = threading.Lock()
        self._publish(None)
        self._timer = rospy.Timer(rospy.Duration.from_sec(period), self._poll, reset=True)  # survives a clock jump

    def _poll(self, _event: Any) -> None:
        result = self.context.calibration()
        with self._lock:
            if result is self._last:
                return
            self._last = result
        self._publish(result)

    def _publish(self, result: Any) -> None:
        self._pub.publish(calibration_message(calibration_record(self.scene, result)))

    def shutdown(self) -> None:
        self._timer.shutdown()


def build_cgras_task_manager(arm_commander: Any, *, scene_config: str = "", output_dir: str = "",
                             name: str = "cgras", tick_rate_hz: float = 50.0, initial_pose: Optional[str] = "stow",
                             idle_timeout: Optional[float] = None, require_calibration: bool = True,
                             capture_service: str = "sim/camera/capture", range_topic: str = "sim/range_finder",
                             calibration_topic: str = "tank_calibration", world_frame: str = "",
                             camera_service_timeout: float = 5.0, camera_tf_timeout: float = 2.0) -> TaskManager:
    """The CGRAS TaskManager (unstarted) with its ROS sensors (see the module docstring).

    scene_config: CGRAS scene YAML ('' = config/cgras_scene.yaml). output_dir: where images go
    ('' = <tmp>/cgras_images). world_frame: frame of camera poses ('' = the commander's world
    reference frame). The other names are topics/services resolved in the node's namespace.
    Must be called after rospy.init_node (the generic task server does)."""
    scene = CGRASSceneModel.load(scene_config or DEFAULT_SCENE_PATH)
    output_dir = output_dir or os.path.join(tempfile.gettempdir(), "cgras_images")
    os.makedirs(output_dir, exist_ok=True)
    world = world_frame or arm_commander.get_world_reference_frame()
    tf_buffer = getattr(getattr(arm_commander, "core", None), "tf_buffer", None)
    camera = RosCamera(capture_service, world_frame=world, tf_buffer=tf_buffer,
                       service_timeout=camera_service_timeout, tf_timeout=camera_tf_timeout)
    manager = build_cgras_manager(arm_commander, camera, scene, output_dir, name=name, tick_rate_hz=tick_rate_hz,
                                  initial_pose=initial_pose or None, idle_timeout=idle_timeout,
                                  require_calibration=require_calibration)
    ranges = RangeListener(range_topic, manager.namespace)
    calibration = CalibrationPublisher(manager, calibration_topic)
    manager.ros_edge = {"camera": camera, "range_listener": ranges, "calibration": calibration}

    def close() -> None:
        calibration.shutdown()
        ranges.shutdown()
        camera.shutdown()
    rospy.on_shutdown(close)
    rospy.loginfo(f"cgras: task manager {name!r} over {scene.source}; camera {camera.service} (poses in "
                  f"{world!r}), range finder {ranges.topic}, calibration on "
                  f"{rospy.resolve_name(calibration_topic)}, images in {output_dir}")
    return manager
