"""The generic sim plug-ins of the driver: the per-step hook, the suction gripper (gap, tilt,
release, vacuum sensor, seeded misses, contact exemptions) and fixed cameras from the cell
description. Real PyBullet; the robot is the UR10 with a suction cup (urdf/ur10_suction.urdf),
the arm stays at its start configuration with the cup pointing down, objects are put under it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from arm_commander.cell import CellBuilder
from arm_commander.geometry.transforms import make_transform, rotation_x
from arm_commander.sim.config import ConfigError, SimDriverConfig
from arm_commander.sim.driver import SimDriver
from arm_commander.sim.safety import SafetyMode
from arm_commander.sim.suction import SuctionGripper
from sim_test_helpers import REPO

URDF = REPO / "urdf" / "ur10_suction.urdf"
SUCTION = "arm_commander.sim.suction:suction_plugin"


class StepCounter:
    """A plug-in counting its before_step calls and copying digital output 5 to input 5."""

    def __init__(self, cell):
        self.calls = 0
        self.times = []

    def before_step(self, world, time, dt, io):
        self.calls += 1
        self.times.append(time)
        io.digital_in[5] = io.digital_out[5]


def step_counter(cell):
    return StepCounter(cell)


def _cell(failure_probability=0.0, seed=0, cameras=None):
    b = CellBuilder("world")
    b.box("floor", (3.0, 3.0, 0.02), pose=make_transform((0.0, 0.0, -0.01)))
    b.box("mat", (0.6, 0.6, 0.01), pose=make_transform((-0.6, 0.0, 0.005)), rgba=(0.1, 0.1, 0.1, 1.0))
    b.sim_plugin(SUCTION).sim_plugin("test_sim_suction_cameras:step_counter")
    b.extra("suction", {"cup_link": "suction_cup", "tool_frame": "suction_tip", "vacuum_output": 0,
                        "sensor_input": 0, "max_gap": 0.005, "max_tilt_deg": 10.0,
                        "failure_probability": failure_probability, "seed": seed})
    if cameras is not None:
        b.extra("cameras", cameras)
    return b.build()


def _driver(cell):
    return SimDriver(SimDriverConfig(), URDF.read_text(), cell=cell, urdf_dir=str(URDF.parent))


def _plugin(driver, kind):
    return next(p for p in driver.plugins if isinstance(p, kind))


def _object_under_tip(driver, gap, tilt=0.0, size=(0.08, 0.06, 0.05)):
    """A dynamic box on a static plate, its top face ``gap`` below the cup's lip."""
    c = driver.world.client
    tip, _ = driver.world.link_pose("suction_tip")
    top = tip[2] - gap
    half = [s / 2 for s in size]
    R = rotation_x(tilt)
    centre = np.array([tip[0], tip[1], top]) - R @ np.array([0.0, 0.0, half[2]])
    quat = c.getQuaternionFromEuler([tilt, 0.0, 0.0])
    body = c.createMultiBody(0.2, c.createCollisionShape(c.GEOM_BOX, halfExtents=half),
                             c.createVisualShape(c.GEOM_BOX, halfExtents=half), centre.tolist(), quat)
    plate = c.createMultiBody(0.0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.06, 0.06, 0.005]), -1,
                              (centre - R @ np.array([0.0, 0.0, half[2] + 0.005])).tolist(), quat)
    driver.world.add_body_name(body, "box")
    return body, (plate,)


@pytest.fixture
def driver():
    d = _driver(_cell())
    yield d
    d.close()


def _vacuum(driver, on: bool, run: float = 0.05):
    ok, message = driver.set_io(1, 0, 1.0 if on else 0.0)
    assert ok, message
    driver.run_for(run)


def test_before_step_runs_every_step_with_the_io(driver):
    counter = _plugin(driver, StepCounter)
    driver.run_for(0.1)
    assert counter.calls == 50
    assert counter.times[:3] == pytest.approx([0.0, 0.002, 0.004])
    assert driver.set_io(1, 5, 1.0)[0]
    driver.run_for(0.01)
    assert driver.io_states().digital_in[5] is True


def test_suction_holds_within_the_gap_and_releases(driver):
    suction = _plugin(driver, SuctionGripper)
    body, supports = _object_under_tip(driver, gap=0.003)
    driver.run_for(0.2)
    assert driver.io_states().digital_in[0] is False
    _vacuum(driver, True)
    assert suction.held is not None and suction.held.name == "box"
    assert driver.io_states().digital_in[0] is True
    c = driver.world.client
    for support in supports:
        c.removeBody(support)
    z0 = c.getBasePositionAndOrientation(body)[0][2]
    driver.run_for(0.5)
    z_held = c.getBasePositionAndOrientation(body)[0][2]
    assert abs(z_held - z0) < 0.003, f"held box moved {z_held - z0:+.4f} m"
    assert driver.status.mode is SafetyMode.NORMAL, driver.status.message
    _vacuum(driver, False, run=0.3)
    assert suction.held is None
    assert driver.io_states().digital_in[0] is False
    z_free = c.getBasePositionAndOrientation(body)[0][2]
    assert z_free < z0 - 0.2, f"released box did not fall ({z_free:.3f} m vs {z0:.3f} m)"


@pytest.mark.parametrize("gap, tilt", [(0.012, 0.0), (0.002, math.radians(20.0))])
def test_suction_misses_beyond_the_gap_or_the_tilt(driver, gap, tilt):
    suction = _plugin(driver, SuctionGripper)
    _object_under_tip(driver, gap=gap, tilt=tilt)
    driver.run_for(0.2)
    _vacuum(driver, True, run=0.2)
    assert suction.held is None
    assert driver.io_states().digital_in[0] is False


def test_seeded_failure_probability_makes_grasps_miss():
    outcomes = []
    for _ in range(2):
        d = _driver(_cell(failure_probability=0.5, seed=3))
        try:
            suction = _plugin(d, SuctionGripper)
            _object_under_tip(d, gap=0.002)
            d.run_for(0.2)
            held = []
            for _ in range(8):
                _vacuum(d, True, run=0.02)
                held.append(suction.held is not None)
                _vacuum(d, False, run=0.02)
            outcomes.append(held)
        finally:
            d.close()
    assert outcomes[0] == outcomes[1]                       # the seed decides
    assert any(outcomes[0]) and not all(outcomes[0]), outcomes[0]


def test_the_cup_touching_a_static_body_is_still_a_protective_stop(driver):
    c = driver.world.client
    tip, _ = driver.world.link_pose("suction_tip")
    c.createMultiBody(0.0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.05, 0.05, 0.05]), -1,
                      [tip[0], tip[1], tip[2] - 0.045])
    driver.run_for(0.05)
    assert driver.status.mode is SafetyMode.PROTECTIVE_STOP
    assert "suction_cup" in driver.status.message


def test_suction_config_errors_name_the_key():
    b = CellBuilder("world").sim_plugin(SUCTION).extra("suction", {"cup_link": "no_such_link"})
    with pytest.raises(ConfigError, match="suction.cup_link.*no_such_link"):
        _driver(b.build())
    b = CellBuilder("world").sim_plugin(SUCTION).extra("suction", {"max_gap": -1})
    with pytest.raises(Exception, match="extras.suction.max_gap"):
        _driver(b.build())


def test_fixed_camera_renders_the_cell_from_its_pose():
    cameras = {"top": {"pose": [-0.6, 0.0, 1.0, math.pi, 0.0, 0.0], "width": 160, "height": 120,
                       "vertical_fov_deg": 40.0, "rate": 5.0}}
    d = _driver(_cell(cameras=cameras))
    try:
        spec = d.fixed_camera_specs()["top"]
        assert spec.optical_frame == "top_optical_frame" and spec.parent == "world" and spec.rate == 5.0
        future = d.capture_camera("top")
        d.run_for(0.002)
        image = future.result(timeout=5.0)
        assert image.rgb.shape == (120, 160, 3) and image.frame == "top_optical_frame"
        centre = image.rgb[50:70, 70:90].astype(int)
        assert centre.mean() < 60, "the dark mat should fill the middle of the image"
        bad = d.capture_camera("nope")
        with pytest.raises(KeyError, match="top"):
            bad.result(timeout=1.0)
    finally:
        d.close()
    with pytest.raises(ConfigError, match="cameras.top.parent"):
        _driver(_cell(cameras={"top": {"pose": [0, 0, 1, 0, 0, 0], "parent": "nowhere"}}))
