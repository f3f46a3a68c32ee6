"""Conversions between ROS messages and the driver core's types (ROS edge of arm_commander.sim)."""
from __future__ import annotations

import math
from typing import Callable, Optional, Sequence

import numpy as np
import rospy
from arm_commander_pkg.msg import FollowJointTrajectoryFeedback, RobotStatus
from sensor_msgs.msg import CameraInfo, Image, JointState, Range
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from arm_commander.sim.listener import CapturedImage, DriverStatus, Feedback
from arm_commander.sim.trajectory import JointTolerance, TrajectoryCommand, TrajectoryGoal, TrajectoryPoint
from arm_commander.sim.world import JointMeasurement

# Maps a ROS header stamp to sim time, or None for a zero stamp ("now").
StampToSim = Callable[[rospy.Time], Optional[float]]


def trajectory_from_msg(msg: JointTrajectory, stamp_to_sim: StampToSim) -> TrajectoryCommand:
    """TrajectoryCommand of a trajectory_msgs/JointTrajectory (no checks: see validation)."""
    points = tuple(
        TrajectoryPoint(p.time_from_start.to_sec(), tuple(p.positions), tuple(p.velocities),
                        tuple(p.accelerations))
        for p in msg.points)
    return TrajectoryCommand(tuple(msg.joint_names), points, stamp_to_sim(msg.header.stamp))


def goal_from_msg(goal, stamp_to_sim: StampToSim) -> TrajectoryGoal:
    """TrajectoryGoal of a FollowJointTrajectoryGoal."""
    def tolerances(entries) -> tuple:
        return tuple(JointTolerance(t.name, t.position, t.velocity, t.acceleration) for t in entries)

    return TrajectoryGoal(trajectory_from_msg(goal.trajectory, stamp_to_sim),
                          tolerances(goal.path_tolerance), tolerances(goal.goal_tolerance),
                          goal.goal_time_tolerance.to_sec())


def joint_state_msg(stamp: rospy.Time, names: Sequence[str], m: JointMeasurement) -> JointState:
    """sensor_msgs/JointState with measured positions, velocities and efforts."""
    return fill_joint_state(JointState(), stamp, names, m)


def fill_joint_state(msg: JointState, stamp: rospy.Time, names: Sequence[str], m: JointMeasurement) -> JointState:
    """`msg` (a JointState, reused by the driver node) set to the measurement; returned. The
    names list is replaced only when they differ (they never do in the driver)."""
    msg.header.stamp = stamp
    if len(msg.name) != len(names) or tuple(msg.name) != tuple(names):
        msg.name = list(names)
    msg.position = m.position.tolist()
    msg.velocity = m.velocity.tolist()
    msg.effort = m.effort.tolist()
    return msg


def range_msg(stamp: rospy.Time, frame: str, distance: float, min_range: float, max_range: float,
              field_of_view: float) -> Range:
    """sensor_msgs/Range of an infrared (laser) range finder; +-inf per REP 117."""
    msg = Range()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    msg.radiation_type = Range.INFRARED
    msg.field_of_view = field_of_view
    msg.min_range = min_range
    msg.max_range = max_range
    msg.range = distance if math.isfinite(distance) else math.copysign(math.inf, distance)
    return msg


def status_msg(stamp: rospy.Time, status: DriverStatus) -> RobotStatus:
    """arm_commander_pkg/RobotStatus of the driver's status."""
    msg = RobotStatus()
    msg.header.stamp = stamp
    msg.mode = int(status.mode)
    msg.mode_name = status.mode.name
    msg.message = status.message
    msg.moving = status.moving
    return msg


def _point(positions, velocities=None, accelerations=None, time_from_start: float = 0.0) -> JointTrajectoryPoint:
    p = JointTrajectoryPoint()
    p.positions = list(np.asarray(positions, float))
    if velocities is not None:
        p.velocities = list(np.asarray(velocities, float))
    if accelerations is not None:
        p.accelerations = list(np.asarray(accelerations, float))
    p.time_from_start = rospy.Duration.from_sec(max(0.0, time_from_start))
    return p


def feedback_msg(stamp: rospy.Time, fb: Feedback, msg_type=FollowJointTrajectoryFeedback):
    """FollowJointTrajectoryFeedback (`msg_type`: ours or control_msgs'): desired, actual and
    error (desired - actual); time_from_start is trajectory time (scaled by the speed slider)."""
    msg = msg_type()
    msg.header.stamp = stamp
    msg.joint_names = list(fb.joint_names)
    q, v, a = fb.desired
    msg.desired = _point(q, v, a, fb.time_from_start)
    msg.actual = _point(fb.actual_position, fb.actual_velocity, None, fb.time_from_start)
    msg.error = _point(q - fb.actual_position, v - fb.actual_velocity, None, fb.time_from_start)
    return msg


def image_msgs(stamp: rospy.Time, frame_id: str, image: CapturedImage):
    """(sensor_msgs/Image rgb8, sensor_msgs/CameraInfo) of a captured frame."""
    m = image.model
    img = Image()
    img.header.stamp = stamp
    img.header.frame_id = frame_id
    img.height, img.width = image.rgb.shape[:2]
    img.encoding = "rgb8"
    img.is_bigendian = 0
    img.step = 3 * img.width
    img.data = np.ascontiguousarray(image.rgb).tobytes()
    info = CameraInfo()
    info.header = img.header
    info.width, info.height = m.width, m.height
    info.distortion_model = "plumb_bob"
    info.D = [0.0] * 5
    info.K = list(m.K())
    info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    info.P = list(m.P())
    return img, info
