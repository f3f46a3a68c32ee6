"""SimDriver without ROS: real PyBullet, the real URDF and the real CGRAS cell.

Each test builds a fresh driver and steps it unpaced (run_for); assertions are on sim-time
behaviour only (positions, velocities, outcomes, messages), never on wall-clock speed.
"""
from __future__ import annotations

import math
from typing import List

import numpy as np
import pytest

from arm_commander.sim.config import ConfigError, SimDriverConfig
from arm_commander.sim.driver import DriverListener, SimDriver
from arm_commander.sim.motion import GoalStatus
from arm_commander.sim.safety import SafetyMode
from arm_commander.sim.trajectory import ErrorCode, JointTolerance, TrajectoryCommand, TrajectoryGoal, TrajectoryPoint
from cgras.cell import cell_description, load_cell
from sim_test_helpers import CELL_CONFIG, HOME, JOINTS, URDF, Kinematics, camera_over_tile, travel_time


class Recorder(DriverListener):
    """Keeps everything the driver reports."""

    def __init__(self):
        self.accepted, self.rejected, self.finished = [], [], []
        self.joint_states: List[tuple] = []
        self.ranges, self.statuses, self.command_statuses, self.feedback = [], [], [], []

    def on_goal_accepted(self, goal_id):
        self.accepted.append(goal_id)

    def on_goal_rejected(self, goal_id, code, message):
        self.rejected.append((goal_id, code, message))

    def on_goal_finished(self, outcome):
        self.finished.append(outcome)

    def on_goal_feedback(self, goal_id, feedback):
        self.feedback.append(feedback)

    def on_joint_state(self, time, names, m):
        self.joint_states.append((time, m.position.copy(), m.velocity.copy(), m.effort.copy()))

    def on_range(self, time, distance):
        self.ranges.append((time, distance))

    def on_status(self, time, status):
        self.statuses.append(status)

    def on_command_status(self, time, accepted, message):
        self.command_statuses.append((accepted, message))

    def outcome(self, goal_id):
        found = [o for o in self.finished if o.goal_id == goal_id]
        return found[-1] if found else None


@pytest.fixture(scope="module")
def cell():
    return load_cell(CELL_CONFIG)


@pytest.fixture(scope="module")
def kin():
    return Kinematics()


@pytest.fixture(scope="module")
def texture_dir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("textures"))


@pytest.fixture
def make_driver(cell, texture_dir):
    drivers = []

    def make(config: SimDriverConfig = None, **kwargs):
        config = (config or SimDriverConfig()).replace(texture_dir=texture_dir)
        rec = Recorder()
        driver = SimDriver(config, URDF.read_text(), rec, cell=cell_description(cell, texture_dir), **kwargs)
        drivers.append(driver)
        driver.run_for(0.05)  # settle under gravity
        return driver, rec
    yield make
    for d in drivers:
        d.close()


@pytest.fixture
def driver(make_driver):
    return make_driver()


def move(q0, q1, duration, start_time=None) -> TrajectoryCommand:
    """Two-point cubic trajectory from rest to rest."""
    zeros = (0.0,) * 6
    return TrajectoryCommand.of(JOINTS, [TrajectoryPoint(0.0, tuple(q0), zeros),
                                         TrajectoryPoint(duration, tuple(q1), zeros)], start_time)


def run_until(driver, predicate, timeout):
    end = driver.time + timeout
    while driver.time < end:
        driver.step()
        if predicate():
            return True
    return False


def position(driver):
    return driver.measurement.position.copy()


def target_over_tile(kin, cell, tile, height):
    return kin.ik("camera_optical_frame", camera_over_tile(cell, *tile, height), HOME)


# ----------------------------------------------------------------------------------- goals


def test_goal_reaches_its_final_point_within_tolerance(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (1, 1), 0.10)
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, travel_time(HOME, q1, 1.0))))
    assert run_until(d, lambda: rec.outcome("g") is not None, 10.0)
    outcome = rec.outcome("g")
    assert rec.accepted == ["g"]
    assert outcome.status is GoalStatus.SUCCEEDED and outcome.error_code is ErrorCode.SUCCESSFUL
    assert np.max(np.abs(position(d) - q1)) < d.config.tolerances.goal_position
    # Tracking along the way: the measured state follows the interpolated reference closely.
    errors = [np.max(np.abs(f.desired[0] - f.actual_position)) for f in rec.feedback]
    assert len(errors) > 10 and max(errors) < 1e-3
    # The camera is where the IK put it (PyBullet's FK agrees with Pinocchio's).
    cam, _ = d.world.link_pose("camera_optical_frame")
    np.testing.assert_allclose(cam, camera_over_tile(cell, 1, 1, 0.10)[:3, 3], atol=2e-3)


def test_joint_states_every_8_ms_of_sim_time_with_efforts(driver):
    d, rec = driver
    rec.joint_states.clear()
    d.run_for(1.0)
    times = np.array([s[0] for s in rec.joint_states])
    assert len(times) == 125
    np.testing.assert_allclose(np.diff(times), 0.008, atol=1e-9)
    # Holding the arm against gravity takes torque on the shoulder lift.
    assert abs(rec.joint_states[-1][3][1]) > 10.0


def test_new_goal_preempts_the_active_one(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (0, 0), 0.12)
    q2 = target_over_tile(kin, cell, (2, 3), 0.12)
    d.submit_goal("first", TrajectoryGoal(move(position(d), q1, 3.0)))
    d.run_for(1.0)
    # A single point at t > 0: spliced from the current (moving) state, like ros_control.
    d.submit_goal("second", TrajectoryGoal(TrajectoryCommand.of(JOINTS, [TrajectoryPoint(3.0, tuple(q2), (0.0,) * 6)])))
    d.step()
    first = rec.outcome("first")
    assert first.status is GoalStatus.PREEMPTED and "preempted by a new goal (second)" in first.message
    assert run_until(d, lambda: rec.outcome("second") is not None, 6.0)
    assert rec.outcome("second").status is GoalStatus.SUCCEEDED
    assert np.max(np.abs(position(d) - q2)) < 0.005


def test_cancel_brakes_within_the_limits_then_reports_preempted(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (2, 0), 0.10)
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 2.0)))
    d.run_for(1.0)  # mid-way: the fastest part of the cubic
    v_before = np.abs(d.measurement.velocity).max()
    assert v_before > 0.3
    rec.joint_states.clear()
    d.cancel_goal("g")
    assert run_until(d, lambda: rec.outcome("g") is not None, 3.0)
    outcome = rec.outcome("g")
    assert outcome.status is GoalStatus.PREEMPTED and "cancelled" in outcome.message
    # When the result comes, the arm is at rest ...
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)
    # ... and it braked no harder than the cancel deceleration allows (2 % for the motors' lag).
    t = np.array([s[0] for s in rec.joint_states])
    v = np.array([s[2] for s in rec.joint_states])
    accel = np.abs(np.diff(v, axis=0)) / np.diff(t)[:, None]
    allowed = d.limits.acceleration * d.config.stop.cancel_deceleration_scale
    assert np.all(accel.max(axis=0) <= allowed * 1.02)
    d.run_for(0.5)
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)  # and stays at rest


def test_abort_goal_brakes_like_a_cancel_then_reports_aborted_with_the_reason(driver, kin, cell):
    """The orphan watchdog's call: the owner of the goal is gone."""
    d, rec = driver
    q0 = position(d)
    q1 = target_over_tile(kin, cell, (2, 1), 0.10)
    d.submit_goal("orphan", TrajectoryGoal(move(q0, q1, 2.0)))
    d.run_for(1.0)
    assert np.abs(d.measurement.velocity).max() > 0.3
    d.abort_goal("someone else's", "owner gone")  # not the active goal: ignored
    d.abort_goal("orphan", "the goal's owner /client is gone")
    assert run_until(d, lambda: rec.outcome("orphan") is not None, 3.0)
    outcome = rec.outcome("orphan")
    assert outcome.status is GoalStatus.ABORTED and "/client is gone" in outcome.message
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)
    assert np.abs(position(d) - q1).max() > 0.05  # stopped short of the target
    d.run_for(0.5)
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)


@pytest.mark.parametrize("kind", ["names", "limits", "velocity", "times", "nan", "start", "too_fast", "tolerance"])
def test_invalid_goal_is_rejected_without_motion(driver, kind):
    d, rec = driver
    q0 = position(d)
    q1 = q0 + 0.3
    names = list(JOINTS)
    points = [TrajectoryPoint(0.0, tuple(q0), (0.0,) * 6), TrajectoryPoint(2.0, tuple(q1), (0.0,) * 6)]
    path_tolerance = ()
    expected_code, fragment = ErrorCode.INVALID_GOAL, ""
    if kind == "names":
        names[1] = "shoulder_lift"
        expected_code, fragment = ErrorCode.INVALID_JOINTS, "unknown joint name(s) ['shoulder_lift']"
    elif kind == "limits":
        q_bad = q1.copy()
        q_bad[2] = 3.5
        points[1] = TrajectoryPoint(2.0, tuple(q_bad), (0.0,) * 6)
        fragment = "position of elbow_joint 3.5 rad is outside its limits"
    elif kind == "velocity":
        points[1] = TrajectoryPoint(2.0, tuple(q1), (0.0, 0.0, 0.0, 0.0, 0.0, 4.0))
        fragment = "velocity of wrist_3_joint 4 rad/s exceeds its limit 3.2"
    elif kind == "times":
        points[1] = TrajectoryPoint(0.0, tuple(q1), (0.0,) * 6)
        fragment = "must increase strictly"
    elif kind == "nan":
        points[1] = TrajectoryPoint(2.0, tuple(q1[:5]) + (math.nan,), (0.0,) * 6)
        fragment = "positions of wrist_3_joint: expected a finite number, got nan"
    elif kind == "start":
        points[0] = TrajectoryPoint(0.0, tuple(q0 + np.array([0, 0, 0.2, 0, 0, 0])), (0.0,) * 6)
        fragment = "start point differs from the current state: elbow_joint"
    elif kind == "too_fast":
        points[1] = TrajectoryPoint(0.05, tuple(q1), (0.0,) * 6)
        fragment = "interpolated velocity of shoulder_pan_joint reaches"
    elif kind == "tolerance":
        path_tolerance = (JointTolerance("elbow", 0.1),)
        expected_code, fragment = ErrorCode.INVALID_JOINTS, "path_tolerance[0] names unknown joint 'elbow'"
    d.submit_goal("bad", TrajectoryGoal(TrajectoryCommand.of(names, points), path_tolerance=path_tolerance))
    d.run_for(1.0)
    assert rec.accepted == [] and len(rec.rejected) == 1
    _, code, message = rec.rejected[0]
    assert code is expected_code and fragment in message, message
    assert np.max(np.abs(position(d) - q0)) < 1e-5
    assert np.max(np.abs(d.measurement.velocity)) < 1e-3


def test_path_tolerance_violation_aborts_and_brakes(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (1, 2), 0.12)
    tight = tuple(JointTolerance(n, 1e-7) for n in JOINTS)  # below the motors' tracking error
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 2.0), path_tolerance=tight))
    assert run_until(d, lambda: rec.outcome("g") is not None, 4.0)
    outcome = rec.outcome("g")
    assert outcome.status is GoalStatus.ABORTED and outcome.error_code is ErrorCode.PATH_TOLERANCE_VIOLATED
    assert "path tolerance violated" in outcome.message and "position error" in outcome.message
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)
    assert np.max(np.abs(position(d) - q1)) > 0.05  # it did not carry on to the goal


def test_goal_tolerance_violation(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (1, 2), 0.12)
    impossible = tuple(JointTolerance(n, 1e-12) for n in JOINTS)  # gravity sag is larger
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 2.0), goal_tolerance=impossible,
                                      goal_time_tolerance=0.1))
    assert run_until(d, lambda: rec.outcome("g") is not None, 4.0)
    outcome = rec.outcome("g")
    assert outcome.status is GoalStatus.ABORTED and outcome.error_code is ErrorCode.GOAL_TOLERANCE_VIOLATED
    assert "goal_time_tolerance 0.1 s" in outcome.message
    assert np.max(np.abs(position(d) - q1)) < 1e-3  # it got there, just not within 1e-12


# ----------------------------------------------------------------------------------- streaming


def test_streamed_command_replaces_the_goal_in_progress(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (0, 0), 0.12)
    q2 = target_over_tile(kin, cell, (0, 3), 0.12)
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 3.0)))
    d.run_for(1.0)
    # Relative to "now" (zero stamp), the first point in the future: spliced from the current state.
    d.stream(TrajectoryCommand.of(JOINTS, [TrajectoryPoint(2.5, tuple(q2), (0.0,) * 6)]))
    d.step()
    outcome = rec.outcome("g")
    assert outcome.status is GoalStatus.PREEMPTED and "command" in outcome.message
    assert rec.command_statuses[-1][0] is True
    d.run_for(3.0)
    assert np.max(np.abs(position(d) - q2)) < 0.005
    assert not d.status.moving


def test_bad_streamed_command_is_rejected_and_does_not_move(driver):
    d, rec = driver
    q0 = position(d)
    q_bad = q0.copy()
    q_bad[0] = 7.0
    d.stream(TrajectoryCommand.of(JOINTS, [TrajectoryPoint(1.0, tuple(q_bad))]))
    d.run_for(1.0)
    accepted, message = rec.command_statuses[-1]
    assert not accepted and "shoulder_pan_joint 7 rad is outside its limits" in message
    assert np.max(np.abs(position(d) - q0)) < 1e-5


def test_empty_streamed_command_stops_the_motion(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (2, 2), 0.12)
    d.stream(move(position(d), q1, 2.0))
    d.run_for(1.0)
    d.stream(TrajectoryCommand.of(JOINTS, []))
    d.run_for(1.0)
    assert not d.status.moving and np.all(np.abs(d.measurement.velocity) < 1e-3)
    assert np.max(np.abs(position(d) - q1)) > 0.05


# ----------------------------------------------------------------------------------- safety


def test_driving_into_the_tank_is_a_protective_stop_until_reset(driver, kin, cell):
    d, rec = driver
    above = target_over_tile(kin, cell, (1, 1), 0.10)
    d.submit_goal("down", TrajectoryGoal(move(position(d), above, 3.0)))
    assert run_until(d, lambda: rec.outcome("down") is not None, 5.0)
    below_floor = target_over_tile(kin, cell, (1, 1), -0.05)
    d.submit_goal("crash", TrajectoryGoal(move(position(d), below_floor, 2.0)))
    assert run_until(d, lambda: rec.outcome("crash") is not None, 5.0)
    outcome = rec.outcome("crash")
    assert outcome.status is GoalStatus.ABORTED
    assert "PROTECTIVE_STOP" in outcome.message and "camera_housing touched tank" in outcome.message
    assert d.status.mode is SafetyMode.PROTECTIVE_STOP and "camera_housing touched tank" in d.status.message
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)
    # The housing's front face stopped at the tank floor (plus at most a few mm of squash).
    tip, _ = d.world.link_pose("ee_tip")
    floor_z = cell.tank_pose(True)[2, 3]
    assert floor_z - 0.01 < tip[2] < floor_z + 0.01

    # Refused until reset.
    d.submit_goal("refused", TrajectoryGoal(move(position(d), above, 2.0)))
    d.step()
    _, code, message = rec.rejected[-1]
    assert code is ErrorCode.INVALID_GOAL and "PROTECTIVE_STOP" in message and "reset" in message
    d.stream(move(position(d), above, 2.0))
    d.step()
    assert rec.command_statuses[-1][0] is False

    future = d.reset()
    d.step()
    ok, message = future.result(timeout=0)
    assert ok and d.status.mode is SafetyMode.NORMAL
    # Backing out is allowed although the housing still touches the floor.
    d.submit_goal("out", TrajectoryGoal(move(position(d), above, 2.0)))
    assert run_until(d, lambda: rec.outcome("out") is not None, 5.0)
    assert rec.outcome("out").status is GoalStatus.SUCCEEDED
    assert d.status.mode is SafetyMode.NORMAL


def test_self_collision_is_a_protective_stop(driver):
    d, rec = driver
    folded = HOME.copy()
    folded[2] = 2.9  # the forearm folds the camera into the pedestal
    d.submit_goal("fold", TrajectoryGoal(move(position(d), folded, 2.0)))
    assert run_until(d, lambda: rec.outcome("fold") is not None, 5.0)
    outcome = rec.outcome("fold")
    assert outcome.status is GoalStatus.ABORTED
    assert "robot_pedestal touched camera_housing" in outcome.message
    assert d.status.mode is SafetyMode.PROTECTIVE_STOP


def test_stop_service_halts_and_refuses_until_reset(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (2, 0), 0.10)
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 2.0)))
    d.run_for(1.0)
    d.request_stop()
    assert run_until(d, lambda: rec.outcome("g") is not None, 2.0)
    assert rec.outcome("g").status is GoalStatus.ABORTED and "stop service" in rec.outcome("g").message
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)
    assert d.status.mode is SafetyMode.PROTECTIVE_STOP
    future = d.reset()
    d.step()
    assert future.result(timeout=0)[0] and d.status.mode is SafetyMode.NORMAL


def test_estop_halts_and_reset_needs_release(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (2, 0), 0.10)
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 2.0)))
    d.run_for(1.0)
    d.set_estop(True)
    assert run_until(d, lambda: rec.outcome("g") is not None, 2.0)
    assert rec.outcome("g").status is GoalStatus.ABORTED and "ESTOP" in rec.outcome("g").message
    assert d.status.mode is SafetyMode.ESTOP
    held = position(d)
    d.submit_goal("refused", TrajectoryGoal(move(held, q1, 2.0)))
    future = d.reset()
    d.run_for(0.5)
    assert rec.rejected[-1][0] == "refused"
    ok, message = future.result(timeout=0)
    assert not ok and "still engaged" in message
    assert np.max(np.abs(position(d) - held)) < 1e-4
    d.set_estop(False)
    d.step()
    assert d.status.mode is SafetyMode.ESTOP  # release alone does not resume
    future = d.reset()
    d.step()
    assert future.result(timeout=0)[0] and d.status.mode is SafetyMode.NORMAL
    d.submit_goal("after", TrajectoryGoal(move(position(d), q1, 2.0)))
    assert run_until(d, lambda: rec.outcome("after") is not None, 4.0)
    assert rec.outcome("after").status is GoalStatus.SUCCEEDED


def test_start_in_contact_is_refused(cell, texture_dir):
    config = SimDriverConfig().replace(texture_dir=texture_dir)
    folded = dict(config.joints.initial_positions, elbow_joint=2.9)
    config = config.replace(joints=type(config.joints)(config.joints.names, folded, config.joints.acceleration_limits))
    with pytest.raises(ConfigError, match="the arm starts in contact: .*robot_pedestal touched camera_housing"):
        SimDriver(config, URDF.read_text(), cell=cell_description(cell, texture_dir))


# ----------------------------------------------------------------------------------- sensors


def expected_range_to_tank_floor(kin, cell, q):
    """Distance along the range finder's x axis to the (true) tank floor plane, from Pinocchio."""
    T = kin.frame_pose(q, "range_finder_frame")
    origin, beam = T[:3, 3], T[:3, 0]
    tank = cell.tank_pose(True)
    normal, point = tank[:3, 2], tank[:3, 3]
    return float(np.dot(point - origin, normal) / np.dot(beam, normal))


@pytest.mark.parametrize("tile, height", [((1, 1), 0.10), ((0, 3), 0.25), ((2, 0), 0.40)])
def test_range_finder_hits_the_tank_floor_through_water_and_tiles(driver, kin, cell, tile, height):
    d, rec = driver
    q1 = target_over_tile(kin, cell, tile, height)
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 3.0)))
    assert run_until(d, lambda: rec.outcome("g") is not None, 5.0)
    rec.ranges.clear()
    d.run_for(0.2)
    times = [t for t, _ in rec.ranges]
    assert len(times) == 4 and np.allclose(np.diff(times), 0.05)  # 20 Hz of sim time
    measured = rec.ranges[-1][1]
    expected = expected_range_to_tank_floor(kin, cell, position(d))
    assert abs(measured - expected) < 0.005, (measured, expected)
    assert abs(expected - height) < 0.01  # and it is the floor under the tile, not the water surface


def test_range_finder_reads_inf_beyond_max_range(make_driver):
    d, rec = make_driver(SimDriverConfig().replace(range_finder=type(SimDriverConfig().range_finder)(max_range=0.3)))
    d.run_for(0.1)
    assert rec.ranges and rec.ranges[-1][1] == math.inf  # the tank floor is 0.8 m below HOME


def test_camera_projection_matches_camera_info(make_driver, kin):
    """A small red marker placed in view appears where K projects it (x right, y down)."""
    marker_optical = np.array([0.05, 0.03, 0.30])  # right of and below the optical axis, 0.3 m ahead
    T_cam = kin.frame_pose(HOME, "camera_optical_frame")
    marker_world = T_cam[:3, :3] @ marker_optical + T_cam[:3, 3]

    def add_marker(world):
        c = world.client
        shape = c.createVisualShape(c.GEOM_SPHERE, radius=0.006, rgbaColor=[1, 0, 0, 1])
        world.add_body_name(c.createMultiBody(0, -1, shape, basePosition=marker_world.tolist()), "marker")

    d, _ = make_driver(add_bodies=add_marker)
    future = d.capture()
    d.step()
    image = future.result(timeout=0)
    assert image.rgb.shape == (480, 640, 3) and image.rgb.dtype == np.uint8
    red = (image.rgb[:, :, 0] > 180) & (image.rgb[:, :, 1] < 60) & (image.rgb[:, :, 2] < 60)
    assert red.sum() > 20
    rows, cols = np.nonzero(red)
    u, v = image.model.project(marker_optical)
    assert abs(cols.mean() - u) < 1.5 and abs(rows.mean() - v) < 1.5
    K = image.model.K()
    assert K[2] == 319.5 and K[5] == 239.5 and K[0] == pytest.approx(240 / math.tan(math.radians(30)))


def test_images_over_two_tiles_differ_and_are_tinted_under_water(driver, kin, cell):
    d, rec = driver
    images = []
    for tile in ((0, 0), (2, 3)):
        q = target_over_tile(kin, cell, tile, 0.10)
        d.submit_goal(tile, TrajectoryGoal(move(position(d), q, 3.0)))
        assert run_until(d, lambda tile=tile: rec.outcome(tile) is not None, 5.0)
        future = d.capture()
        d.step()
        images.append(future.result(timeout=0).rgb.astype(float))
    a, b = images
    assert a.std() > 20 and b.std() > 20  # textured, not a flat colour
    assert np.abs(a - b).mean() > 20      # different tiles
    # The camera is under water: the image leans towards the water colour (blue over red).
    water = np.array(cell.tank.water_rgba[:3])
    d.camera.post_processors = ()  # the water plug-in's tint off
    future = d.capture()
    d.step()
    clear = future.result(timeout=0).rgb.astype(float)
    shift = (b - clear).reshape(-1, 3).mean(axis=0)
    assert np.dot(shift, water - water.mean()) > 0


def test_command_with_a_future_start_waits_for_it(driver, kin, cell):
    d, rec = driver
    q0 = position(d)
    q1 = target_over_tile(kin, cell, (1, 0), 0.15)
    start = d.time + 0.5
    d.stream(move(q0, q1, 2.0, start_time=start))
    d.run_for(0.4)
    assert np.max(np.abs(position(d) - q0)) < 1e-4  # holding until the stamp
    d.run_for(0.3)
    assert np.max(np.abs(position(d) - q0)) > 1e-3  # then moving
    assert run_until(d, lambda: not d.status.moving, 3.0)
    assert np.max(np.abs(position(d) - q1)) < 0.005


def test_status_reports_mode_changes_and_motion(driver, kin, cell):
    d, rec = driver
    q1 = target_over_tile(kin, cell, (1, 0), 0.15)
    d.submit_goal("g", TrajectoryGoal(move(position(d), q1, 1.0)))
    d.run_for(0.5)
    assert rec.statuses[-1].moving and rec.statuses[-1].mode is SafetyMode.NORMAL
    d.request_stop()
    d.run_for(1.0)
    modes = [s.mode for s in rec.statuses]
    assert SafetyMode.PROTECTIVE_STOP in modes
    assert rec.statuses[-1] == d.status and not d.status.moving
    # Re-published periodically even without changes (status_rate 2 Hz).
    count = len(rec.statuses)
    d.run_for(1.0)
    assert len(rec.statuses) - count == 2
