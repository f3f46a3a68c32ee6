"""MultiRobotSim without ROS: two prefixed UR10s (urdf/multi, arm2 at x = 1.5 m facing arm1) and
the real CGRAS cell in ONE PyBullet world with one clock; real PyBullet, stepped unpaced."""
from __future__ import annotations

import numpy as np
import pytest

from arm_commander.sim.config import ConfigError, SimDriverConfig
from arm_commander.sim.driver import DriverListener
from arm_commander.sim.motion import GoalStatus
from arm_commander.sim.multi import MultiRobotSim, RobotSpec, prefix_driver_config
from arm_commander.sim.safety import SafetyMode
from arm_commander.sim.trajectory import TrajectoryCommand, TrajectoryGoal, TrajectoryPoint
from arm_commander.validation.config_loader import read_yaml_file
from cgras.cell import cell_description, load_cell
from sim_test_helpers import CELL_CONFIG, DRIVER_CONFIG, HOME, JOINTS, REPO

ARMS = ("arm1", "arm2")
# arm1 swings towards arm2 (pan -0.3, shoulder and elbow +-1.2): its wrist meets arm2's forearm
# at about 60 % of the way (arm2 at HOME).
INTO_ARM2 = np.array([-0.3, -1.2, 1.2, -1.5708, -1.5708, 0.0])
SMALL = HOME + np.array([0.2, 0.1, -0.1, 0.0, 0.0, 0.0])


class Recorder(DriverListener):
    def __init__(self):
        self.times, self.names, self.positions, self.finished, self.logs = [], [], [], [], []

    def on_joint_state(self, time, names, m):
        self.times.append(time)
        self.names = tuple(names)
        self.positions.append(m.position.copy())

    def on_goal_finished(self, outcome):
        self.finished.append(outcome)

    def on_log(self, level, message):
        self.logs.append((level, message))

    def outcome(self, goal_id):
        found = [o for o in self.finished if o.goal_id == goal_id]
        return found[-1] if found else None


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    return cell_description(load_cell(CELL_CONFIG), str(tmp_path_factory.mktemp("textures")))


@pytest.fixture(scope="module")
def config():
    return SimDriverConfig.from_mapping(read_yaml_file(str(DRIVER_CONFIG)) or {}, "sim_driver.yaml")


@pytest.fixture
def sim(cell, config):
    specs = [RobotSpec(n, config, (REPO / "urdf" / "multi" / f"{n}_ur10_camera.urdf").read_text(),
                       str(REPO / "urdf" / "multi"), Recorder(), prefix=f"{n}_") for n in ARMS]
    s = MultiRobotSim(specs, cell=cell)
    s.recorders = {spec.name: spec.listener for spec in specs}
    s.run_for(0.05)
    yield s
    s.close()


def move(prefix, q0, q1, duration):
    zeros = (0.0,) * 6
    return TrajectoryCommand.of(tuple(prefix + j for j in JOINTS), [TrajectoryPoint(0.0, tuple(q0), zeros),
                                                                    TrajectoryPoint(duration, tuple(q1), zeros)])


def q(sim, name):
    return sim.drivers[name].measurement.position.copy()


def test_one_world_one_clock_prefixed_robots(sim):
    d1, d2 = sim.drivers["arm1"], sim.drivers["arm2"]
    assert d1.world.client is d2.world.client is sim.client
    assert d1.time == d2.time == sim.time
    r1, r2 = sim.recorders["arm1"], sim.recorders["arm2"]
    assert r1.names[0] == "arm1_shoulder_pan_joint" and r2.names[0] == "arm2_shoulder_pan_joint"
    assert r1.times == r2.times
    # Each robot's sensors ride on its own links.
    assert d1.camera is not None and d2.camera is not None
    future = d2.capture()
    sim.step()
    assert future.result(timeout=1).frame == "arm2_camera_optical_frame"
    # The bases are where the URDFs put them: arm2's base 1.5 m along x from arm1's.
    p1, _ = d1.world.link_pose("arm1_base_link")
    p2, _ = d2.world.link_pose("arm2_base_link")
    assert np.allclose(p2 - p1, [1.5, 0.0, 0.0], atol=1e-6)
    # The cell was built once, the fixed cameras are served once.
    assert d1.cell_bodies is d2.cell_bodies
    assert not d2.fixed_camera_specs()


def test_trajectory_of_one_leaves_the_other_at_rest(sim):
    before = q(sim, "arm2")
    d1 = sim.drivers["arm1"]
    d1.submit_goal("g1", TrajectoryGoal(move("arm1_", q(sim, "arm1"), SMALL, 1.0)))
    sim.run_for(1.5)
    assert sim.recorders["arm1"].outcome("g1").status is GoalStatus.SUCCEEDED
    assert np.allclose(q(sim, "arm1"), SMALL, atol=0.01)
    assert np.allclose(q(sim, "arm2"), before, atol=1e-4)
    assert sim.drivers["arm2"].status.mode is SafetyMode.NORMAL


@pytest.mark.parametrize("what", ["protective_stop", "estop"])
def test_a_stop_of_one_leaves_the_other_running(sim, what):
    d1, d2 = sim.drivers["arm1"], sim.drivers["arm2"]
    d2.submit_goal("g2", TrajectoryGoal(move("arm2_", q(sim, "arm2"), SMALL, 1.5)))
    sim.run_for(0.2)
    if what == "estop":
        d1.set_estop(True)
    else:
        d1.trigger_protective_stop("test stop")
    sim.run_for(1.6)
    assert d1.status.mode is (SafetyMode.ESTOP if what == "estop" else SafetyMode.PROTECTIVE_STOP)
    assert d2.status.mode is SafetyMode.NORMAL
    assert sim.recorders["arm2"].outcome("g2").status is GoalStatus.SUCCEEDED
    if what == "estop":
        d1.set_estop(False)
    future = d1.reset()
    sim.run_for(0.1)
    ok, message = future.result(timeout=1)
    assert ok, message
    assert d1.status.mode is SafetyMode.NORMAL and d2.status.mode is SafetyMode.NORMAL


def test_contact_between_the_arms_stops_both_naming_the_other(sim):
    d1 = sim.drivers["arm1"]
    d1.submit_goal("g1", TrajectoryGoal(move("arm1_", q(sim, "arm1"), INTO_ARM2, 3.0)))
    sim.run_for(3.5)
    assert sim.recorders["arm1"].outcome("g1").status is GoalStatus.ABORTED
    for me, other in (("arm1", "arm2"), ("arm2", "arm1")):
        status = sim.drivers[me].status
        print(me, status.message)
        assert status.mode is SafetyMode.PROTECTIVE_STOP, (me, status)
        assert "contact" in status.message and f"{other}/{other}_" in status.message, (me, status.message)
        assert status.message.split(" touched ")[0].split()[-1].startswith(f"{me}_"), status.message
    # arm2 was never commanded: it stays where it was (the impact may nudge it by little).
    assert np.allclose(q(sim, "arm2"), HOME, atol=0.05)
    # A reset of one arm holds while the other is still stopped (its contact is not mirrored again).
    future = d1.reset()
    sim.run_for(0.5)
    ok, message = future.result(timeout=1)
    assert ok, message
    assert d1.status.mode is SafetyMode.NORMAL, d1.status
    assert sim.drivers["arm2"].status.mode is SafetyMode.PROTECTIVE_STOP
    future = sim.drivers["arm2"].reset()
    sim.run_for(0.5)
    assert future.result(timeout=1)[0]
    assert d1.status.mode is SafetyMode.NORMAL and sim.drivers["arm2"].status.mode is SafetyMode.NORMAL


def test_closing_a_hosted_driver_keeps_the_shared_world(sim):
    sim.drivers["arm1"].close()
    assert sim.client.getNumBodies() > 2
    sim.run_for(0.01)
    assert sim.drivers["arm2"].time == sim.time


LINKS = ["arm2_upper_arm_link", "arm2_camera_optical_frame", "arm2_range_finder_frame"]


def test_prefix_driver_config(config):
    p = prefix_driver_config(config.replace(safety=config.safety.__class__(
        allowed_contacts=(("upper_arm_link", "table"),))), "arm2_", links=LINKS)
    assert p.joints.names[0] == "arm2_shoulder_pan_joint"
    assert set(p.joints.initial_positions) == set(p.joints.acceleration_limits) == set(p.joints.names)
    assert p.camera.frame == "arm2_camera_optical_frame" and p.range_finder.frame == "arm2_range_finder_frame"
    assert p.safety.allowed_contacts == (("arm2_upper_arm_link", "table"),)
    assert prefix_driver_config(p, "arm2_", links=LINKS) == p   # idempotent
    # A robot without the sensor links (a prefixed Panda): the frames stay, and the driver
    # disables those sensors as it does for a single robot, instead of naming unknown links.
    bare = prefix_driver_config(config, "p1_", links=["p1_panda_link0", "p1_panda_link8"])
    assert bare.camera.frame == config.camera.frame and bare.range_finder.frame == config.range_finder.frame


def test_bad_robots_are_errors_naming_them(cell, config):
    urdf = (REPO / "urdf" / "multi" / "arm1_ur10_camera.urdf").read_text()
    spec = RobotSpec("arm1", config, urdf, prefix="arm1_")
    with pytest.raises(ConfigError, match="arm1.*used twice"):
        MultiRobotSim([spec, spec])
    with pytest.raises(ConfigError, match="arm2: physics_rate 250"):
        MultiRobotSim([spec, RobotSpec("arm2", config.replace(physics_rate=250.0, clock_rate=250.0,
                                                              joint_state_rate=125.0), urdf, prefix="arm2_")])
    with pytest.raises(ConfigError, match="no robots"):
        MultiRobotSim([])
