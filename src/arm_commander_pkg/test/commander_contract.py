"""Contract suite of the GeneralCommander: the same tests for every core.

A test module runs the suite against a core by importing it and defining one fixture::

    from commander_contract import *          # noqa: F401,F403 (the tests and the fixtures)

    @pytest.fixture(scope="module")
    def commander_core():
        core = InProcessCore(cell=cell_description(), real_time_factor=5.0)   # or the ROS core
        yield core
        core.shutdown()

The ``commander`` fixture of this module then gives every test a fresh GeneralCommander over that
core, READY, with the arm at :data:`START` (the driver's initial configuration), an empty scene
(the cell only), no custom frames and no named poses of earlier tests.

Only the GeneralCommander API is used, plus the core-agnostic recorder of measured joint states
(``core.record_joint_states()``) and forward kinematics (``core.forward_kinematics``) to check
what the arm *did*: stopped (velocities from the measured joint states), kept its constraints
(FK of the measured states), avoided an obstacle. No test asserts on durations.

Assumes the CGRAS cell (config/cgras_cell.yaml): tank frame ``tank`` at (0.75, 0, 0.5) in
``world``, its walls reaching z = 0.75; the UR10 on its pedestal; end-effector ``ee_tip``.
"""
from __future__ import annotations

import math
import time
import types
from typing import List

import numpy as np
import pytest

from arm_commander.api.constraints import JointConstraintSpec, OrientationConstraintSpec, PositionConstraintSpec
from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.poses import Pose, PoseStamped
from arm_commander.api.states import CommanderBusyError, CommanderErrorCode, GeneralCommanderStates
from arm_commander.geometry import transforms as tf

S = GeneralCommanderStates
C = CommanderErrorCode

#: Start configuration of every test (the sim driver's initial pose): arm up, camera down,
#: ee_tip at about (0.688, 0.164, 1.297) in world, rpy (pi, 0, -pi/2).
START = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
#: A configuration ~0.8 m of end-effector travel away (shoulder pan -1 rad).
FAR = [-1.0, -1.3, 1.3, -1.5708, -1.5708, 0.0]
#: Prefix of every name the suite creates (objects, frames, named poses).
P = "contract_"
REST = 1e-3          # rad/s: "stopped"
POS_TOL = 0.005      # m: reached a target position
ROT_TOL = 0.01       # rad: reached a target orientation
TRACKING = 0.01      # rad / m: slack for the difference between a plan and what the arm did


# ============================================================================ fixtures and helpers
def _cleanup(core) -> None:
    """Scene, frames and named poses as the suite found them."""
    gc = GeneralCommander(core, name="contract-cleanup")
    gc.wait_for_ready_to_move(60.0)
    gc.reset_world()
    for name in gc.list_custom_transforms():
        if name.startswith(P):
            gc.remove_custom_transform(name)
    for name in gc.list_named_poses():
        if name.startswith(P):
            gc.forget_named_pose(name)


def contract_commander(core):
    """Generator of the ``commander`` fixture: a fresh commander at START over ``core``."""
    _cleanup(core)
    gc = GeneralCommander(core, name="contract")
    assert gc.get_scaling() == core.default_scaling()       # the robot config's default_*_scaling
    gc.set_scaling(1.0, 1.0)  # tests run at full speed; commanders start at the robot config's 0.1
    assert gc.wait_for_ready_to_move(60.0), "the core did not become ready"
    outcome = gc.move_to_joint_pose(START)
    assert outcome.state is S.SUCCEEDED, f"cannot move to START: {outcome}"
    gc.reset_state()
    yield gc
    gc.abort_move(wait=True, timeout=20.0)
    _cleanup(core)


@pytest.fixture
def commander(commander_core):
    yield from contract_commander(commander_core)


def _rec(commander):
    return commander.core.record_joint_states()


def _fk(commander, q, link=None, frame=None) -> np.ndarray:
    return commander.core.forward_kinematics(list(q), link, frame)


def _ee_path(commander, samples) -> np.ndarray:
    return np.array([_fk(commander, s.position)[:3, 3] for s in samples])


def _moved(samples) -> float:
    """Largest joint excursion of the recorded states [rad]."""
    if len(samples) < 2:
        return 0.0
    pos = np.array([s.position for s in samples])
    return float(np.max(np.abs(pos - pos[0])))


def _assert_at(commander, xyz=None, rpy=None, frame=None, tol=POS_TOL):
    pose = commander.pose_in_frame_as_xyzrpy(reference_frame=frame)
    if xyz is not None:
        assert np.allclose(pose[:3], xyz, atol=tol), f"position {pose[:3]} != {list(xyz)} in {frame}"
    if rpy is not None:
        R = tf.rpy_to_matrix(pose[3:])
        err = tf.rotation_angle(R, tf.rpy_to_matrix(rpy))
        assert err < ROT_TOL, f"orientation {pose[3:]} is {err:.4f} rad from {list(rpy)} in {frame}"


def _expect_error(outcome, *needles, code=None):
    # Bad input and unplannable targets end ABORTED, as the published arm_commander.
    assert outcome.state is S.ABORTED, f"expected ABORTED, got {outcome}"
    for needle in needles:
        assert str(needle) in outcome.message, f"{needle!r} not named in: {outcome.message}"
    if code is not None:
        assert outcome.error_code is code, f"expected {code.name}: {outcome}"


def _still(commander, before) -> None:
    now = commander.current_joint_positions_as_list()
    assert np.max(np.abs(np.array(now) - np.array(before))) < 1e-3, f"the arm moved: {before} -> {now}"


def _wait_final(commander, timeout=120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = commander.get_commander_state()
        if state is not S.BUSY:
            return state
        time.sleep(0.02)
    raise AssertionError(f"still BUSY after {timeout} s: {commander.get_latest_outcome()}")


def _wait_moving(commander, rec, timeout=60.0, speed=0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        s = rec.samples()
        if s and max(abs(v) for v in s[-1].velocity) > speed:
            return
        assert commander.get_commander_state() is S.BUSY, f"ended before moving: {commander.get_latest_outcome()}"
        time.sleep(0.005)
    raise AssertionError("the arm never started moving")


def _rest_after(commander, duration=0.3):
    """Joint states recorded for ``duration`` s of wall time from now."""
    rec = _rec(commander)
    time.sleep(duration)
    deadline = time.monotonic() + 10.0
    while len(rec.samples()) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    return rec.stop()


# ============================================================================ states and queries
def test_ready_info_and_frames(commander):
    assert commander.get_commander_state() is S.READY
    assert commander.get_world_reference_frame() == "world"
    assert commander.get_end_effector_link() == "ee_tip"
    text = commander.info()
    assert "world" in text and "ee_tip" in text
    assert GeneralCommander(commander.core).get_latest_outcome() is None   # a new commander has no outcome


def test_joint_and_pose_queries(commander):
    joints = commander.current_joint_positions()
    as_list = commander.current_joint_positions_as_list()
    assert list(joints) == list(commander.core.joint_names())
    assert as_list == commander.current_joint_positons_as_list()
    assert np.allclose(as_list, START, atol=2e-3)
    xyzq = commander.pose_in_frame_as_xyzq()
    xyzrpy = commander.pose_in_frame_as_xyzrpy()
    assert len(xyzq) == 7 and len(xyzrpy) == 6
    # Two reads of a live state: the arm at rest still jitters by micrometres under its servo.
    assert np.allclose(tf.pose_to_matrix(xyzq[:3], xyzq[3:]), tf.xyzrpy_to_matrix(xyzrpy), atol=1e-4)
    stamped = commander.pose_in_frame()
    assert isinstance(stamped, PoseStamped) and stamped.header.frame_id == "world"
    assert np.allclose(stamped.pose.as_xyzq(), xyzq, atol=1e-4)
    # The same pose seen from the tank: the transform of the world pose.
    in_tank = commander.pose_in_frame_as_xyzrpy(reference_frame="tank")
    assert np.allclose(in_tank[:3], np.array(xyzrpy[:3]) - [0.75, 0.0, 0.5], atol=1e-4)
    assert np.allclose(commander.pose_in_frame_as_xyzq("tool0"), _xyzq(_fk(commander, as_list, "tool0")), atol=1e-4)


def _xyzq(T) -> List[float]:
    p, q = tf.matrix_to_pose(T)
    return list(p) + list(q)


def test_transform_pose_keeps_the_format(commander):
    T = tf.xyzrpy_to_matrix([0.1, 0.2, 0.3, 0.0, 0.0, 0.5])
    out6 = commander.transform_pose([0.1, 0.2, 0.3, 0.0, 0.0, 0.5], "tank")
    assert len(out6) == 6 and np.allclose(out6[:3], [0.1 - 0.75, 0.2, 0.3 - 0.5])
    out7 = commander.transform_pose(_xyzq(T), "tank", from_frame="world")
    assert len(out7) == 7
    stamped = PoseStamped()
    stamped.header.frame_id = "tank"
    stamped.pose = Pose()
    back = commander.transform_pose(stamped, "world")
    assert isinstance(back, PoseStamped) and back.header.frame_id == "world"
    assert np.allclose(back.pose.as_xyzrpy()[:3], [0.75, 0.0, 0.5])
    with pytest.raises(ValueError, match="no_such_frame"):
        commander.transform_pose([0, 0, 0, 0, 0, 0], "no_such_frame")


def test_set_end_effector_link(commander):
    commander.set_end_effector_link("tool0")
    assert commander.get_end_effector_link() == "tool0"
    assert np.allclose(commander.pose_in_frame_as_xyzq(), commander.pose_in_frame_as_xyzq("tool0"), atol=1e-4)
    assert not np.allclose(commander.pose_in_frame_as_xyzq()[:3], commander.pose_in_frame_as_xyzq("ee_tip")[:3],
                           atol=0.1)
    with pytest.raises(ValueError, match="no_such_link"):
        commander.set_end_effector_link("no_such_link")
    assert commander.get_end_effector_link() == "tool0"


def test_settings_round_trip(commander):
    commander.set_planning_time(2.5)
    assert commander.get_planning_time() == 2.5
    commander.set_goal_tolerance([0.002, 0.003, 0.004])
    assert commander.get_goal_tolerance() == [0.002, 0.003, 0.004]
    commander.set_max_velocity_scaling_factor(0.5)
    commander.set_max_acceleration_scaling_factor(0.25)
    assert commander.get_scaling() == (0.5, 0.25)
    commander.set_max_cartesian_speed(0.1)
    assert commander.get_max_cartesian_speed() == 0.1
    for bad in (lambda: commander.set_planning_time(float("nan")),
                lambda: commander.set_max_velocity_scaling_factor(1.5),
                lambda: commander.set_goal_tolerance([0.1, 0.1]),
                lambda: commander.set_max_cartesian_speed(-1.0)):
        with pytest.raises(ValueError):
            bad()
    assert commander.get_scaling() == (0.5, 0.25)


# ============================================================================ moves
def test_move_to_named_pose_and_joint_pose(commander):
    target = commander.get_named_pose("home")
    outcome = commander.move_to_named_pose("home")
    assert outcome.state is S.SUCCEEDED, outcome
    assert outcome.command_id == commander.get_latest_outcome().command_id
    assert np.allclose(commander.current_joint_positions_as_list(), list(target.values()), atol=0.01)
    assert commander.get_commander_state() is S.SUCCEEDED
    commander.reset_state()
    # None keeps a joint where it is.
    before = commander.current_joint_positions_as_list()
    outcome = commander.move_to_joint_pose([None, None, None, None, None, before[5] + 0.3])
    assert outcome.state is S.SUCCEEDED, outcome
    after = commander.current_joint_positions_as_list()
    assert np.allclose(after[:5], before[:5], atol=0.01) and abs(after[5] - before[5] - 0.3) < 0.01
    commander.reset_state()
    outcome = commander.move_to_joint_pose({"wrist_3_joint": before[5]})
    assert outcome.state is S.SUCCEEDED, outcome
    assert np.allclose(commander.current_joint_positions_as_list(), before, atol=0.01)


def test_async_move_and_polling(commander):
    outcome = commander.move_to_joint_pose(FAR, wait=False)
    assert outcome.state is S.BUSY
    assert commander.get_commander_state() is S.BUSY
    assert _wait_final(commander) is S.SUCCEEDED
    latest = commander.get_latest_outcome()
    assert latest.command_id == outcome.command_id and latest.error_code is C.SUCCESS
    assert np.allclose(commander.current_joint_positions_as_list(), FAR, atol=0.01)
    commander.reset_state()
    commander.move_to_joint_pose(START, wait=False)
    assert commander.wait_for_busy_end(120.0) is S.SUCCEEDED


def test_command_when_not_ready_raises_and_keeps_the_active_one(commander):
    first = commander.move_to_joint_pose(FAR, wait=False)
    with pytest.raises(CommanderBusyError) as info:
        commander.move_to_named_pose("home", wait=False)
    assert info.value.state is S.BUSY and "BUSY" in str(info.value)
    with pytest.raises(CommanderBusyError):
        commander.reset_state()
    assert commander.wait_for_busy_end(120.0) is S.SUCCEEDED
    assert commander.get_latest_outcome().command_id == first.command_id
    # A final state that was not reset refuses the next command too (nothing silently dropped).
    with pytest.raises(CommanderBusyError, match="reset_state"):
        commander.move_to_joint_pose(START)
    assert commander.reset_state() is S.READY
    assert commander.move_to_joint_pose(START).state is S.SUCCEEDED


def test_move_to_pose_formats(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    targets = [
        ("xyzrpy", [0.60, 0.10, 1.20, math.pi, 0.0, -1.2]),
        ("xyzq", [0.62, 0.05, 1.15] + list(tf.rpy_to_quaternion([math.pi, 0.1, -1.4]))),
        ("Pose", types.SimpleNamespace(position=types.SimpleNamespace(x=0.64, y=0.12, z=1.18),
                                       orientation=types.SimpleNamespace(**dict(zip("xyzw", tf.rpy_to_quaternion(
                                           [math.pi, 0.0, -1.5708]), strict=False))))),
    ]
    for label, target in targets:
        outcome = commander.move_to_pose(target)
        assert outcome.state is S.SUCCEEDED, (label, outcome)
        T, _ = _parse(target)
        _assert_at(commander, T[:3, 3], tf.matrix_to_rpy(T[:3, :3]))
        commander.reset_state()
    # A PoseStamped in the tank frame: its header frame is honoured.
    stamped = PoseStamped()
    stamped.header.frame_id = "tank"
    stamped.pose = Pose()
    stamped.pose.position.x, stamped.pose.position.y, stamped.pose.position.z = -0.1, 0.1, 0.65
    q = tf.rpy_to_quaternion([math.pi, 0.0, -1.5708])
    stamped.pose.orientation.x, stamped.pose.orientation.y, stamped.pose.orientation.z, stamped.pose.orientation.w = q
    assert commander.move_to_pose(stamped).state is S.SUCCEEDED
    _assert_at(commander, [-0.1, 0.1, 0.65], [math.pi, 0.0, -1.5708], frame="tank")
    commander.reset_state()
    # A list with reference_frame: the same target expressed in the tank frame.
    outcome = commander.move_to_pose([0.0, 0.15, 0.7, math.pi, 0.0, -1.5708], reference_frame="tank")
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [0.0, 0.15, 0.7], [math.pi, 0.0, -1.5708], frame="tank")
    _assert_at(commander, [0.75, 0.15, 1.2])
    commander.reset_state()
    # PoseStamped frame and a different reference_frame contradict each other: ERROR, no motion.
    before = commander.current_joint_positions_as_list()
    _expect_error(commander.move_to_pose(stamped, reference_frame="world"), "tank", "world")
    _still(commander, before)
    del start


def _parse(target):
    from arm_commander.api.poses import parse_pose

    return parse_pose(target)


def test_move_to_position_partial_and_in_a_frame(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    outcome = commander.move_to_position(z=start[2] - 0.1)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [start[0], start[1], start[2] - 0.1], start[3:])
    # The outcome carries the target as the published move_to_position returned it (a PoseStamped).
    assert outcome.header.frame_id == commander.get_world_reference_frame()
    assert np.allclose([outcome.position.x, outcome.pose.position.y, outcome.target.pose.position.z],
                       [start[0], start[1], start[2] - 0.1], atol=1e-9)
    assert np.allclose(tf.matrix_to_rpy(outcome.pose.as_matrix()[:3, :3]), start[3:], atol=1e-6)
    commander.reset_state()
    in_tank = commander.pose_in_frame_as_xyzrpy(reference_frame="tank")
    outcome = commander.move_to_position(x=0.05, reference_frame="tank", cartesian=True, wait=False)
    assert outcome.header.frame_id == "tank" and outcome.position.x == 0.05      # known at once
    assert _wait_final(commander) is S.SUCCEEDED, commander.get_latest_outcome()
    _assert_at(commander, [0.05, in_tank[1], in_tank[2]], in_tank[3:], frame="tank")


def test_rotate_to_orientation_and_move_and_rotate(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    outcome = commander.rotate_to_orientation(yaw=start[5] + 0.4)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, start[:3], [start[3], start[4], start[5] + 0.4])
    commander.reset_state()
    outcome = commander.move_and_rotate(y=start[1] - 0.1, pitch=0.2)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [start[0], start[1] - 0.1, start[2]], [start[3], 0.2, start[5] + 0.4])


def test_move_displacement_is_a_straight_line(commander):
    start = np.array(commander.pose_in_frame_as_xyzrpy())
    with _rec(commander) as rec:
        outcome = commander.move_displacement(dx=-0.05, dz=-0.12)
    assert outcome.state is S.SUCCEEDED, outcome
    end = start[:3] + [-0.05, 0.0, -0.12]
    _assert_at(commander, end, start[3:])
    path = _ee_path(commander, rec.samples())
    direction = (end - start[:3]) / np.linalg.norm(end - start[:3])
    offsets = path - start[:3]
    deviation = np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)
    assert deviation.max() < TRACKING, f"left the straight line by {deviation.max():.4f} m"


def test_multi_positions_and_multi_poses(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    x, y, z = start[:3]
    # None components: the start pose's values (published semantics), not the previous waypoint's.
    outcome = commander.move_to_multi_positions([[x, y - 0.08, None], [None, y - 0.08, z - 0.08],
                                                 [x - 0.05, None, z - 0.04]])
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [x - 0.05, y, z - 0.04], start[3:])
    # The published return value: the waypoints in the planning frame, the start first.
    assert np.allclose([[p.position.x, p.position.y, p.position.z] for p in outcome.waypoints],
                       [[x, y, z], [x, y - 0.08, z], [x, y - 0.08, z - 0.08], [x - 0.05, y, z - 0.04]], atol=1e-6)
    assert outcome.position.x == pytest.approx(x - 0.05, abs=1e-9)
    commander.reset_state()
    waypoints = [[x, y, z - 0.08] + start[3:], [x, y, z] + start[3:5] + [start[5] + 0.3]]
    outcome = commander.move_to_multi_poses(waypoints)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [x, y, z], start[3:5] + [start[5] + 0.3])


def test_move_in_an_object_frame(commander):
    name = P + "block"
    commander.add_box_to_scene(name, [0.1, 0.1, 0.1], [0.55, 0.25, 0.85], [0.0, 0.0, 0.5])
    assert np.allclose(commander.get_object_pose_as_xyzrpy(name), [0.55, 0.25, 0.85, 0.0, 0.0, 0.5], atol=1e-9)
    outcome = commander.move_to_pose([0.0, 0.0, 0.3, math.pi, 0.0, 0.0], reference_frame=name)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [0.0, 0.0, 0.3], [math.pi, 0.0, 0.0], frame=name)
    commander.reset_state()
    outcome = commander.move_to_position(x=0.05, reference_frame=name)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [0.05, 0.0, 0.3], [math.pi, 0.0, 0.0], frame=name)
    # The object's pose seen from the tank.
    in_tank = commander.get_object_pose_as_xyzrpy(name, reference_frame="tank")
    assert np.allclose(in_tank[:3], [0.55 - 0.75, 0.25, 0.85 - 0.5], atol=1e-9)


# ============================================================================ obstacles, walls, constraints
def _midpoint_of(path: np.ndarray) -> np.ndarray:
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))))
    return path[int(np.searchsorted(arc, arc[-1] / 2))]


def test_an_obstacle_changes_the_path(commander):
    with _rec(commander) as rec:
        assert commander.move_to_joint_pose(FAR).state is S.SUCCEEDED
    free_path = _ee_path(commander, rec.samples())
    mid = _midpoint_of(free_path)
    assert min(np.linalg.norm(mid - free_path[0]), np.linalg.norm(mid - free_path[-1])) > 0.2
    commander.reset_state()
    assert commander.move_to_joint_pose(START).state is S.SUCCEEDED
    commander.reset_state()
    name, half = P + "obstacle", 0.07
    commander.add_box_to_scene(name, [2 * half] * 3, list(mid))
    with _rec(commander) as rec:
        outcome = commander.move_to_joint_pose(FAR)
    assert outcome.state is S.SUCCEEDED, outcome
    path = _ee_path(commander, rec.samples())
    inside = np.all(np.abs(path - mid) < half, axis=1)
    assert not inside.any(), "the end-effector went through the obstacle"
    assert np.all(np.abs(free_path - mid) < half, axis=1).any(), "the free path did not cross the box region"


def test_target_inside_an_obstacle_is_an_error_naming_it(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    name = P + "blocker"
    target = [start[0], start[1] - 0.2, start[2] - 0.1]
    commander.add_box_to_scene(name, [0.2, 0.2, 0.2], target)
    objects = commander.list_object_names()
    before = commander.current_joint_positions_as_list()
    _expect_error(commander.move_to_position(*target), name, code=C.COLLISION)
    _still(commander, before)
    commander.reset_state()
    _expect_error(commander.move_to_position(*target, cartesian=True), name)
    _still(commander, before)
    assert commander.list_object_names() == objects
    assert np.allclose(commander.get_object_pose_as_xyzrpy(name)[:3], target)


def test_workspace_walls_block(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    # Every moving link must stay inside the walls (the wrist is above the downward camera).
    commander.set_workspace_walls(-0.6, -0.8, 0.5, 1.2, 0.8, 1.8)
    before = commander.current_joint_positions_as_list()
    # The target itself outside the walls.
    _expect_error(commander.move_to_position(z=start[2] + 0.6), "workspace walls", code=C.UNREACHABLE)
    _still(commander, before)
    commander.reset_state()
    _expect_error(commander.move_displacement(dz=0.6), "workspace walls")
    _still(commander, before)
    commander.reset_state()
    # The target inside, but the wrist would have to leave through the top wall.
    _expect_error(commander.move_to_position(z=start[2] + 0.35), "workspace_bounds[z_max]")
    _still(commander, before)
    commander.reset_state()
    assert commander.move_displacement(dz=0.1).state is S.SUCCEEDED   # inside the walls: fine
    commander.reset_state()
    commander.reset_world()                                           # clears the walls too
    assert commander.move_to_position(z=start[2] + 0.35).state is S.SUCCEEDED


def test_orientation_constraint_holds_on_the_executed_path(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    R0 = tf.rpy_to_matrix(start[3:])
    tol = 0.1
    commander.add_path_constraints(OrientationConstraintSpec(None, (tol, tol, tol)))
    for cartesian in (False, True):
        target_y = start[1] - 0.35 if not cartesian else start[1]
        with _rec(commander) as rec:
            outcome = commander.move_to_position(x=start[0] - 0.1, y=target_y, z=start[2] - 0.15,
                                                 cartesian=cartesian)
        assert outcome.state is S.SUCCEEDED, outcome
        worst = max(tf.rotation_angle(R0, _fk(commander, s.position)[:3, :3]) for s in rec.samples())
        # Per axis within tol means the total angle is within sqrt(3) tol.
        assert worst < math.sqrt(3) * tol + TRACKING, f"orientation left the constraint by {worst:.3f} rad"
        commander.reset_state()
        assert commander.move_to_joint_pose(START).state is S.SUCCEEDED
        commander.reset_state()


def test_position_constraint_holds_on_the_executed_path(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    z0 = start[2]
    box = PositionConstraintSpec((-2.0, -2.0, z0 - 0.03), (2.0, 2.0, z0 + 0.03))
    commander.add_path_constraints(box)
    with _rec(commander) as rec:
        outcome = commander.move_to_position(x=start[0] - 0.15, y=start[1] - 0.3)
    assert outcome.state is S.SUCCEEDED, outcome
    z = _ee_path(commander, rec.samples())[:, 2]
    assert z.min() > z0 - 0.03 - TRACKING and z.max() < z0 + 0.03 + TRACKING, (z.min(), z.max())
    commander.reset_state()
    # The same constraint refuses a cartesian move that would leave it (nothing moves).
    before = commander.current_joint_positions_as_list()
    _expect_error(commander.move_displacement(dz=-0.1), "position constraint", code=C.CONSTRAINT_VIOLATED)
    _still(commander, before)
    commander.reset_state()
    commander.clear_path_constraints()
    assert commander.move_displacement(dz=-0.1).state is S.SUCCEEDED


def test_joint_constraint_and_disable(commander):
    commander.add_path_constraints(JointConstraintSpec("shoulder_pan_joint", -0.2, 0.2))
    before = commander.current_joint_positions_as_list()
    _expect_error(commander.move_to_joint_pose(FAR), "shoulder_pan_joint")
    _still(commander, before)
    commander.reset_state()
    commander.disable_path_constraints()
    assert commander.move_to_joint_pose(FAR).state is S.SUCCEEDED
    assert len(commander.get_path_constraints()) == 1


# ============================================================================ abort
def test_abort_during_execution_stops_the_arm(commander):
    with _rec(commander) as rec:
        outcome = commander.move_to_joint_pose(FAR, wait=False)
        _wait_moving(commander, rec)
        assert commander.abort_move(wait=True, timeout=20.0) is True
    latest = commander.get_latest_outcome()
    assert latest.command_id == outcome.command_id
    assert latest.state is S.ABORTED and latest.error_code is C.CANCELLED, latest
    assert commander.get_commander_state() is S.ABORTED
    samples = rec.samples()
    assert max(abs(v) for v in samples[-1].velocity) < REST, "abort_move returned while the arm moved"
    after = _rest_after(commander)
    assert max(max(abs(v) for v in s.velocity) for s in after) < REST
    assert not np.allclose(commander.current_joint_positions_as_list(), FAR, atol=0.01), "it was not stopped"
    commander.reset_state()
    assert commander.move_to_joint_pose(START).state is S.SUCCEEDED


def test_abort_during_planning(commander):
    # Block the straight joint-space path with a box, then plan with an optimising planner that
    # uses its whole (long) planning time: the abort must cancel the planning itself.
    # The box sits at the end-effector's position at the joint-space midpoint of START -> FAR
    # (computed, not taken from a recorded move, whose samples may be thinned out under load).
    assert commander.move_to_joint_pose(START).state is S.SUCCEEDED
    commander.reset_state()
    mid = _fk(commander, [(a + b) / 2 for a, b in zip(START, FAR, strict=False)])[:3, 3]
    commander.add_box_to_scene(P + "wall", [0.14, 0.14, 0.14], list(mid))
    commander.set_planner("RRTstar")
    commander.set_planning_time(60.0)
    before = commander.current_joint_positions_as_list()
    outcome = commander.move_to_joint_pose(FAR, wait=False)
    time.sleep(0.5)
    assert commander.get_commander_state() is S.BUSY, commander.get_latest_outcome()
    assert commander.abort_move(wait=True, timeout=20.0) is True
    latest = commander.get_latest_outcome()
    assert latest.command_id == outcome.command_id
    assert latest.state is S.ABORTED and latest.error_code is C.CANCELLED, latest
    _still(commander, before)


def test_abort_without_a_command_and_without_waiting(commander):
    assert commander.abort_move(wait=True, timeout=1.0) is True
    assert commander.get_commander_state() is S.READY
    with _rec(commander) as rec:
        commander.move_to_joint_pose(FAR, wait=False)
        _wait_moving(commander, rec)
        assert commander.abort_move(wait=False) is True     # returns at once
        assert _wait_final(commander) is S.ABORTED
    assert commander.core.wait_until_at_rest(20.0)
    assert commander.get_latest_outcome().error_code is C.CANCELLED


# ============================================================================ bad input
def test_bad_move_inputs_end_in_error_naming_the_value(commander):
    commander.add_box_to_scene(P + "keep", [0.05, 0.05, 0.05], [0.3, -0.5, 1.0])
    objects = commander.list_object_names()
    before = commander.current_joint_positions_as_list()
    cases = [
        (lambda: commander.move_to_named_pose("no_such_pose"), ["no_such_pose"], C.UNKNOWN_NAME),
        (lambda: commander.move_to_position(z=1.0, reference_frame="no_such_frame"), ["no_such_frame"], C.UNKNOWN_NAME),
        (lambda: commander.move_to_pose([0.5, 0.1, 1.0, 0.0, 0.0]), ["5"], C.INVALID_INPUT),
        (lambda: commander.move_to_pose([0.5, float("nan"), 1.0, 0.0, 0.0, 0.0]), ["nan"], C.INVALID_INPUT),
        (lambda: commander.move_to_joint_pose([0.0, -1.5, 1.5, -1.5, -1.5]), ["5"], None),
        (lambda: commander.move_to_joint_pose([0.0, -1.5, 1.5, -1.5, -1.5, float("nan")]), ["nan"], C.INVALID_INPUT),
        (lambda: commander.move_to_position(x="a"), ["'a'"], C.INVALID_INPUT),
        (lambda: commander.move_to_position(x=3.0, y=0.0, z=1.0), ["unreachable"], C.UNREACHABLE),
        (lambda: commander.move_to_multi_positions([[0.5, 0.1]]), ["xyz_list[0]"], C.INVALID_INPUT),
        (lambda: commander.move_displacement(dz=float("inf")), ["inf"], C.INVALID_INPUT),
        (lambda: commander.move_to_joint_pose([0.0, -1.5, 9.0, -1.5, -1.5, 0.0]), ["elbow_joint"], None),
        (lambda: commander.rotate_to_orientation(roll=float("nan")), ["nan"], C.INVALID_INPUT),
        # The published servo_robot(time=0) servoed for no time: ours says so (nothing moves).
        (lambda: commander.servo_robot([0.0, 0.0, 0.02, 0.0, 0.0, 0.0], time=0), ["time", "> 0", "got 0"],
         C.INVALID_INPUT),
        (lambda: commander.servo_robot([0.0, 0.0, 0.02, 0.0, 0.0, 0.0], time=-1.0), ["time", "-1"], C.INVALID_INPUT),
        (lambda: commander.servo_robot([0.0, 0.0, 0.02, 0.0, 0.0, 0.0], time=float("nan")), ["time", "nan"],
         C.INVALID_INPUT),
    ]
    for run, needles, code in cases:
        outcome = run()
        _expect_error(outcome, *needles, code=code)
        assert commander.get_commander_state() is S.ABORTED
        commander.reset_state()
    _still(commander, before)
    assert commander.list_object_names() == objects


def test_bad_scene_inputs_raise_and_change_nothing(commander):
    name = P + "box"
    commander.add_box_to_scene(name, [0.1, 0.1, 0.1], [0.3, -0.5, 1.0])
    pose = commander.get_object_pose_as_xyzrpy(name)
    objects = commander.list_object_names()
    with pytest.raises(ValueError, match=name):
        commander.add_box_to_scene(name, [0.2, 0.2, 0.2], [0.0, -0.5, 1.0])          # name already used
    with pytest.raises(ValueError, match="nan"):
        commander.add_box_to_scene(P + "nan", [0.1, 0.1, 0.1], [0.3, float("nan"), 1.0])
    with pytest.raises(ValueError):
        commander.add_box_to_scene(P + "short", [0.1, 0.1], [0.3, -0.5, 1.0])
    with pytest.raises(ValueError, match="no_such_frame"):
        commander.add_sphere_to_scene(P + "ball", 0.05, [0.0, 0.0, 0.0], reference_frame="no_such_frame")
    with pytest.raises(ValueError, match="no_such_object"):
        commander.remove_object("no_such_object")
    with pytest.raises(ValueError, match="no_such_object"):
        commander.get_object_pose("no_such_object")
    with pytest.raises(ValueError, match="no_such_object"):
        commander.attach_object_to_end_effector("no_such_object")
    with pytest.raises(ValueError, match="tank"):
        commander.add_custom_transform("tank", [0, 0, 0], [0, 0, 0])                  # a frame of the cell
    with pytest.raises(ValueError, match="no_such_frame"):
        commander.add_custom_transform(P + "f", [0, 0, 0], [0, 0, 0], parent_frame="no_such_frame")
    with pytest.raises(ValueError, match="no_such_pose"):
        commander.forget_named_pose("no_such_pose")
    with pytest.raises(ValueError, match="elbow_joint"):
        commander.add_named_pose(P + "bad", [0.0, 0.0, 9.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        commander.set_workspace_walls(1.0, 0.0, 0.0, 0.0, 1.0, 1.0)                # min above max
    assert commander.list_object_names() == objects
    assert commander.get_object_pose_as_xyzrpy(name) == pose
    assert P + "bad" not in commander.list_named_poses()
    assert commander.get_commander_state() is S.READY


# ============================================================================ outcomes
def test_outcomes_belong_to_their_command_and_commander(commander):
    failed = commander.move_to_named_pose("no_such_pose")
    assert failed.state is S.ABORTED
    commander.reset_state()
    done = commander.move_to_joint_pose(FAR)
    assert done.state is S.SUCCEEDED and done.command_id != failed.command_id
    assert commander.get_outcome(failed.command_id).state is S.ABORTED
    assert "no_such_pose" in commander.get_outcome(failed.command_id).message
    commander.reset_state()
    # A second commander on the same core: its commands never touch the first one's records.
    other = GeneralCommander(commander.core, name="contract-other")
    other.set_scaling(1.0, 1.0)   # tests run at full speed; commanders start at the robot config's 0.1
    assert other.wait_for_ready_to_move(10.0)
    mine = commander.get_latest_outcome()
    result = other.move_to_joint_pose(START)
    assert result.state is S.SUCCEEDED
    assert commander.get_commander_state() is S.READY
    assert commander.get_latest_outcome() == mine
    other.reset_state()
    other_failed = other.move_to_named_pose("no_such_pose")
    assert other_failed.state is S.ABORTED
    assert commander.get_commander_state() is S.READY and commander.get_latest_outcome() == mine
    # Snapshots do not change behind the caller's back.
    snapshot = commander.get_latest_outcome()
    commander.move_to_joint_pose(FAR)
    assert snapshot == mine


# ============================================================================ named poses, frames, attach
@pytest.fixture
def named_poses_dir(tmp_path):
    """Where the named-pose files of a test go: a temporary directory here; a core whose
    commander confines files to allowed directories (the ROS node) overrides it with one inside
    them."""
    return tmp_path


def test_named_poses_add_forget_save_load(commander, named_poses_dir):
    tmp_path = named_poses_dir
    name = P + "pose"
    commander.add_named_pose(name, FAR)
    assert name in commander.list_named_poses()
    assert commander.move_to_named_pose(name).state is S.SUCCEEDED
    assert np.allclose(commander.current_joint_positions_as_list(), FAR, atol=0.01)
    commander.reset_state()
    path = str(tmp_path / "poses.yaml")
    commander.save_named_poses(path)
    commander.forget_named_pose(name)
    assert name not in commander.list_named_poses()
    _expect_error(commander.move_to_named_pose(name), name, code=C.UNKNOWN_NAME)
    commander.reset_state()
    loaded = commander.load_named_poses(path)
    assert name in loaded and name in commander.list_named_poses()
    assert np.allclose(list(commander.get_named_pose(name).values()), FAR)
    bad = tmp_path / "bad.yaml"
    bad.write_text("named_poses:\n  " + P + "x: {shoulder_pan_joint: 1.0}\n")
    with pytest.raises(ValueError, match=P + "x"):
        commander.load_named_poses(str(bad))
    assert P + "x" not in commander.list_named_poses()


def test_custom_transforms(commander):
    name = P + "probe"
    commander.add_custom_transform(name, [0.0, 0.1, 0.7], [0.0, 0.0, 0.3], parent_frame="tank")
    assert name in commander.list_custom_transforms()
    ee_tank = tf.xyzrpy_to_matrix(commander.pose_in_frame_as_xyzrpy(reference_frame="tank"))
    expected = tf.invert_transform(tf.xyzrpy_to_matrix([0.0, 0.1, 0.7, 0.0, 0.0, 0.3])) @ ee_tank
    assert np.allclose(tf.xyzrpy_to_matrix(commander.pose_in_frame_as_xyzrpy(reference_frame=name)), expected,
                       atol=1e-9)
    outcome = commander.move_to_position(x=0.0, y=0.0, z=0.0, reference_frame=name)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [0.75, 0.1, 1.2])
    commander.reset_state()
    commander.update_custom_transform_pose(name, xyz=[0.0, -0.1, 0.7])   # rpy unchanged
    # The frame moved 0.2 m along -y of the tank; its axes are turned 0.3 rad about z.
    offset = tf.rotation_z(-0.3) @ np.array([0.0, 0.2, 0.0])
    assert np.allclose(commander.pose_in_frame_as_xyzrpy(reference_frame=name)[:3], offset, atol=POS_TOL)
    commander.remove_custom_transform(name)
    assert name not in commander.list_custom_transforms()
    _expect_error(commander.move_to_position(z=0.0, reference_frame=name), name, code=C.UNKNOWN_NAME)
    commander.reset_state()
    # No name: every custom frame goes (the published behaviour); the cell's frames stay.
    cell_frames = commander.list_cell_frames()
    commander.add_custom_transform(P + "a", [0.0, 0.0, 0.5], [0.0, 0.0, 0.0])
    commander.add_custom_transform(P + "b", [0.1, 0.0, 0.0], [0.0, 0.0, 0.0], parent_frame=P + "a")
    commander.remove_custom_transform()
    assert commander.list_custom_transforms() == [] and commander.list_cell_frames() == cell_frames


def test_attach_and_detach(commander):
    ee = np.array(commander.pose_in_frame_as_xyzrpy())
    name = P + "tool"
    commander.add_box_to_scene(name, [0.04, 0.04, 0.04], [ee[0], ee[1], ee[2] - 0.03])
    assert commander.attach_object_to_end_effector(name) is True
    assert name in commander.list_attached_object_names() and name in commander.list_object_names()
    assert commander.move_displacement(dy=-0.1).state is S.SUCCEEDED
    moved = commander.get_object_pose_as_xyzrpy(name)
    assert np.allclose(moved[:3], [ee[0], ee[1] - 0.1, ee[2] - 0.03], atol=POS_TOL)
    commander.reset_state()
    commander.detach_object_from_end_effector(name)
    assert name not in commander.list_attached_object_names()
    # Detached, the object is fixed in the world where it was at the moment of detach ...
    at_detach = np.array(commander.get_object_pose_as_xyzrpy(name))
    assert np.allclose(at_detach[:3], moved[:3], atol=POS_TOL)
    assert commander.move_displacement(dy=0.1).state is S.SUCCEEDED
    # ... exactly, whatever the arm does afterwards (its pose is frozen, not recomputed).
    assert np.allclose(commander.get_object_pose_as_xyzrpy(name), at_detach, atol=1e-9)
    commander.reset_state()
    commander.attach_object_to_end_effector(name)
    commander.detach_all_from_end_effector()
    assert commander.list_attached_object_names() == []
    commander.reset_world()
    assert commander.list_object_names() == []


# ============================================================================ speed, servo
def test_speed_limits_hold_on_the_executed_path(commander):
    commander.set_max_cartesian_speed(0.05)
    with _rec(commander) as rec:
        assert commander.move_displacement(dz=-0.12).state is S.SUCCEEDED
    samples = rec.samples()
    path = _ee_path(commander, samples)
    t = np.array([s.time for s in samples])
    speed = np.linalg.norm(np.diff(path, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    assert speed.max() < 0.05 * 1.3, f"end-effector speed {speed.max():.3f} m/s above the cap"
    commander.reset_state()
    commander.set_max_cartesian_speed(None)
    commander.set_max_velocity_scaling_factor(0.2)
    with _rec(commander) as rec:
        assert commander.move_to_joint_pose(FAR).state is S.SUCCEEDED
    peak = np.max(np.abs([s.velocity for s in rec.samples()]), axis=0)
    assert np.all(peak < 0.2 * 2.16 * 1.3), f"joint speeds {peak} above 20 % of the limits"
    commander.reset_state()
    # A new commander moves at the robot config's default scaling (0.1 of the limits, as MoveIt).
    slow = GeneralCommander(commander.core, name="contract-default-speed")
    assert slow.get_scaling() == commander.core.default_scaling() == (0.1, 0.1)
    target = commander.current_joint_positions_as_list()
    target[0] += 0.1
    with _rec(commander) as rec:
        assert slow.move_to_joint_pose(target).state is S.SUCCEEDED
    peak = np.max(np.abs([s.velocity for s in rec.samples()]), axis=0)
    assert 0.0 < peak[0] < 0.1 * 2.16 * 1.3, f"joint speeds {peak} above 10 % of the limits"


def test_servo(commander):
    z0 = commander.pose_in_frame_as_xyzrpy()[2]
    outcome = commander.servo_robot([0.0, 0.0, 0.04, 0.0, 0.0, 0.0], time=1.0)
    assert outcome.state is S.SUCCEEDED, outcome
    dz = commander.pose_in_frame_as_xyzrpy()[2] - z0
    assert 0.02 < dz < 0.06, f"servoed {dz:.3f} m for 0.04 m/s x 1 s"
    assert commander.core.wait_until_at_rest(10.0)
    commander.reset_state()
    # Towards an obstacle: stops before it, naming it.
    ee = commander.pose_in_frame_as_xyzrpy()
    name = P + "servo_block"
    commander.add_box_to_scene(name, [0.3, 0.3, 0.05], [ee[0], ee[1], ee[2] - 0.2])
    outcome = commander.servo_robot([0.0, 0.0, -0.1, 0.0, 0.0, 0.0], time=5.0)
    assert outcome.state is S.ABORTED and name in outcome.message, outcome
    assert commander.pose_in_frame_as_xyzrpy()[2] > ee[2] - 0.2 + 0.025
    commander.reset_state()
    # Without a duration and without updates the deadman stops it.
    outcome = commander.servo_robot([0.02, 0.0, 0.0, 0.0, 0.0, 0.0], wait=False, deadman_timeout=0.3)
    assert _wait_final(commander) is S.ABORTED
    assert "deadman" in commander.get_latest_outcome().message
    assert commander.core.wait_until_at_rest(10.0)
    del outcome


def test_servo_updates_then_abort(commander):
    y0 = commander.pose_in_frame_as_xyzrpy()[1]
    outcome = commander.servo_robot([0.0, -0.03, 0.0, 0.0, 0.0, 0.0], wait=False, deadman_timeout=1.0)
    assert outcome.state is S.BUSY
    deadline = time.monotonic() + 30.0
    while commander.pose_in_frame_as_xyzrpy()[1] > y0 - 0.02 and time.monotonic() < deadline:
        commander.servo_update([0.0, -0.03, 0.0, 0.0, 0.0, 0.0])     # keeps the deadman happy
        time.sleep(0.05)
    assert commander.get_commander_state() is S.BUSY, commander.get_latest_outcome()
    assert commander.abort_move(wait=True, timeout=20.0) is True
    latest = commander.get_latest_outcome()
    assert latest.state is S.ABORTED and latest.error_code is C.CANCELLED, latest
    assert commander.pose_in_frame_as_xyzrpy()[1] < y0 - 0.015
    with pytest.raises(ValueError, match="servo"):
        commander.servo_update([0.0] * 6)                                  # no servo command any more
    commander.reset_state()
    _expect_error(commander.servo_robot([0.0, 0.0, 0.01], time=1.0), "twist")
    commander.reset_state()
    _expect_error(commander.servo_robot([0.0, 0.0, 0.01, 0.0, 0.0, 0.0], frame="no_such_frame", time=1.0),
                  "no_such_frame")


def _cube_stl(path, half: float) -> str:
    """An ASCII STL cube of edge 2 * half centred on its origin."""
    v = [[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)]
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    lines = ["solid cube"]
    for a, b, c in faces:
        n = np.cross(np.subtract(v[b], v[a]), np.subtract(v[c], v[a]))
        n = n / np.linalg.norm(n)
        lines += [f"facet normal {n[0]} {n[1]} {n[2]}", "outer loop"]
        lines += [f"vertex {v[i][0]} {v[i][1]} {v[i][2]}" for i in (a, b, c)]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid cube")
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_remaining_scene_and_query_functions(commander, tmp_path):
    # Meshes and cylinders are obstacles like boxes: a target inside one is refused, naming it.
    ee = commander.pose_in_frame_as_xyzrpy()
    mesh = _cube_stl(tmp_path / "cube.stl", 0.05)
    name = P + "mesh"
    commander.add_object_to_scene(name, mesh, [2.0, 2.0, 2.0], [ee[0], ee[1] - 0.25, ee[2] - 0.1], [0.0, 0.0, 0.3])
    pose = commander.get_object_pose(name)
    assert isinstance(pose, Pose) and np.allclose(pose.as_xyzrpy(), [ee[0], ee[1] - 0.25, ee[2] - 0.1, 0, 0, 0.3])
    _expect_error(commander.move_to_position(ee[0], ee[1] - 0.25 + 0.08, ee[2] - 0.1), name, code=C.COLLISION)
    commander.reset_state()
    cyl = P + "cylinder"
    commander.add_cylinder_to_scene(cyl, 0.05, 0.3, [0.0, 0.0, 0.5], reference_frame="tank")
    assert np.allclose(commander.get_object_pose_as_xyzrpy(cyl)[:3], [0.75, 0.0, 1.0])
    commander.add_sphere_to_scene(P + "ball", 0.04, [0.3, -0.5, 1.2], rgba=[0.0, 1.0, 0.0, 0.5])
    assert commander.core.get_object(P + "ball").rgba == (0.0, 1.0, 0.0, 0.5)   # the published rgba=
    assert commander.core.get_object(cyl).rgba is None
    assert set(commander.list_object_names()) == {name, cyl, P + "ball"}
    commander.remove_object(cyl)
    assert cyl not in commander.list_object_names()
    commander.set_workspace_walls(-1.0, -1.0, 0.0, 1.5, 1.0, 2.5)
    commander.clear_workspace_walls()
    # Published query names and error-code access.
    assert commander.pose_of_robot_link().pose.as_xyzq() == pytest.approx(commander.pose_in_frame_as_xyzq(), abs=1e-4)
    assert commander.xyzrpy_of_robot_link("tool0") == pytest.approx(commander.pose_in_frame_as_xyzrpy("tool0"),
                                                                     abs=1e-4)
    assert commander.rpy_of_robot_link() == pytest.approx(ee[3:], abs=1e-3)
    assert commander.get_error_code() is C.COLLISION
    assert commander.get_latest_moveit_feedback() == commander.get_latest_outcome()
    # Path constraints can be disabled and enabled again.
    commander.add_path_constraints(JointConstraintSpec("shoulder_pan_joint", -0.2, 0.2))
    commander.disable_path_constraints()
    commander.enable_path_constraints()
    _expect_error(commander.move_to_joint_pose(FAR), "shoulder_pan_joint")
    commander.reset_state()
    with pytest.raises(ValueError):
        commander.add_path_constraints("keep it level")
    commander.set_scaling(velocity=0.5)
    assert commander.get_scaling() == (0.5, 1.0)
    commander.spin()                                           # published startup call: returns at once
    commander.spin(spin_in_thread=False, timeout=0.2)          # blocks while the core runs (bounded here)
