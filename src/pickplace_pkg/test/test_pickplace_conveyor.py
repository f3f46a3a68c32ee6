"""The pick-and-place cell in the simulator: the cell description, the conveyor plug-in (belt
drive measured from the physics, run-time speed changes, the seeded spawner, the counters) and
the overhead camera. Real PyBullet through the platform's SimDriver; the arm stays at its
start configuration (the UR10 with its suction cup, and the Panda for its placement)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.driver import SimDriver
from arm_commander.sim.safety import SafetyMode
from pickplace.cell import BELT_FRAME, BIN_FRAME, cell_description, parse_cell_arg
from pickplace.cell_model import ConfigError
from pickplace.conveyor import Conveyor

REPO = Path(__file__).resolve().parents[3]
UR10 = REPO / "urdf" / "ur10_suction.urdf"
PANDA = REPO / "urdf" / "panda_suction.urdf"
PANDA_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
# config/robots/panda_suction.yaml's home pose.
PANDA_HOME = (-0.027385, -0.063329, 0.248677, -1.784581, -0.280909, 1.590145, -0.802518)


def _ur10(cell_arg=""):
    return SimDriver(SimDriverConfig(), UR10.read_text(), cell=cell_description(cell_arg), urdf_dir=str(UR10.parent))


def _conveyor(driver) -> Conveyor:
    return next(p for p in driver.plugins if isinstance(p, Conveyor))


@pytest.fixture(scope="module")
def driver():
    d = _ur10()
    _conveyor(d).set_spawn_interval(0)
    yield d
    d.close()


@pytest.fixture
def conveyor(driver):
    conv = _conveyor(driver)
    yield conv
    conv.set_speed(0.1)
    c = driver.world.client
    for obj in conv.true_objects():     # empty the belt for the next test
        body = next((b for b, n in driver.world.body_names.items() if n == obj.name), None)
        if body is None:                # gone down the bin's chute
            continue
        c.resetBasePositionAndOrientation(body, [3.0, 3.0, -0.5], [0, 0, 0, 1])
    driver.run_for(0.1)


def _truth(conveyor, name):
    return next(o for o in conveyor.true_objects() if o.name == name)


def _spawn(driver, conveyor, **options) -> str:
    future = conveyor.spawn(**options)
    driver.run_for(0.004)
    return future.result(timeout=1.0)


def test_cell_description_places_belt_bin_camera_per_robot():
    ur10, panda = cell_description(""), cell_description("panda_suction")
    for cell in (ur10, panda):
        assert {BELT_FRAME, BIN_FRAME} <= set(cell.frame_names())
        assert {"belt", "bin_floor", "reject_tray", "floor"} <= {o.name for o in cell.objects}
        assert set(cell.extras["cameras"]) == {"overhead_camera"}
        assert cell.sim_plugins == ("pickplace.conveyor:conveyor_plugin", "arm_commander.sim.suction:suction_plugin")
    assert ur10.extras["conveyor"]["belt_y"] == -0.75 and panda.extras["conveyor"]["belt_y"] == -0.45
    assert "pedestal" in {o.name for o in panda.objects} and "pedestal" not in {o.name for o in ur10.objects}
    # The camera is upstream of the arm (the robot base is the world origin).
    assert ur10.extras["cameras"]["overhead_camera"]["pose"][0] < -0.9
    assert parse_cell_arg("x.yaml#panda_suction") == ("x.yaml", "panda_suction")
    with pytest.raises(KeyError, match="no_robot.*panda_suction"):
        cell_description("no_robot")


def test_bad_cell_config_names_the_key(tmp_path):
    text = (REPO / "config" / "pickplace_cell.yaml").read_text().replace("max_speed: 0.3", "max_speed: 0.5")
    bad = tmp_path / "cell.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError, match="belt.max_speed"):
        cell_description(str(bad))


def test_the_belt_carries_an_object_at_the_set_speed(driver, conveyor):
    assert conveyor.set_speed(0.2)[0]
    name = _spawn(driver, conveyor, kind=0, x=0.3, lateral=0.0, yaw=0.3)
    driver.run_for(0.5)                                    # settle and accelerate
    start, t0 = _truth(conveyor, name), driver.time
    xs = []
    for _ in range(10):
        driver.run_for(0.2)
        xs.append(_truth(conveyor, name).pose[0, 3])
    end, t1 = _truth(conveyor, name), driver.time
    measured = (end.pose[0, 3] - start.pose[0, 3]) / (end.time - start.time)
    print(f"belt 0.2 m/s: object moved at {measured:.4f} m/s over {t1 - t0:.1f} s")
    assert measured == pytest.approx(0.2, rel=0.02)
    assert end.linear_velocity[0] == pytest.approx(0.2, rel=0.02)   # PyBullet's velocity, not a teleport
    steps = np.diff(xs)
    assert np.all(steps > 0.035) and np.all(steps < 0.045), steps   # smooth: 0.04 m every 0.2 s
    assert abs(end.pose[1, 3] - start.pose[1, 3]) < 0.002 and end.where == "on_belt"


def test_speed_changes_and_stops_at_run_time(driver, conveyor):
    name = _spawn(driver, conveyor, kind=2, x=0.2, lateral=0.05)
    assert conveyor.set_speed(0.3)[0]
    driver.run_for(0.5)
    assert _truth(conveyor, name).linear_velocity[0] == pytest.approx(0.3, rel=0.02)
    ok, message = conveyor.set_speed(0.0)
    assert ok and "stopped" in message
    driver.run_for(0.3)
    x0 = _truth(conveyor, name).pose[0, 3]
    driver.run_for(1.0)
    assert abs(_truth(conveyor, name).pose[0, 3] - x0) < 1e-4
    assert conveyor.state().running is False
    for bad in (0.31, -0.1, float("nan"), "fast"):
        ok, message = conveyor.set_speed(bad)
        assert not ok and "0 .. 0.3" in message, message
    assert conveyor.speed() == 0.0


def test_objects_past_the_end_are_rejected(driver, conveyor):
    before = conveyor.state()
    length = conveyor.settings.length
    name = _spawn(driver, conveyor, kind=0, x=length - 0.1, lateral=0.0)
    conveyor.set_speed(0.3)
    driver.run_for(3.0)
    after = conveyor.state()
    assert after.rejected == before.rejected + 1
    assert name not in {o.name for o in conveyor.true_objects()}
    assert driver.status.mode is SafetyMode.NORMAL


def test_objects_in_the_bin_and_dropped_are_counted(driver, conveyor):
    s = conveyor.settings
    before = conveyor.state()
    c = driver.world.client
    in_bin = _spawn(driver, conveyor, kind=0, x=0.5)
    dropped = _spawn(driver, conveyor, kind=1, x=0.9)
    bodies = {n: b for b, n in driver.world.body_names.items()}
    c.resetBasePositionAndOrientation(bodies[in_bin], [s.bin_centre[0], s.bin_centre[1], s.bin_rim_z + 0.05],
                                      [0, 0, 0, 1])
    c.resetBasePositionAndOrientation(bodies[dropped], [0.5, -0.3, s.floor_z + 0.1], [0, 0, 0, 1])
    driver.run_for(1.5)
    after = conveyor.state()
    assert (after.in_bin, after.dropped) == (before.in_bin + 1, before.dropped + 1)
    assert _truth(conveyor, in_bin).where == "in_bin"
    assert after.spawned == before.spawned + 2


def test_the_bin_is_a_chute_objects_released_at_one_pose_never_pile_up(driver, conveyor):
    """Objects released one after another at one pose over the bin (as the tree does) all count
    in_bin, none dropped: each one below the rim leaves the world (the chute), so no pile grows
    over the rim; true_objects() still reports them in_bin."""
    s = conveyor.settings
    before = conveyor.state()
    c = driver.world.client
    names = []
    for i in range(6):
        name = _spawn(driver, conveyor, kind=i % 2, x=0.5)
        body = {n: b for b, n in driver.world.body_names.items()}[name]
        c.resetBasePositionAndOrientation(body, [s.bin_centre[0], s.bin_centre[1], s.bin_rim_z + 0.25],
                                          c.getQuaternionFromEuler([0.0, 0.0, 0.4 * i]))
        c.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        names.append(name)
        driver.run_for(1.0)
    after = conveyor.state()
    assert (after.in_bin, after.dropped) == (before.in_bin + 6, before.dropped), after
    assert not set(names) & set(driver.world.body_names.values()), "objects left in the world"
    assert all(_truth(conveyor, n).where == "in_bin" for n in names)


def _sequence(tmp_path, seed, n=4):
    text = (REPO / "config" / "pickplace_cell.yaml").read_text()
    text = text.replace("interval: 4.0", "interval: 0.5").replace("seed: 1", f"seed: {seed}")
    path = tmp_path / f"cell_{seed}.yaml"
    path.write_text(text)
    d = _ur10(str(path))
    try:
        conv = _conveyor(d)
        assert conv.settings.spawn.seed == seed and conv.settings.spawn.interval == 0.5
        conv.set_speed(0.3)
        d.run_for(0.5 * n - 0.1)
        return [(o.shape, o.size, o.colour, round(o.pose[1, 3], 6)) for o in conv.true_objects()]
    finally:
        d.close()


def test_the_spawner_is_seeded(tmp_path):
    a, b, other = _sequence(tmp_path, 1), _sequence(tmp_path, 1), _sequence(tmp_path, 2)
    assert len(a) == 4 and a == b
    assert a != other


def test_the_overhead_camera_sees_the_objects_on_the_belt(driver, conveyor):
    spec = driver.fixed_camera_specs()["overhead_camera"]
    cam_x = spec.pose[0] - conveyor.settings.x_start          # along the belt, under the camera
    conveyor.set_speed(0.0)
    name = _spawn(driver, conveyor, kind=0, colour="red", x=cam_x, lateral=0.05, yaw=0.0)
    driver.run_for(0.3)
    future = driver.capture_camera("overhead_camera")
    driver.run_for(0.004)
    image = future.result(timeout=5.0).rgb.astype(int)
    red = (image[..., 0] > 150) & (image[..., 1] < 80) & (image[..., 2] < 80)
    dark = (image.max(axis=-1) < 50)
    assert dark.mean() > 0.2, "the belt should fill a good part of the image"
    # The red box (0.08 x 0.06 m) seen from 0.95 m, 5 cm towards +y: above the centre (+y is up).
    model = spec.model
    metres_per_px = 0.95 / model.fy
    expected_px = 0.08 * 0.06 / metres_per_px ** 2
    rows, cols = np.nonzero(red)
    assert 0.6 * expected_px < red.sum() < 1.6 * expected_px, (red.sum(), expected_px)
    assert abs(cols.mean() - model.cx) < 0.01 / metres_per_px
    assert rows.mean() == pytest.approx(model.cy - 0.05 / metres_per_px, abs=0.01 / metres_per_px)
    assert _truth(conveyor, name).where == "on_belt"


def test_the_panda_stands_at_its_placement():
    config = SimDriverConfig.from_mapping({"joints": {
        "names": list(PANDA_JOINTS), "initial_positions": dict(zip(PANDA_JOINTS, PANDA_HOME, strict=True)),
        "acceleration_limits": {n: 10.0 for n in PANDA_JOINTS}}})
    d = SimDriver(config, PANDA.read_text(), cell=cell_description("panda_suction"), urdf_dir=str(PANDA.parent))
    try:
        d.run_for(0.5)
        assert d.status.mode is SafetyMode.NORMAL, d.status.message
        assert "overhead_camera" in d.fixed_camera_specs()
        tip, R = d.world.link_pose("suction_tip")
        assert tip[2] > 0.1
    finally:
        d.close()
