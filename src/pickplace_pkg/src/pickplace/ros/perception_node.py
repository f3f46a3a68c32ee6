"""The perception node (`rosrun pickplace_pkg perception`): objects on the belt from an overhead
camera, as `pickplace_pkg/DetectedObjects` and one moving TF frame per object.

Subscribes ``~image_topic`` (sensor_msgs/Image, rgb8 or bgr8) and ``~camera_info_topic``
(sensor_msgs/CameraInfo: K), reads the camera's pose (the image's frame_id, or ``~camera_frame``)
in the belt's frame from /tf at the image's stamp, and publishes on ``~objects_topic`` every
tracked object (`pickplace.perception`) with a TF frame ``<~frame_prefix><id>`` (its top face
centre, x along its long side) at the image's stamp. With ``~conveyor_state_topic``
(pickplace_pkg/ConveyorState) the belt's speed moves the tracks that have left the camera's view.

Configuration: ``~cell_config`` (the cell YAML: belt and object kinds) with ``~cell_arg`` (robot
name, the cell's default otherwise) and ``~config`` (tuning YAML); or ``~config`` alone as a full
perception YAML (pickplace/perception/config.py). The callbacks only store the latest message;
one worker thread processes the newest image (older ones are dropped, counted), so no callback
ever waits. The tf lookup is polled for at most ``~tf_timeout`` wall seconds.
"""
from __future__ import annotations

import sys
import threading
import time
from typing import Any, Optional, Tuple

import numpy as np
import rospy
import tf2_ros
from pickplace_pkg.msg import ConveyorState, DetectedObject, DetectedObjects
from sensor_msgs.msg import CameraInfo, Image

from arm_commander.geometry import transforms as tf
from arm_commander.ros.convert import matrix_from_transform, pose_from_matrix, transform_stamped
from arm_commander.validation.config_loader import ConfigError
from pickplace.perception import Perception, PerceptionConfig, TrackedObject, load_perception_config
from pickplace.perception.from_cell import perception_config_for_cell

__all__ = ["PerceptionNode", "image_rgb", "main"]

WARN_PERIOD = 10.0


def image_rgb(msg: Image) -> np.ndarray:
    """(H, W, 3) uint8 RGB view of an rgb8 / bgr8 Image (ValueError for anything else)."""
    if msg.encoding not in ("rgb8", "bgr8"):
        raise ValueError(f"image encoding {msg.encoding!r} is not rgb8 or bgr8")
    buf = np.frombuffer(msg.data, dtype=np.uint8)
    if msg.step < 3 * msg.width or buf.size != msg.step * msg.height:
        raise ValueError(f"image {msg.width}x{msg.height} with step {msg.step} has {buf.size} bytes")
    rows = buf.reshape(msg.height, msg.step)[:, :3 * msg.width].reshape(msg.height, msg.width, 3)
    return rows if msg.encoding == "rgb8" else rows[:, :, ::-1]


def load_config() -> PerceptionConfig:
    """The node's PerceptionConfig from its private params (ConfigError naming the file/key)."""
    tuning = str(rospy.get_param("~config", "")) or None
    cell = str(rospy.get_param("~cell_config", ""))
    if cell:
        return perception_config_for_cell(cell, str(rospy.get_param("~cell_arg", "")) or None, tuning)
    if tuning is None:
        raise ConfigError("neither ~cell_config nor ~config is set: the node does not know where the belt is")
    return load_perception_config(tuning)


class PerceptionNode:
    """The node (see the module docstring)."""

    def __init__(self, config: PerceptionConfig) -> None:
        self.perception = Perception(config)
        self.frame = config.detector.belt.frame
        self.prefix = str(rospy.get_param("~frame_prefix", "object_"))
        self.camera_frame = str(rospy.get_param("~camera_frame", ""))
        self.tf_timeout = float(rospy.get_param("~tf_timeout", 0.5))
        self.publish_tf = bool(rospy.get_param("~publish_tf", True))
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._image: Optional[Image] = None
        self._K: Optional[np.ndarray] = None
        self._speed: Optional[Tuple[float, Optional[float]]] = None   # (m/s, since [s])
        self.dropped = 0
        self._tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer)
        self._broadcaster = tf2_ros.TransformBroadcaster()
        self._pub = rospy.Publisher(str(rospy.get_param("~objects_topic", "objects")), DetectedObjects,
                                    queue_size=5)
        self._subs = [
            rospy.Subscriber(str(rospy.get_param("~image_topic", "overhead_camera/image_raw")), Image,
                             self._on_image, queue_size=1, buff_size=2 ** 24),
            rospy.Subscriber(str(rospy.get_param("~camera_info_topic", "overhead_camera/camera_info")),
                             CameraInfo, self._on_info, queue_size=1)]
        conveyor = str(rospy.get_param("~conveyor_state_topic", ""))
        if conveyor:
            self._subs.append(rospy.Subscriber(conveyor, ConveyorState, self._on_conveyor, queue_size=1))
        self._worker = threading.Thread(target=self._run, name="perception_worker", daemon=True)
        self._worker.start()

    # ------------------------------------------------------------------ callbacks: store only
    def _on_image(self, msg: Image) -> None:
        with self._lock:
            if self._image is not None:
                self.dropped += 1
            self._image = msg
        self._wake.set()

    def _on_info(self, msg: CameraInfo) -> None:
        K = np.asarray(msg.K, dtype=float).reshape(3, 3)
        with self._lock:
            self._K = K

    def _on_conveyor(self, msg: Any) -> None:
        stamp = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else None
        with self._lock:
            self._speed = (float(msg.speed) if msg.running else 0.0, stamp)

    # ------------------------------------------------------------------ worker
    def _run(self) -> None:
        while not rospy.is_shutdown():
            if not self._wake.wait(timeout=0.2):
                continue
            self._wake.clear()
            with self._lock:
                msg, K, speed, self._image = self._image, self._K, self._speed, None
            if msg is None:
                continue
            if K is None:
                rospy.logwarn_throttle(WARN_PERIOD, "perception: no camera_info yet; image skipped")
                continue
            try:
                self._process(msg, K, speed)
            except (ValueError, ConfigError, tf2_ros.TransformException) as exc:
                rospy.logwarn_throttle(WARN_PERIOD, f"perception: image at t = {msg.header.stamp.to_sec():.3f} "
                                       f"skipped: {exc}")
            except Exception as exc:  # noqa: BLE001 - the worker must outlive one bad frame
                rospy.logerr_throttle(WARN_PERIOD, f"perception: frame failed: {type(exc).__name__}: {exc}")

    def _camera_pose(self, frame_id: str, stamp: rospy.Time) -> np.ndarray:
        deadline = time.monotonic() + self.tf_timeout
        while True:
            try:
                return matrix_from_transform(self._tf_buffer.lookup_transform(self.frame, frame_id, stamp).transform)
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as exc:
                if time.monotonic() >= deadline or rospy.is_shutdown():
                    raise ValueError(f"no transform {self.frame} <- {frame_id} within {self.tf_timeout:g} s: "
                                     f"{exc}") from None
            time.sleep(0.01)

    def _process(self, msg: Image, K: np.ndarray, speed: Optional[Tuple[float, Optional[float]]]) -> None:
        rgb = image_rgb(msg)
        T = self._camera_pose(self.camera_frame or msg.header.frame_id, msg.header.stamp)
        if speed is not None:
            self.perception.set_belt_speed(*speed)
        result = self.perception.process(rgb, K, T, msg.header.stamp.to_sec())
        out = DetectedObjects()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self.frame
        out.objects = [self._object_msg(o, msg.header.stamp) for o in result.objects]
        self._pub.publish(out)
        if self.publish_tf and result.objects:
            self._broadcaster.sendTransform([
                transform_stamped(_pose(o), self.frame, f"{self.prefix}{o.id}", msg.header.stamp)
                for o in result.objects])
        if self.perception.frames % 100 == 0:
            p = self.perception
            rospy.loginfo(f"perception: {p.frames} frames, {1000 * p.mean_seconds:.1f} ms mean "
                          f"({1000 * p.mean_cpu_seconds:.1f} ms CPU), {1000 * p.max_seconds:.1f} ms max, "
                          f"{self.dropped} images dropped")

    def _object_msg(self, o: TrackedObject, stamp: rospy.Time) -> DetectedObject:
        m = DetectedObject()
        m.header.stamp = stamp
        m.header.frame_id = self.frame
        m.id = o.id
        m.child_frame_id = f"{self.prefix}{o.id}"
        m.pose = pose_from_matrix(_pose(o))
        m.linear_velocity.x, m.linear_velocity.y, m.linear_velocity.z = o.velocity
        m.yaw_rate = o.yaw_rate
        m.size.x, m.size.y, m.size.z = o.size
        m.shape = o.shape
        m.colour = o.colour
        m.confidence = o.confidence
        m.observations = o.observations
        return m


def _pose(o: TrackedObject) -> np.ndarray:
    return tf.make_transform(o.position, tf.rotation_z(o.yaw))


def main() -> int:
    """Entry point of nodes/perception."""
    rospy.init_node("perception")
    try:
        node = PerceptionNode(load_config())
    except (ConfigError, ValueError) as exc:
        rospy.logfatal(f"perception cannot start: {exc}")
        return 1
    rospy.spin()
    rospy.loginfo(f"perception: {node.perception.frames} frames, {1000 * node.perception.mean_seconds:.1f} ms mean")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
