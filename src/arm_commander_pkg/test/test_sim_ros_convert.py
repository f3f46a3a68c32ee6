"""Message conversions of the driver's ROS edge (no master needed)."""
import math

import numpy as np
import rospy
from arm_commander_pkg.msg import FollowJointTrajectoryGoal, JointTolerance, RobotStatus
from sensor_msgs.msg import Range
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from arm_commander.sim.camera import PinholeModel
from arm_commander.sim.driver import CapturedImage, DriverStatus
from arm_commander.sim.ros import convert
from arm_commander.sim.safety import SafetyMode


def test_trajectory_and_goal_from_messages():
    traj = JointTrajectory(joint_names=["a", "b"])
    traj.points = [JointTrajectoryPoint(positions=[0.0, 1.0], velocities=[0.1, 0.2],
                                        time_from_start=rospy.Duration(1, 500000000))]
    zero = convert.trajectory_from_msg(traj, lambda stamp: None if stamp.is_zero() else stamp.to_sec())
    assert zero.start_time is None and zero.joint_names == ("a", "b")
    assert zero.points[0].time_from_start == 1.5 and zero.points[0].accelerations == ()
    traj.header.stamp = rospy.Time(12, 250000000)
    goal = FollowJointTrajectoryGoal(trajectory=traj, goal_time_tolerance=rospy.Duration(0, 200000000),
                                     path_tolerance=[JointTolerance(name="a", position=0.1)])
    converted = convert.goal_from_msg(goal, lambda stamp: stamp.to_sec())
    assert converted.trajectory.start_time == 12.25
    assert converted.goal_time_tolerance == 0.2
    assert converted.path_tolerance[0].name == "a" and converted.path_tolerance[0].position == 0.1


def test_range_message_follows_rep_117():
    msg = convert.range_msg(rospy.Time(1), "range_finder_frame", math.inf, 0.02, 2.0, 0.01)
    assert msg.range == math.inf and msg.radiation_type == Range.INFRARED and msg.max_range == 2.0
    assert convert.range_msg(rospy.Time(1), "f", -math.inf, 0.02, 2.0, 0.01).range == -math.inf


def test_image_and_camera_info():
    model = PinholeModel(64, 48, 60.0, 0.01, 5.0)
    rgb = np.random.default_rng(0).integers(0, 255, size=(48, 64, 3), dtype=np.uint8)
    img, info = convert.image_msgs(rospy.Time(3), "camera_optical_frame", CapturedImage(3.0, rgb, model, "x"))
    assert (img.width, img.height, img.encoding, img.step) == (64, 48, "rgb8", 192)
    assert np.array_equal(np.frombuffer(img.data, np.uint8).reshape(48, 64, 3), rgb)
    assert list(info.K) == list(model.K()) and list(info.P) == list(model.P())
    assert info.header.frame_id == "camera_optical_frame" and info.distortion_model == "plumb_bob"


def test_status_message():
    msg = convert.status_msg(rospy.Time(2), DriverStatus(SafetyMode.PROTECTIVE_STOP, "contact: x touched y", True))
    assert msg.mode == RobotStatus.PROTECTIVE_STOP and msg.mode_name == "PROTECTIVE_STOP"
    assert msg.message == "contact: x touched y" and msg.moving
