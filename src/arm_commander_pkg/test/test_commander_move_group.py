"""The ROS-free MoveIt-like pipeline (arm_commander.moves.move_group, resolve, cell_scene).

Planning runs in the test's thread (LocalBackend) on the real robot config and cell; the
in-process core's tests run the same pipeline through the worker process.
"""
import math
import pathlib
import threading

import numpy as np
import pytest

from arm_commander.api.constraints import JointConstraintSpec, OrientationConstraintSpec, PositionConstraintSpec
from arm_commander.api.poses import Header, Pose, PoseStamped
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode as C
from arm_commander.cell.planning_scene import cell_objects
from arm_commander.geometry import transforms as tf
from arm_commander.moves.backends import CancelToken
from arm_commander.moves.move_group import MoveError, MoveGroup
from arm_commander.moves.timing import peak_speed
from arm_commander.planning.collision import Box
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.planner import JointGoal, PoseGoal, PositionGoal
from cgras.cell import cell_description, load_cell

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = str(ROOT / "config" / "robots" / "ur10_camera.yaml")
CELL = str(ROOT / "config" / "cgras_cell.yaml")
START = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
FAR = np.array([-1.0, -1.3, 1.3, -1.5708, -1.5708, 0.0])


@pytest.fixture
def mg():
    group = MoveGroup.from_robot_config(CONFIG, cell_description(CELL), backend="local")
    yield group
    group.close()


def _ee(mg, q, frame=None):
    return mg.frame_pose("ee_tip", frame, q)


# ------------------------------------------------------------------ the cell
def test_the_cell_is_the_baseline_scene(mg):
    cell = load_cell(CELL)
    names = [n for n, _, _ in cell_objects(cell_description(cell))]
    assert set(names) == set(mg.baseline_object_names())
    assert {"floor", "tank_stand", "tank_floor", "tank_wall_x_pos", "apriltag_0"} <= set(names)
    assert mg.object_names() == []                                  # nothing added by clients
    wall = mg.get_object("tank_wall_x_pos", START)
    inner_x, wt = cell.tank.inner_size[0], cell.tank.wall_thickness
    assert np.allclose(wall.pose[:3, 3], [0.75 + (inner_x + wt) / 2, 0.0, 0.5 + cell.tank.wall_height / 2])
    assert wall.baseline and wall.shape == "box"
    assert np.allclose(mg.frame_pose("tank", None, START), cell.tank_pose(False))
    with pytest.raises(InvalidInputError, match="part of the cell"):
        mg.remove_object("tank_floor")
    with pytest.raises(InvalidInputError, match="part of the cell"):
        mg.remove_custom_frame("tank")
    mg.add_object("box", Box((0.1, 0.1, 0.1)), [0.3, 0.3, 1.0, 0, 0, 0], None, START)
    mg.clear_objects()
    assert mg.object_names() == [] and "tank_floor" in mg.scene.objects


def test_object_names_are_unique_across_frames(mg):
    mg.add_custom_frame("probe", np.eye(4), "tank")
    for name in ("probe", "tank", "ee_tip", "tank_floor"):
        with pytest.raises(InvalidInputError):
            mg.add_object(name, Box((0.1, 0.1, 0.1)), np.eye(4), None, START)
    mg.add_object("cup", Box((0.1, 0.1, 0.1)), [0.0, 0.0, 0.1, 0, 0, 0], "tank", START)
    assert np.allclose(mg.get_object("cup", START).pose[:3, 3], [0.75, 0.0, 0.6])
    with pytest.raises(InvalidInputError, match="cup"):
        mg.add_custom_frame("cup", np.eye(4), None)


def _scene_poses(mg):
    return {n: mg.get_object(n, START).pose for n in mg.baseline_object_names()}


def test_moving_the_tank_frame_moves_the_tank_objects(mg):
    before = _scene_poses(mg)
    nominal = mg.frame_pose("tank", None, START)
    assert mg.cell_frame_names() == ["tank"]
    calibrated = nominal @ tf.xyzrpy_to_matrix([0.03, -0.01, 0.0, 0.0, 0.0, math.radians(2.0)])
    mg.set_cell_frame_pose("tank", calibrated, None, START)
    assert np.allclose(mg.frame_pose("tank", None, START), calibrated, atol=1e-12)
    after = _scene_poses(mg)
    assert np.allclose(after["floor"], before["floor"])                 # the cell's floor stays
    moved = [n for n in before if n != "floor"]
    assert {"tank_stand", "tank_floor", "tank_wall_x_pos", "apriltag_0"} <= set(moved)
    for n in moved:                                                     # rigidly with the tank
        assert not np.allclose(after[n], before[n]), n
        assert np.allclose(np.linalg.inv(calibrated) @ after[n], np.linalg.inv(nominal) @ before[n], atol=1e-9), n
    # Relative to another frame: the tank just above the wrist makes the start state invalid.
    assert mg.state_validity(START).valid
    mg.set_cell_frame_pose("tank", tf.xyzrpy_to_matrix([0.0, 0.0, 0.01, 0, 0, 0]), "wrist_3_link", START)
    wrist = mg.frame_pose("wrist_3_link", None, START)
    assert np.allclose(mg.frame_pose("tank", None, START), wrist @ tf.xyzrpy_to_matrix([0, 0, 0.01, 0, 0, 0]))
    validity = mg.state_validity(START)
    assert not validity.valid and any("tank_floor" in pair for pair in validity.colliding_pairs)
    mg.set_cell_frame_pose("tank", nominal, "world", START)
    assert mg.state_validity(START).valid
    assert all(np.allclose(_scene_poses(mg)[n], before[n], atol=1e-9) for n in before)


@pytest.mark.parametrize("name, pose, reference, needle", [
    ("tonk", np.eye(4), None, "tonk"),
    ("floor", np.eye(4), None, "floor"),                  # an object, not a cell frame
    ("tank", np.full((4, 4), np.nan), None, "cell frame 'tank' pose"),
    ("tank", np.diag([2.0, 1.0, 1.0, 1.0]), None, "cell frame 'tank' pose"),
    ("tank", np.eye(4), "nowhere", "nowhere"),
])
def test_bad_cell_frame_moves_name_the_value_and_change_nothing(mg, name, pose, reference, needle):
    before, tank = _scene_poses(mg), mg.frame_pose("tank", None, START)
    with pytest.raises((InvalidInputError, KeyError, ValueError)) as exc:
        mg.set_cell_frame_pose(name, pose, reference, START)
    assert needle in str(exc.value)
    assert np.allclose(mg.frame_pose("tank", None, START), tank)
    assert all(np.allclose(_scene_poses(mg)[n], before[n]) for n in before)


# ------------------------------------------------------------------ resolution
def test_partial_position_in_a_frame_keeps_the_rest(mg):
    before = _ee(mg, START, "tank")
    problem = mg.resolve(MoveRequest.position(z=0.6, frame="tank"), START)
    assert isinstance(problem.goal, PoseGoal)
    goal_in_tank = np.linalg.inv(mg.frame_pose("tank", None, START)) @ problem.goal.pose
    assert np.allclose(goal_in_tank[:2, 3], before[:2, 3]) and goal_in_tank[2, 3] == pytest.approx(0.6)
    assert np.allclose(goal_in_tank[:3, :3], before[:3, :3])


def test_partial_orientation_keeps_position_and_other_angles(mg):
    T0 = _ee(mg, START)
    rpy0 = tf.matrix_to_rpy(T0[:3, :3])
    problem = mg.resolve(MoveRequest.orientation(yaw=0.3), START)
    T = problem.goal.pose
    assert np.allclose(T[:3, 3], T0[:3, 3])
    assert np.allclose(tf.matrix_to_rpy(T[:3, :3]), [rpy0[0], rpy0[1], 0.3])


def test_free_orientation_gives_a_position_goal(mg):
    problem = mg.resolve(MoveRequest.position(x=0.5, free_orientation=True), START)
    assert isinstance(problem.goal, PositionGoal) and not problem.check_orientation


def test_displacement_along_the_axes_of_a_frame(mg):
    T0 = _ee(mg, START)
    problem = mg.resolve(MoveRequest.displacement_of(dz=0.1, frame="ee_tip"), START)
    assert problem.cartesian
    # ee_tip's z points down (camera looking down): +z of ee_tip is -z of world.
    assert np.allclose(problem.waypoints[0][:3, 3], T0[:3, 3] + T0[:3, 2] * 0.1)
    assert np.allclose(problem.waypoints[0][:3, :3], T0[:3, :3])


def test_multi_positions_fill_from_the_start_pose(mg):
    # As the published arm_commander: a None component is the start pose's value, not the
    # previous waypoint's.
    T0 = _ee(mg, START)
    problem = mg.resolve(MoveRequest.multi_positions([[0.5, None, None], [None, 0.1, None], [None, None, 1.0]]), START)
    ends = [T[:3, 3] for T in problem.waypoints]
    assert np.allclose(ends[0], [0.5, T0[1, 3], T0[2, 3]])
    assert np.allclose(ends[1], [T0[0, 3], 0.1, T0[2, 3]])
    assert np.allclose(ends[2], [T0[0, 3], T0[1, 3], 1.0])
    assert all(np.allclose(T[:3, :3], T0[:3, :3]) for T in problem.waypoints)


def test_a_stamped_waypoint_in_another_frame(mg):
    stamped = PoseStamped(Header("tank"), Pose())
    problem = mg.resolve(MoveRequest.multi_poses([stamped], frame="world"), START)
    assert np.allclose(problem.waypoints[0], mg.frame_pose("tank", None, START))


def test_joint_requests(mg):
    problem = mg.resolve(MoveRequest.joint([None, None, None, None, None, 0.5]), START)
    assert isinstance(problem.goal, JointGoal) and np.allclose(problem.goal.positions, list(START[:5]) + [0.5])
    problem = mg.resolve(MoveRequest.joint({"elbow_joint": 1.0}), START)
    assert problem.goal.positions[2] == 1.0 and problem.goal.positions[0] == START[0]
    assert np.allclose(mg.resolve(MoveRequest.named("home"), START).goal.positions, mg.named_poses.values("home"))


@pytest.mark.parametrize("request_, code, needle", [
    (MoveRequest.named("no_such_pose"), C.UNKNOWN_NAME, "no_such_pose"),
    (MoveRequest.position(z=1.0, frame="no_such_frame"), C.UNKNOWN_NAME, "no_such_frame"),
    (MoveRequest.position(z=1.0, link="no_such_link"), C.UNKNOWN_NAME, "no_such_link"),
    (MoveRequest.joint({"knee": 1.0}), C.UNKNOWN_NAME, "knee"),
    (MoveRequest.joint([0.1, 0.2]), C.INVALID_INPUT, "expected 6"),
    (MoveRequest.position(z=1.0, constraints=(JointConstraintSpec("knee", 0, 1),)), C.UNKNOWN_NAME, "knee"),
    (MoveRequest.position(z=1.0, constraints=(PositionConstraintSpec((0, 0, 0), (1, 1, 1), frame="nowhere"),)),
     C.UNKNOWN_NAME, "nowhere"),
])
def test_resolution_errors_name_the_value(mg, request_, code, needle):
    with pytest.raises(MoveError) as info:
        mg.resolve(request_, START)
    assert info.value.code is code and needle in info.value.message


def test_constraints_are_compiled_in_the_planning_frame(mg):
    T0 = _ee(mg, START)
    request = MoveRequest.position(z=1.0, constraints=(
        OrientationConstraintSpec(None, (0.1, 0.1, 0.1)),
        OrientationConstraintSpec((0.0, 0.0, 0.5), (0.2, 0.2, 0.2), frame="tank"),
        PositionConstraintSpec((-0.1, -0.1, 0.0), (0.1, 0.1, 1.0), frame="tank")))
    c = mg.resolve(request, START).constraints
    assert np.allclose(c.orientation[0].orientation, T0[:3, :3])
    assert np.allclose(c.orientation[1].orientation, tf.rotation_z(0.5))
    assert np.allclose(c.position[0].box_pose, mg.frame_pose("tank", None, START))
    assert c.orientation[0].link == "ee_tip"


def test_targets_outside_the_workspace_walls_are_named(mg):
    mg.set_workspace_walls((-1, -1, 0.5), (1, 1, 1.8))
    with pytest.raises(MoveError) as info:
        mg.resolve(MoveRequest.position(z=1.9), START)
    assert info.value.code is C.UNREACHABLE and "workspace walls" in info.value.message
    with pytest.raises(MoveError, match="waypoint 1"):
        mg.resolve(MoveRequest.multi_positions([[None, None, 1.2], [None, None, 1.9]]), START)
    mg.clear_workspace_walls()
    mg.resolve(MoveRequest.position(z=1.9), START)


# ------------------------------------------------------------------ planning and timing
def test_a_planned_move_starts_here_and_ends_at_the_target(mg):
    target = [0.55, -0.2, 1.1, math.pi, 0.0, -1.0]
    plan = mg.plan_move(MoveRequest.pose(target), START)
    traj = plan.trajectory
    assert np.allclose(traj.positions[0], START) and np.allclose(traj.velocities[-1], 0)
    assert np.allclose(_ee(mg, traj.positions[-1]), tf.xyzrpy_to_matrix(target), atol=1e-6)
    assert plan.method in ("direct", "planner") and plan.planning_time > 0


def test_a_cartesian_move_is_straight_and_constraints_apply_to_it(mg):
    T0 = _ee(mg, START)
    plan = mg.plan_move(MoveRequest.displacement_of(dx=-0.1, dz=-0.2), START)
    assert plan.method == "cartesian"
    points = np.array([_ee(mg, q)[:3, 3] for q in plan.trajectory.positions])
    d = np.array([-0.1, 0.0, -0.2]) / np.linalg.norm([-0.1, 0.0, -0.2])
    rel = points - T0[:3, 3]
    assert np.max(np.linalg.norm(rel - np.outer(rel @ d, d), axis=1)) < 2e-3
    box = PositionConstraintSpec((-2, -2, T0[2, 3] - 0.05), (2, 2, T0[2, 3] + 0.05))
    with pytest.raises(MoveError) as info:
        mg.plan_move(MoveRequest.displacement_of(dz=-0.2, constraints=(box,)), START)
    assert info.value.code is C.CONSTRAINT_VIOLATED and "position constraint" in info.value.message
    # A partial path is executed only when the caller accepts that fraction, and said so.
    plan = mg.plan_move(MoveRequest.displacement_of(dz=-0.2, constraints=(box,), accept_fraction=0.1), START)
    assert "partial" in plan.message and 0.1 <= plan.fraction < 1.0


def test_a_target_inside_an_obstacle_names_it(mg):
    T0 = _ee(mg, START)
    mg.add_object("blocker", Box((0.2, 0.2, 0.2)), tf.make_transform(T0[:3, 3] + [0, -0.25, -0.1]), None, START)
    target = MoveRequest.position(*(T0[:3, 3] + [0, -0.25, -0.1]))
    with pytest.raises(MoveError) as info:
        mg.plan_move(target, START)
    assert info.value.code is C.COLLISION and "blocker" in info.value.message
    with pytest.raises(MoveError, match="blocker"):
        mg.plan_move(target.with_settings(cartesian=True), START)


def test_timed_samples_avoid_an_obstacle_on_the_direct_path(mg):
    free = mg.plan_move(MoveRequest.joint(list(FAR)), START)
    mid = _ee(mg, free.trajectory.positions[len(free.trajectory) // 2])[:3, 3]
    mg.add_object("wall", Box((0.14, 0.14, 0.14)), tf.make_transform(mid), None, START)
    plan = mg.plan_move(MoveRequest.joint(list(FAR)), START)
    assert plan.method == "planner"
    assert all(mg.state_validity(q).valid for q in plan.trajectory.positions)


def test_the_end_effector_speed_cap(mg):
    plan = mg.plan_move(MoveRequest.displacement_of(dz=-0.2, max_cartesian_speed=0.05), START)
    peak = peak_speed(mg.robot, plan.trajectory, "ee_tip")
    assert 0.04 < peak <= 0.05 * 1.001
    fast = mg.plan_move(MoveRequest.displacement_of(dz=-0.2), START)
    assert peak_speed(mg.robot, fast.trajectory, "ee_tip") > 0.05


def test_velocity_scaling_slows_the_joints(mg):
    plan = mg.plan_move(MoveRequest.joint(list(FAR), velocity_scaling=0.25), START)
    peak = np.max(np.abs(plan.trajectory.velocities), axis=0)
    assert np.all(peak <= 0.25 * mg.robot.velocity_limits * (1 + 1e-6))


def test_cancel_before_and_during_planning(mg):
    token = CancelToken()
    token.set()
    with pytest.raises(MoveError) as info:
        mg.plan_move(MoveRequest.named("home"), START, token)
    assert info.value.code is C.CANCELLED
    # A long optimising plan around an obstacle, cancelled from another thread.
    free = mg.plan_move(MoveRequest.joint(list(FAR)), START)
    mid = _ee(mg, free.trajectory.positions[len(free.trajectory) // 2])[:3, 3]
    mg.add_object("wall", Box((0.14, 0.14, 0.14)), tf.make_transform(mid), None, START)
    token = CancelToken()
    timer = threading.Timer(0.3, token.set)
    timer.start()
    with pytest.raises(MoveError) as info:
        mg.plan_move(MoveRequest.joint(list(FAR), planner="RRTstar", planning_time=60.0), START, token)
    timer.join()
    assert info.value.code is C.CANCELLED


def test_unknown_planner_and_unreachable_targets(mg):
    with pytest.raises(MoveError) as info:
        mg.plan_move(MoveRequest.named("home", planner="NoSuchPlanner"), START)
    assert "NoSuchPlanner" in info.value.message
    with pytest.raises(MoveError) as info:
        mg.plan_move(MoveRequest.position(3.0, 0.0, 1.0), START)
    assert info.value.code is C.UNREACHABLE


def test_goal_error_after_execution(mg):
    target = [0.55, -0.2, 1.1, math.pi, 0.0, -1.0]
    request = MoveRequest.pose(target, goal_position_tolerance=0.001, goal_orientation_tolerance=0.01)
    plan = mg.plan_move(request, START)
    q_end = plan.trajectory.positions[-1]
    assert mg.goal_error(plan, request, q_end) is None
    off = q_end + np.array([0.01, 0, 0, 0, 0, 0])
    assert "mm from the target position" in mg.goal_error(plan, request, off)
