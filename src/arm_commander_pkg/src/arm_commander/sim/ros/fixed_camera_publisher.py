"""The cell's fixed cameras in the driver node: sensor_msgs/Image + CameraInfo at a rate, and
each optical frame on /tf (static: parent frame -> optical frame, the nominal pose).

One thread per camera requests a frame every 1/rate s of ROS time (sim time under
/use_sim_time) while someone subscribes to its image or camera info, waits for the simulation
thread to render it (bounded), and publishes both stamped with the sim time of the render.
Topic names come from the driver's ``topics.fixed_camera_image`` / ``fixed_camera_info``
(``{camera}`` is replaced by the camera's name), the rate from ``fixed_camera_rate`` (0: each
camera's own rate from the cell description).
"""
from __future__ import annotations

import concurrent.futures
import threading
from typing import Callable, List

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CameraInfo, Image

from arm_commander.geometry.transforms import matrix_to_pose
from arm_commander.sim.fixed_cameras import FixedCameraSpec
from arm_commander.sim.ros import convert

__all__ = ["FixedCameraPublisher"]

# Wall seconds to wait for one render of the simulation thread.
RENDER_TIMEOUT = 10.0


class FixedCameraPublisher:
    """Publishes every fixed camera of a SimDriver (see the module docstring)."""

    def __init__(self, driver, topics, rate_override: float, stamp: Callable[[float], rospy.Time]):
        self.driver = driver
        self._stamp = stamp
        specs = driver.fixed_camera_specs()
        self.static_tf = tf2_ros.StaticTransformBroadcaster() if specs else None
        transforms: List[TransformStamped] = []
        self.publishers = {}
        for name, spec in specs.items():
            image = rospy.Publisher(topics.fixed_camera_image.replace("{camera}", name), Image, queue_size=2)
            info = rospy.Publisher(topics.fixed_camera_info.replace("{camera}", name), CameraInfo, queue_size=2)
            self.publishers[name] = (image, info)
            transforms.append(self._transform(spec))
            rate = rate_override or spec.rate
            if rate > 0:
                threading.Thread(target=self._loop, args=(name, rate), name=f"camera-{name}", daemon=True).start()
        if self.static_tf is not None:
            self.static_tf.sendTransform(transforms)

    @staticmethod
    def _transform(spec: FixedCameraSpec) -> TransformStamped:
        position, quaternion = matrix_to_pose(spec.pose_in_parent())
        t = TransformStamped()
        t.header.stamp = rospy.Time(0)
        t.header.frame_id = spec.parent
        t.child_frame_id = spec.optical_frame
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (float(v) for v in position)
        (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
         t.transform.rotation.w) = (float(v) for v in quaternion)
        return t

    def publish_once(self, name: str) -> bool:
        """Render and publish one frame of camera ``name`` (blocks up to RENDER_TIMEOUT)."""
        try:
            image = self.driver.capture_camera(name).result(timeout=RENDER_TIMEOUT)
        except concurrent.futures.TimeoutError:
            rospy.logwarn_throttle(10.0, f"sim_driver: camera {name}: no render within {RENDER_TIMEOUT} s")
            return False
        img, info = convert.image_msgs(self._stamp(image.time), image.frame, image)
        image_pub, info_pub = self.publishers[name]
        image_pub.publish(img)
        info_pub.publish(info)
        return True

    def _loop(self, name: str, rate: float) -> None:
        period = rospy.Duration.from_sec(1.0 / rate)
        image_pub, info_pub = self.publishers[name]
        next_time = rospy.Time.now()
        while not rospy.is_shutdown():
            try:
                rospy.sleep(max(rospy.Duration(0), next_time - rospy.Time.now()))
            except rospy.ROSInterruptException:
                return
            except rospy.ROSTimeMovedBackwardsException:
                next_time = rospy.Time.now()
                continue
            next_time = max(next_time + period, rospy.Time.now())
            if image_pub.get_num_connections() or info_pub.get_num_connections():
                try:
                    self.publish_once(name)
                except Exception as exc:  # noqa: BLE001 - a failed render is logged; the camera goes on
                    rospy.logerr_throttle(10.0, f"sim_driver: camera {name}: {exc}")
