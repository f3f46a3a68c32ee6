"""The commander node's message conversions (arm_commander.ros.convert) on the kernel checks:
poses, transforms and quaternions of messages, and joint vectors named in messages. No ROS master."""
import math

import numpy as np
import pytest
from geometry_msgs.msg import Point, Pose, Quaternion, Transform, Vector3

from arm_commander.geometry import transforms as tf
from arm_commander.planning.errors import InvalidInputError
from arm_commander.ros.convert import (
    joint_vector,
    matrix_from_pose,
    matrix_from_transform,
    pose_from_matrix,
    quaternion_from_msg,
    transform_from_matrix,
)

T = tf.xyzrpy_to_matrix([0.4, -0.1, 0.9, 0.2, -0.3, 1.1])


def test_poses_and_transforms_round_trip():
    assert np.allclose(matrix_from_pose(pose_from_matrix(T)), T, atol=1e-12)
    assert np.allclose(matrix_from_transform(transform_from_matrix(T)), T, atol=1e-12)


@pytest.mark.parametrize("msg, needle", [
    (Pose(position=Point(0.0, math.nan, 0.0), orientation=Quaternion(0, 0, 0, 1)), "pose.position.y"),
    (Pose(position=Point(0.0, 0.0, 0.0), orientation=Quaternion(0, 0, 0, 0)), "unit length"),
    (Pose(position=Point(0.0, 0.0, 0.0), orientation=Quaternion(0, 0, 0, 1.01)), "unit length"),
])
def test_bad_pose_messages_name_the_field(msg, needle):
    with pytest.raises(InvalidInputError, match=needle):
        matrix_from_pose(msg)


def test_bad_transform_and_quaternion_messages_name_the_field():
    with pytest.raises(InvalidInputError, match="transform.translation"):
        matrix_from_transform(Transform(translation=Vector3(math.inf, 0, 0), rotation=Quaternion(0, 0, 0, 1)))
    with pytest.raises(InvalidInputError, match="orientation"):
        quaternion_from_msg(Quaternion(math.nan, 0, 0, 1))
    assert np.allclose(quaternion_from_msg(Quaternion(0, 0, 0, 1.0005)), [0, 0, 0, 1])


def test_joint_vectors_are_reordered_and_refuse_unknown_repeated_and_missing_joints():
    order = ("a", "b", "c")
    assert joint_vector(["c", "a", "b"], [3.0, 1.0, 2.0], order).tolist() == [1.0, 2.0, 3.0]
    for names, values, needle in [(["a", "a", "b"], [1.0, 2.0, 3.0], "more than once"),
                                  (["a", "b", "x"], [1.0, 2.0, 3.0], "'x'"),
                                  (["a", "b"], [1.0, 2.0], "missing joint"),
                                  (["a", "b"], [1.0], "1 values for 2"),
                                  (["a", "b", "c"], [1.0, math.nan, 3.0], "finite")]:
        with pytest.raises(InvalidInputError, match=needle):
            joint_vector(names, values, order)
