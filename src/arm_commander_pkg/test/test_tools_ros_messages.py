"""The ROS edge of arm_commander.tools: the published tool functions returning genuine messages
(geometry_msgs, moveit_msgs from the workspace's message package, shape_msgs from Debian), and a
rotated-box constraint travelling in the commander's Move goal. No ROS master is needed."""
from __future__ import annotations

import inspect
import math

import pytest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose, PoseStamped, TransformStamped
from moveit_msgs.msg import Constraints, MoveItErrorCodes, OrientationConstraint, PositionConstraint

from arm_commander.api.constraints import PositionConstraintSpec
from arm_commander.api.moveit_constraints import specs_from_moveit
from arm_commander.api.poses import TargetError
from arm_commander.api.requests import MoveRequest
from arm_commander.ros.move_convert import goal_from_request, request_from_goal
from arm_commander.tools import moveit_tools, pose_tools
from arm_commander.tools.ros import moveit_tools as ros_moveit_tools
from arm_commander.tools.ros import pose_tools as ros_pose_tools
from arm_commander.tools.ros.messages import to_message


def test_ros_variants_keep_names_and_signatures_and_return_genuine_messages():
    for free, ros in ((pose_tools, ros_pose_tools), (moveit_tools, ros_moveit_tools)):
        for name in ros.__all__:
            if callable(getattr(ros, name)) and not isinstance(getattr(ros, name), type):
                assert inspect.signature(getattr(ros, name)) == inspect.signature(getattr(free, name)), name
    pose = ros_pose_tools.list_to_pose([0.1, 0.2, 0.3, 0.0, 0.0, math.pi / 2])
    assert type(pose) is Pose and pose.orientation.w == pytest.approx(math.sqrt(0.5))
    stamped = ros_pose_tools.list_to_pose_stamped([0.1, 0.2, 0.3, 0.0, 0.0, 0.0], "world")
    assert type(stamped) is PoseStamped and stamped.header.frame_id == "world"
    assert ros_pose_tools.pose_to_xyzq(stamped) == pytest.approx([0.1, 0.2, 0.3, 0, 0, 0, 1])
    ts = ros_pose_tools.pose_stamped_to_transform_stamped(stamped, "child")
    assert type(ts) is TransformStamped and ts.child_frame_id == "child"
    assert ros_moveit_tools.MOVEIT_ERROR_CODE_MAP == moveit_tools.MOVEIT_ERROR_CODE_MAP
    assert ros_moveit_tools.GOAL_STATUS_MAP == moveit_tools.GOAL_STATUS_MAP
    assert MoveItErrorCodes.SUCCESS == 1 and GoalStatus.ABORTED == 4


def test_genuine_constraints_serialise_and_convert_like_the_look_alikes():
    stamped = ros_pose_tools.list_to_pose_stamped([0.5, 0.2, 0.4, 0.0, 0.0, math.pi / 4], "world")
    box = ros_moveit_tools.create_position_constraint_on_link_orientation("tool0", stamped, [0.4, 0.06, 0.06])
    orient = ros_moveit_tools.create_path_orientation_constraint("tool0", stamped, 0.05, 0.05, 6.28)
    assert type(box) is PositionConstraint and type(orient) is OrientationConstraint
    msg = Constraints(position_constraints=[box], orientation_constraints=[orient])
    import io
    buf = io.BytesIO()
    msg.serialize(buf)                         # a genuine message end to end: it goes on the wire
    back = Constraints()
    back.deserialize(buf.getvalue())
    ours = [moveit_tools.create_position_constraint_on_link_orientation(
        "tool0", pose_tools.list_to_pose_stamped([0.5, 0.2, 0.4, 0.0, 0.0, math.pi / 4], "world"),
        [0.4, 0.06, 0.06])]
    assert specs_from_moveit(back)[0] == specs_from_moveit(ours[0])[0]
    assert specs_from_moveit(back)[1].tolerance == (0.05, 0.05, math.pi)
    assert to_message(ours[0]).constraint_region.primitive_poses[0] == box.constraint_region.primitive_poses[0]


def test_a_rotated_box_travels_in_the_move_goal():
    spec = PositionConstraintSpec((-0.2, -0.03, -0.03), (0.2, 0.03, 0.03), "world", "tool0",
                                  (0.5, 0.2, 0.4, 0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8)))
    request = MoveRequest.pose([0.5, 0.2, 0.4, 0, 0, 0], constraints=(spec,))
    goal = goal_from_request(request)
    assert len(goal.constraints.positions[0].box_pose) == 7
    [back] = request_from_goal(goal).constraints
    assert back.box_pose == pytest.approx(spec.box_pose) and back.minimum == spec.minimum
    axis_aligned = MoveRequest.pose([0.5, 0.2, 0.4, 0, 0, 0], constraints=(
        PositionConstraintSpec((0, 0, 0), (1, 1, 1)),))
    assert request_from_goal(goal_from_request(axis_aligned)).constraints[0].box_pose is None
    goal.constraints.positions[0].box_pose = [0.0] * 5
    with pytest.raises(TargetError, match=r"box_pose: expected \[\] or 7 numbers"):
        request_from_goal(goal)
