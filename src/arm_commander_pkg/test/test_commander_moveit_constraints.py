"""moveit_msgs-style path constraints on a real plan (in-process core, UR10, OMPL, PyBullet sim):
a rotated-box position constraint built by the published ``create_position_constraint_on_link_orientation``
keeps every state of the executed path inside the rotated box; the same box unrotated refuses
the goal, so the rotation is what the planner enforced. Genuine moveit_msgs (the workspace's
message package) are accepted the same way as the look-alikes."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.poses import Header, PoseStamped
from arm_commander.api.requests import MoveRequest
from arm_commander.geometry import transforms as tf
from arm_commander.inprocess.core import InProcessCore
from arm_commander.moves.pipeline import MoveRun
from arm_commander.tools import moveit_tools, pose_tools

YAW = math.pi / 4
STEP = 0.15           # the goal is STEP along x and along y from the start: along the rotated box's long axis
ACROSS = 0.08         # the box's side across that axis [m]


@pytest.fixture(scope="module")
def commander():
    core = InProcessCore(cell=None, real_time_factor=5.0, planning_backend="local")
    yield GeneralCommander(core)
    core.shutdown()


def _box(start_xyz):
    """The published builder's rotated box: centred between start and goal, long axis along the
    diagonal (yaw 45 deg in the planning frame), ACROSS wide and high."""
    centre = [start_xyz[0] + STEP / 2, start_xyz[1] + STEP / 2, start_xyz[2]]
    length = STEP * math.sqrt(2) + 0.1
    return centre, [length, ACROSS, ACROSS]


def _inside_rotated_box(commander, positions, centre, dims, margin):
    robot = commander.core.move_group.robot
    T_box = tf.xyzrpy_to_matrix([*centre, 0, 0, YAW])
    inv = tf.invert_transform(T_box)
    worst = 0.0
    for q in positions:
        p = robot.frame_pose(np.asarray(q), commander.get_end_effector_link())[:3, 3]
        local = inv[:3, :3] @ p + inv[:3, 3]
        excess = np.abs(local) - np.asarray(dims) / 2.0
        worst = max(worst, float(np.max(excess)))
    return worst <= margin, worst


def _unrotated_excursion(commander, positions, centre, dims):
    robot = commander.core.move_group.robot
    worst = 0.0
    for q in positions:
        p = robot.frame_pose(np.asarray(q), commander.get_end_effector_link())[:3, 3]
        worst = max(worst, float(np.max(np.abs(p - np.asarray(centre)) - np.asarray(dims) / 2.0)))
    return worst <= 0.0, worst


def test_a_path_constrained_to_a_rotated_box_stays_inside_it(commander):
    start = commander.pose_in_frame()
    frame = start.header.frame_id
    xyzrpy = pose_tools.pose_to_xyzrpy(start)
    centre, dims = _box(xyzrpy)
    box_pose = PoseStamped(Header(frame), pose_tools.list_to_pose([*centre, 0.0, 0.0, YAW]))
    commander.add_path_constraints(moveit_tools.create_position_constraint_on_link_orientation(
        commander.get_end_effector_link(), box_pose, dims))
    [spec] = commander.get_path_constraints()
    assert spec.box_pose is not None
    goal = [xyzrpy[0] + STEP, xyzrpy[1] + STEP, *xyzrpy[2:]]
    core = commander.core
    t0 = time.monotonic()
    outcome = MoveRun(core.move_context, MoveRequest.pose(goal, constraints=(spec,)), core.robot_time()).run()
    print(f"rotated-box constrained plan + execution: {time.monotonic() - t0:.2f} s wall")
    assert outcome.result.state.name == "SUCCEEDED", outcome.result
    ok, worst = _inside_rotated_box(commander, outcome.trajectory.positions, centre, dims, margin=2e-3)
    print(f"largest excursion beyond the rotated box over {len(outcome.trajectory)} trajectory points: "
          f"{worst * 1000:.2f} mm")
    assert ok, f"the path leaves the rotated box by {worst * 1000:.1f} mm"
    reached = pose_tools.pose_to_xyzrpy(commander.pose_in_frame())
    assert pose_tools.same_xyz_with_tolerence(reached[:3], goal[:3], 0.01)

    # The rotation is what held the path: the same box unrotated leaves start and goal outside, so
    # the path runs outside it, and a move constrained to it is refused.
    ok_unrotated, beyond = _unrotated_excursion(commander, outcome.trajectory.positions, centre, dims)
    assert not ok_unrotated and beyond > 0.02, beyond
    commander.clear_path_constraints()
    commander.add_path_constraints(moveit_tools.create_position_constraint(
        commander.get_end_effector_link(), frame, centre, dims))
    [aligned] = commander.get_path_constraints()
    assert aligned.box_pose is None
    refused = MoveRun(core.move_context, MoveRequest.pose(goal, constraints=(aligned,)), core.robot_time()).run()
    assert refused.result.state.name != "SUCCEEDED" and not refused.result.moved, refused.result
    print(f"unrotated box: {refused.result.error_code.name}: {refused.result.message}")

    # Back to the start through the commander itself, under the rotated box again.
    commander.clear_path_constraints()
    commander.add_path_constraints(moveit_tools.create_position_constraint_on_link_orientation(
        commander.get_end_effector_link(), box_pose, dims))
    assert commander.move_to_pose(xyzrpy).state.name == "SUCCEEDED"
    assert pose_tools.same_xyz_with_tolerence(pose_tools.pose_to_xyzrpy(commander.pose_in_frame())[:3],
                                              xyzrpy[:3], 0.01)
    commander.clear_path_constraints()


def test_genuine_moveit_msgs_through_add_path_constraints(commander):
    moveit_msgs = pytest.importorskip("moveit_msgs.msg")
    shape_msgs = pytest.importorskip("shape_msgs.msg")
    from arm_commander.tools.ros import moveit_tools as ros_tools

    frame = commander.get_world_reference_frame()
    link = commander.get_end_effector_link()
    c = ros_tools.create_position_constraint_from_bbox(link, frame, [0.2, -0.5, 0.2, 0.8, 0.5, 0.6])
    assert isinstance(c, moveit_msgs.PositionConstraint)
    assert isinstance(c.constraint_region.primitives[0], shape_msgs.SolidPrimitive)
    joint = moveit_msgs.JointConstraint(joint_name="elbow_joint", position=0.0, tolerance_above=2.5,
                                        tolerance_below=2.5, weight=1.0)
    both = moveit_msgs.Constraints(joint_constraints=[joint], position_constraints=[c])
    commander.clear_path_constraints()
    commander.add_path_constraints(both)
    specs = commander.get_path_constraints()
    assert [type(s).__name__ for s in specs] == ["JointConstraintSpec", "PositionConstraintSpec"]
    assert (specs[0].minimum, specs[0].maximum) == (-2.5, 2.5) and specs[1].frame == frame
    with pytest.raises(ValueError, match="only BOX"):
        c.constraint_region.primitives[0].type = shape_msgs.SolidPrimitive.CYLINDER
        commander.add_path_constraints(c)
    assert len(commander.get_path_constraints()) == 2          # nothing was added by the refused one
    commander.clear_path_constraints()
