"""Robot agnostic: the in-process core (planning library + PyBullet SimDriver) on a second arm,
the Franka Panda of pybullet_data, from the robot config the setup assistant generates for it.
No CGRAS cell; the driver's joints, start pose and acceleration limits come from that config,
and the UR10's sensors (range finder, camera), whose frames the Panda lacks, are disabled.

Only the GeneralCommander API, the joint-state recorder and forward kinematics are used to check
what the arm did. No test asserts on durations.
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.geometry import transforms as tf
from arm_commander.inprocess.core import InProcessCore
from arm_commander.planning.setup_assistant import RobotConfig, main

S, C = GeneralCommanderStates, CommanderErrorCode
PANDA = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
REST = 1e-3        # rad/s
POS_TOL = 0.005    # m
TRACKING = 0.01    # m


@pytest.fixture(scope="module")
def panda_config(tmp_path_factory):
    out = tmp_path_factory.mktemp("robots") / "panda.yaml"
    assert main(["--urdf", str(PANDA), "--samples", "1500", "--accel-limits", "10", "--output", str(out)]) == 0
    return RobotConfig.load(str(out))


@pytest.fixture(scope="module")
def core(panda_config):
    core = InProcessCore(panda_config.source, cell=None, real_time_factor=5.0, planning_backend="local")
    yield core
    core.shutdown()


@pytest.fixture
def commander(core, panda_config):
    gc = GeneralCommander(core, name="panda")
    assert gc.get_scaling() == (0.1, 0.1)                   # the setup assistant writes MoveIt's 0.1
    gc.set_scaling(1.0, 1.0)  # tests run at full speed; commanders start at the robot config's 0.1
    assert gc.wait_for_ready_to_move(60.0)
    gc.reset_world()
    outcome = gc.move_to_named_pose("home")
    assert outcome.state is S.SUCCEEDED, outcome
    gc.reset_state()
    yield gc
    gc.abort_move(wait=True, timeout=20.0)
    gc.reset_world()


def _ee_path(commander, samples) -> np.ndarray:
    return np.array([commander.core.forward_kinematics(list(s.position))[:3, 3] for s in samples])


def _assert_at(commander, xyz, rpy=None, tol=POS_TOL):
    pose = commander.pose_in_frame_as_xyzrpy()
    assert np.allclose(pose[:3], xyz, atol=tol), f"position {pose[:3]} != {list(xyz)}"
    if rpy is not None:
        err = tf.rotation_angle(tf.rpy_to_matrix(pose[3:]), tf.rpy_to_matrix(rpy))
        assert err < 0.01, f"orientation {pose[3:]} is {err:.4f} rad from {list(rpy)}"


def test_the_robot_config_chooses_the_arm(core, panda_config):
    assert core.joint_names() == JOINTS
    assert core.end_effector_link() == panda_config.end_effector_link
    joints = core.sim_config.joints
    assert joints.names == JOINTS
    # Start configuration: the config's home pose; braking limits: the config's acceleration limits.
    assert np.allclose([joints.initial_positions[n] for n in JOINTS], panda_config.named_pose("home"))
    assert np.allclose([joints.acceleration_limits[n] for n in JOINTS], core.move_group.robot.acceleration_limits)
    assert np.allclose(core.driver.limits.acceleration, core.move_group.robot.acceleration_limits)
    # The UR10's sensor frames do not exist on the Panda: both sensors are off, not broken.
    assert core.sim_driver.range_finder is None and core.sim_driver.camera is None
    assert core.range_reading() is None
    with pytest.raises(RuntimeError, match="no camera"):
        core.sim_driver.capture().result(timeout=10)
    assert core.driver.status.mode.name == "NORMAL", core.driver.status


def test_named_pose_and_joint_pose(commander, panda_config):
    home = panda_config.named_pose("home")
    target = list(home)
    target[0] += 0.4
    target[6] -= 0.3
    outcome = commander.move_to_joint_pose(target)
    assert outcome.state is S.SUCCEEDED, outcome
    assert np.allclose(commander.current_joint_positions_as_list(), target, atol=0.01)
    commander.reset_state()
    outcome = commander.move_to_joint_pose({"panda_joint7": target[6] + 0.3})
    assert outcome.state is S.SUCCEEDED, outcome
    now = commander.current_joint_positions_as_list()
    assert abs(now[6] - target[6] - 0.3) < 0.01 and np.allclose(now[:6], target[:6], atol=0.01)
    commander.reset_state()
    # The named poses are the generated config's.
    assert set(commander.list_named_poses()) >= {"home", "zero"}
    outcome = commander.move_to_named_pose("home")
    assert outcome.state is S.SUCCEEDED, outcome
    assert np.allclose(commander.current_joint_positions_as_list(), home, atol=0.01)


def test_position_moves_planned_and_cartesian(commander):
    start = commander.pose_in_frame_as_xyzrpy()
    outcome = commander.move_to_position(z=start[2] - 0.1)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [start[0], start[1], start[2] - 0.1], start[3:])
    commander.reset_state()
    outcome = commander.move_to_position(y=start[1] + 0.08, cartesian=True)
    assert outcome.state is S.SUCCEEDED, outcome
    _assert_at(commander, [start[0], start[1] + 0.08, start[2] - 0.1], start[3:])
    commander.reset_state()
    begin = np.array(commander.pose_in_frame_as_xyzrpy())
    with commander.core.record_joint_states() as rec:
        outcome = commander.move_displacement(dx=0.06, dz=0.05)
    assert outcome.state is S.SUCCEEDED, outcome
    end = begin[:3] + [0.06, 0.0, 0.05]
    _assert_at(commander, end, begin[3:])
    path = _ee_path(commander, rec.samples()) - begin[:3]
    direction = (end - begin[:3]) / np.linalg.norm(end - begin[:3])
    deviation = np.linalg.norm(path - np.outer(path @ direction, direction), axis=1)
    assert deviation.max() < TRACKING, f"left the straight line by {deviation.max():.4f} m"


def test_generated_poses_lie_inside_the_limits(core, panda_config):
    """The setup assistant's poses keep off the limits (an arm sent to a limit rests a hair past
    it): the Panda's zero has panda_joint4 at -0.01, not on its upper limit 0."""
    from arm_commander.planning.setup_assistant import POSE_LIMIT_MARGIN

    robot = core.move_group.robot
    for name in ("zero", "home"):
        q = np.array(panda_config.named_pose(name))
        assert np.all(q >= robot.lower + POSE_LIMIT_MARGIN - 1e-6), (name, q.tolist())
        assert np.all(q <= robot.upper - POSE_LIMIT_MARGIN + 1e-6), (name, q.tolist())


def test_an_arm_at_rest_on_a_joint_limit_can_move_again(commander, panda_config):
    robot = commander.core.move_group.robot
    home = list(panda_config.named_pose("home"))
    on_limit = list(home)
    on_limit[3] = float(robot.upper[3])  # panda_joint4's upper limit, 0 rad
    assert commander.move_to_joint_pose(on_limit).state is S.SUCCEEDED
    commander.reset_state()
    print(f"at rest {commander.current_joint_positions_as_list()[3] - on_limit[3]:+.3g} rad from the limit")
    along = {"panda_joint1": on_limit[0] + 0.3}  # stays on the limit: planned from it
    outcome = commander.move_to_joint_pose(along)
    assert outcome.state is S.SUCCEEDED, outcome
    commander.reset_state()
    outcome = commander.move_to_joint_pose(home)
    assert outcome.state is S.SUCCEEDED, outcome


def test_a_start_state_outside_the_limits(core, panda_config):
    """A hair past a limit is planned from the limit; clearly outside is refused, naming the joint."""
    from arm_commander.api.requests import MoveRequest
    from arm_commander.moves.move_group import MoveError
    from arm_commander.moves.start_state import START_BOUNDS_TOLERANCE

    home = np.array(panda_config.named_pose("home"))
    upper = float(core.move_group.robot.upper[3])
    start = home.copy()
    start[3] = upper + 1e-6
    plan = core.move_group.plan_move(MoveRequest.joint(list(home)), start)
    assert plan.trajectory.positions[0][3] == upper
    # A cartesian move, from panda_joint1 a hair past its upper limit (not a singular pose).
    past = home.copy()
    past[0] = float(core.move_group.robot.upper[0]) + 1e-6
    plan = core.move_group.plan_move(MoveRequest.displacement_of(dz=-0.03), past)
    assert plan.method == "cartesian" and plan.trajectory.positions[0][0] == past[0] - 1e-6
    start[3] = upper + 2 * START_BOUNDS_TOLERANCE
    with pytest.raises(MoveError, match="start state outside joint limits: panda_joint4"):
        core.move_group.plan_move(MoveRequest.joint(list(home)), start)


def _far(panda_config):
    q = list(panda_config.named_pose("home"))
    q[0] += 1.6
    return q


def test_an_obstacle_changes_the_path(commander, panda_config):
    far = _far(panda_config)
    with commander.core.record_joint_states() as rec:
        assert commander.move_to_joint_pose(far).state is S.SUCCEEDED
    free = _ee_path(commander, rec.samples())
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(free, axis=0), axis=1))))
    mid = free[int(np.searchsorted(arc, arc[-1] / 2))]
    assert min(np.linalg.norm(mid - free[0]), np.linalg.norm(mid - free[-1])) > 0.2
    commander.reset_state()
    assert commander.move_to_named_pose("home").state is S.SUCCEEDED
    commander.reset_state()
    half = 0.06
    commander.add_box_to_scene("panda_obstacle", [2 * half] * 3, list(mid))
    with commander.core.record_joint_states() as rec:
        outcome = commander.move_to_joint_pose(far)
    assert outcome.state is S.SUCCEEDED, outcome
    path = _ee_path(commander, rec.samples())
    assert np.all(np.abs(free - mid) < half, axis=1).any(), "the free path did not cross the box region"
    assert not np.all(np.abs(path - mid) < half, axis=1).any(), "the end-effector went through the obstacle"


def test_abort_during_execution_stops_the_arm(commander, panda_config):
    far = _far(panda_config)
    with commander.core.record_joint_states() as rec:
        outcome = commander.move_to_joint_pose(far, wait=False)
        deadline = time.monotonic() + 60.0
        while True:
            s = rec.samples()
            if s and max(abs(v) for v in s[-1].velocity) > 0.05:
                break
            assert commander.get_commander_state() is S.BUSY, commander.get_latest_outcome()
            assert time.monotonic() < deadline, "the arm never started moving"
            time.sleep(0.005)
        assert commander.abort_move(wait=True, timeout=20.0) is True
    latest = commander.get_latest_outcome()
    assert latest.command_id == outcome.command_id
    assert latest.state is S.ABORTED and latest.error_code is C.CANCELLED, latest
    assert max(abs(v) for v in rec.samples()[-1].velocity) < REST, "abort_move returned while the arm moved"
    with commander.core.record_joint_states() as after:
        time.sleep(0.3)
        deadline = time.monotonic() + 10.0
        while len(after.samples()) < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
    assert len(after.samples()) >= 3
    assert max(max(abs(v) for v in s.velocity) for s in after.samples()) < REST
    assert not np.allclose(commander.current_joint_positions_as_list(), far, atol=0.01), "it was not stopped"


@pytest.mark.parametrize("run, needles, code", [
    (lambda gc: gc.move_to_named_pose("no_such_pose"), ["no_such_pose"], C.UNKNOWN_NAME),
    (lambda gc: gc.move_to_joint_pose([0.0] * 6), ["6"], None),
    (lambda gc: gc.move_to_joint_pose([0.0] * 8), ["8"], None),
    (lambda gc: gc.move_to_joint_pose({"shoulder_pan_joint": 0.0}), ["shoulder_pan_joint"], None),
    (lambda gc: gc.move_to_joint_pose([0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]), ["panda_joint4"], None),
], ids=["unknown-named-pose", "6-joints", "8-joints", "ur10-joint-name", "joint4-out-of-limits"])
def test_bad_input_ends_in_error_naming_the_value(commander, run, needles, code):
    before = commander.current_joint_positions_as_list()
    outcome = run(commander)
    assert outcome.state is S.ABORTED, outcome
    for needle in needles:
        assert needle in outcome.message, f"{needle!r} not named in: {outcome.message}"
    if code is not None:
        assert outcome.error_code is code, outcome
    assert commander.get_commander_state() is S.ABORTED
    commander.reset_state()
    assert np.allclose(commander.current_joint_positions_as_list(), before, atol=1e-3)


def _panda_driver_config(**sensors):
    import dataclasses

    from arm_commander.sim.config import JointsConfig, SimDriverConfig

    joints = JointsConfig(names=JOINTS, initial_positions={n: 0.0 for n in JOINTS},
                          acceleration_limits={n: 10.0 for n in JOINTS})
    joints.initial_positions.update(panda_joint4=-1.5, panda_joint6=1.5)
    config = SimDriverConfig().replace(joints=joints)
    # The closed fingers always touch (the core takes such pairs from the robot config).
    config = config.replace(safety=dataclasses.replace(
        config.safety, allowed_contacts=(("panda_leftfinger", "panda_rightfinger"),)))
    return config.replace(**sensors)


def test_sensor_frames_the_robot_lacks(panda_config):
    """The default frames are simply absent on the Panda (sensors off); a frame that is asked for
    and missing is a configuration error naming it; an empty frame disables the sensor."""
    import dataclasses

    from arm_commander.sim.config import ConfigError
    from arm_commander.sim.driver import SimDriver

    urdf = PANDA.read_text()
    base = _panda_driver_config()
    d = SimDriver(base, urdf, urdf_dir=str(PANDA.parent))
    try:
        assert d.range_finder is None and d.camera is None
    finally:
        d.close()
    bad = base.replace(range_finder=dataclasses.replace(base.range_finder, frame="panda_laser"))
    with pytest.raises(ConfigError, match="'panda_laser'"):
        SimDriver(bad, urdf, urdf_dir=str(PANDA.parent))
    on_hand = base.replace(range_finder=dataclasses.replace(base.range_finder, frame="panda_hand"),
                           camera=dataclasses.replace(base.camera, frame=""))
    d = SimDriver(on_hand, urdf, urdf_dir=str(PANDA.parent))
    try:
        assert d.range_finder is not None and d.range_finder.frame == "panda_hand" and d.camera is None
    finally:
        d.close()


def test_driver_joints_that_are_not_the_robots_are_refused(panda_config):
    with pytest.raises(ValueError, match="shoulder_pan_joint"):
        InProcessCore(panda_config.source, cell=None, planning_backend="local",
                      sim_config={"joints": {"initial_positions": {
                          "shoulder_pan_joint": 0.1, "shoulder_lift_joint": -1.5708, "elbow_joint": 1.5708,
                          "wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708, "wrist_3_joint": 0.0}}})


# ------------------------------------------------------------- one collision geometry, planner and sim
def test_states_the_planner_calls_free_touch_nothing_in_the_sim(core, panda_config):
    """The planner's self-collision check (coal, convex hulls of the URDF's collision meshes,
    SELF_COLLISION_MARGIN) against the simulator's (PyBullet, the same meshes): over random
    states, none the planner accepts is in self-contact in the sim (without the margin: 28 of
    3000, up to 2 mm deep)."""
    from arm_commander.inprocess.driver_setup import driver_joints_for
    from arm_commander.sim.config import SimDriverConfig
    from arm_commander.sim.driver import SimDriver

    robot = core.move_group.robot
    config = driver_joints_for(SimDriverConfig(), panda_config, robot)
    config = config.replace(range_finder=dataclasses.replace(config.range_finder, frame=""),
                            camera=dataclasses.replace(config.camera, frame=""))
    sim = SimDriver(config, PANDA.read_text(), urdf_dir=str(PANDA.parent))
    rng = np.random.default_rng(7)
    free = touching = 0
    try:
        w = sim.world
        for _ in range(1500):
            q = robot.random_configuration(rng)
            if not core.move_group.state_validity(q).valid:
                continue
            free += 1
            for j, v in zip(w.joints, q, strict=True):
                w.client.resetJointState(w.robot, j, float(v), 0.0)
            w.client.performCollisionDetection()
            contacts = sim.contacts.current_contacts()
            if contacts:
                touching += 1
                print("sim contact in a planner-free state:", np.round(q, 3).tolist(), contacts)
    finally:
        sim.close()
    print(f"{free} planner-free states of 1500, {touching} in contact in the sim")
    assert free > 300 and touching == 0


def test_random_planned_moves_end_in_no_protective_stop(commander):
    robot = commander.core.move_group.robot
    rng = np.random.default_rng(11)
    done, stops = 0, []
    for _ in range(60):
        if done == 8:
            break
        q = robot.random_configuration(rng)
        if not commander.core.move_group.state_validity(q).valid:
            continue
        outcome = commander.move_to_joint_pose(list(q))
        commander.reset_state()
        if outcome.state is S.SUCCEEDED:
            done += 1
        elif "PROTECTIVE_STOP" in outcome.message or "contact" in outcome.message:
            stops.append(outcome.message)
            assert commander.reset_robot()[0]
            done += 1
    print(f"{done} random moves, {len(stops)} protective stops")
    assert done == 8 and not stops, stops


def test_a_protective_stop_is_left_through_the_commander(commander, panda_config):
    """reset_state() (the published reset) does not unlock a protective stop: the next move is
    refused naming reset_robot(), which unlocks it through the driver's dashboard."""
    far = _far(panda_config)
    outcome = commander.move_to_joint_pose(far, wait=False)
    deadline = time.monotonic() + 60.0
    while max(abs(v) for v in commander.core.joint_state_history()[-1].velocity) < 0.05:
        assert commander.get_commander_state() is S.BUSY, commander.get_latest_outcome()
        assert time.monotonic() < deadline, "the arm never started moving"
        time.sleep(0.01)
    commander.core.sim_driver.trigger_protective_stop("test: protective stop")
    assert commander.wait_for_busy_end(60.0) is S.ABORTED, commander.get_latest_outcome()
    assert commander.get_latest_outcome().command_id == outcome.command_id
    commander.reset_state()
    refused = commander.move_to_named_pose("home")
    assert refused.state is S.ABORTED and "reset_robot()" in refused.message, refused
    commander.reset_state()
    ok, message = commander.reset_robot()
    assert ok and "unlock_protective_stop" in message, message
    assert commander.move_to_named_pose("home").state is S.SUCCEEDED
