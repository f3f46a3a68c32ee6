#!/usr/bin/env python3
"""The conveyor's and the overhead camera's ROS interfaces in the sim driver (sim_conveyor.test).

Every wait is bounded in wall-clock time; assertions are about behaviour, never about speed.
"""
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from pickplace_pkg.msg import ConveyorState, DetectedObjects
from pickplace_pkg.srv import SetConveyorSpeed
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Float64

WALL_TIMEOUT = 60.0


def wait_for(predicate, what, timeout=WALL_TIMEOUT):
    end = time.monotonic() + timeout
    while time.monotonic() < end and not rospy.is_shutdown():
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


class Latest:
    def __init__(self, topic, msg_type):
        self.msg = None
        self.count = 0
        self._lock = threading.Lock()
        rospy.Subscriber(topic, msg_type, self._on, queue_size=2)

    def _on(self, msg):
        with self._lock:
            self.msg, self.count = msg, self.count + 1

    def get(self):
        with self._lock:
            return self.msg


class TestSimConveyor(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_sim_conveyor")
        cls.state = Latest("conveyor/state", ConveyorState)
        cls.truth = Latest("sim/object_truth", DetectedObjects)
        cls.image = Latest("overhead_camera/image_raw", Image)
        cls.info = Latest("overhead_camera/camera_info", CameraInfo)
        rospy.wait_for_service("conveyor/set_speed", timeout=WALL_TIMEOUT)
        cls.set_speed = rospy.ServiceProxy("conveyor/set_speed", SetConveyorSpeed)

    def test_1_state_and_truth_show_spawned_objects(self):
        wait_for(lambda: self.state.get() is not None and self.state.get().spawned >= 1, "a spawned object")
        state = self.state.get()
        self.assertAlmostEqual(state.speed, 0.1)
        self.assertTrue(state.running)
        wait_for(lambda: self.truth.get() is not None and self.truth.get().objects, "object truth")
        obj = self.truth.get().objects[0]
        self.assertEqual(self.truth.get().header.frame_id, "world")
        self.assertIn(obj.shape, ("box", "cylinder"))
        self.assertAlmostEqual(obj.pose.position.y, -0.75, delta=0.11)   # on the belt, top face up
        self.assertGreater(obj.pose.position.z, 0.55)

    def test_2_speed_by_service_and_topic(self):
        answer = self.set_speed(0.2)
        self.assertTrue(answer.success, answer.message)
        wait_for(lambda: abs(self.state.get().speed - 0.2) < 1e-9, "speed 0.2 in conveyor/state")
        refused = self.set_speed(0.5)
        self.assertFalse(refused.success)
        self.assertIn("0.3", refused.message)
        pub = rospy.Publisher("conveyor/speed_command", Float64, queue_size=1, latch=True)
        pub.publish(Float64(0.0))
        wait_for(lambda: not self.state.get().running and self.state.get().speed == 0.0, "the belt stopped")
        wait_for(lambda: self.truth.get() is not None and self.truth.get().objects, "object truth")
        vx = self.truth.get().objects[0].linear_velocity.x
        wait_for(lambda: abs(self.truth.get().objects[0].linear_velocity.x) < 1e-3,
                 f"objects at rest on the stopped belt (vx {vx})")

    def test_3_overhead_camera_image_info_and_frame(self):
        wait_for(lambda: self.image.get() is not None and self.info.get() is not None, "camera image and info")
        img, info = self.image.get(), self.info.get()
        self.assertEqual((img.width, img.height, img.encoding), (480, 360, "rgb8"))
        self.assertEqual(img.header.frame_id, "overhead_camera_optical_frame")
        self.assertEqual(info.header.frame_id, img.header.frame_id)
        self.assertGreater(info.K[0], 100.0)
        pixels = np.frombuffer(img.data, dtype=np.uint8).reshape(360, 480, 3)
        self.assertGreater((pixels.max(axis=-1) < 50).mean(), 0.2, "the dark belt fills part of the image")
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer)
        t = buffer.lookup_transform("world", "overhead_camera_optical_frame", rospy.Time(0),
                                    rospy.Duration(WALL_TIMEOUT))
        self.assertAlmostEqual(t.transform.translation.x, -1.2, places=6)
        self.assertAlmostEqual(t.transform.translation.z, 1.55, places=6)
        self.assertAlmostEqual(abs(t.transform.rotation.x), 1.0, places=6)   # looking down


if __name__ == "__main__":
    rostest.rosrun("pickplace_pkg", "rostest_sim_conveyor", TestSimConveyor)
