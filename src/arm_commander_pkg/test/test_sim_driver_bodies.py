"""SimDriver's simulated-only bodies (add_box / remove_body): real PyBullet, the real URDF and
the real CGRAS cell. A box the planner would not know changes the range finder's reading,
stops the arm that drives into it (protective stop naming it), and its removal restores the
reading; bad input is refused naming the value; the API is safe to call from other threads
while the simulation runs.

Assertions are on sim-time behaviour only, never on wall-clock speed.
"""
from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.driver import SimDriver
from arm_commander.sim.motion import GoalStatus
from arm_commander.sim.safety import SafetyMode
from arm_commander.sim.trajectory import TrajectoryGoal
from cgras.cell import cell_description, load_cell
from sim_test_helpers import CELL_CONFIG, HOME, URDF, Kinematics, pose
from test_sim_driver import Recorder, move, position, run_until

RESULT_TIMEOUT = 30.0  # s: a Future of a running driver


@pytest.fixture(scope="module")
def cell():
    return load_cell(CELL_CONFIG)


@pytest.fixture(scope="module")
def kin():
    return Kinematics()


@pytest.fixture
def driver(cell, tmp_path):
    rec = Recorder()
    config = SimDriverConfig().replace(texture_dir=str(tmp_path), real_time_factor=0.0)
    d = SimDriver(config, URDF.read_text(), rec, cell=cell_description(cell, tmp_path / "cgras_textures"))
    d.run_for(0.05)
    yield d, rec
    d.close()


def _beam(d):
    origin, rotation = d.world.link_pose("range_finder_frame")
    return origin, rotation


def _reading(d, rec):
    rec.ranges.clear()
    d.run_for(0.2)
    assert rec.ranges
    return rec.ranges[-1][1]


def _added(d, future):
    d.step()
    assert future.done()
    return future.result(timeout=0)


def test_box_under_the_range_finder_changes_its_reading_and_removal_restores_it(driver):
    d, rec = driver
    free = _reading(d, rec)
    assert 0.5 < free < d.config.range_finder.max_range  # the tank floor under the arm at HOME
    origin, rotation = _beam(d)
    # A 0.1 m box whose near face is 0.3 m along the beam, faces square to it.
    centre = origin + rotation[:, 0] * 0.35
    body = _added(d, d.add_box("rock", (0.1, 0.1, 0.1), pose(rotation, centre)))
    assert d.sim_body_names() == ("rock",)
    assert d.world.body_names[body] == "rock"
    blocked = _reading(d, rec)
    assert abs(blocked - 0.3) < 0.003, blocked
    assert d.status.mode is SafetyMode.NORMAL  # nothing touched it
    future = d.remove_body("rock")
    d.step()
    assert future.result(timeout=0) is None
    assert d.sim_body_names() == ()
    assert abs(_reading(d, rec) - free) < 1e-4
    # The name is free again.
    assert _added(d, d.add_box("rock", (0.1, 0.1, 0.1), pose(rotation, centre))) >= 0


def test_a_trajectory_into_the_box_is_a_protective_stop_naming_it(driver, kin):
    d, rec = driver
    tip = kin.frame_pose(HOME, "ee_tip")
    # A box 0.05 m below the tip, which the goal below drives 0.25 m down into.
    _added(d, d.add_box("unexpected_rock", (0.2, 0.2, 0.1), pose(np.eye(3), tip[:3, 3] - [0.0, 0.0, 0.1])))
    below = tip.copy()
    below[2, 3] -= 0.25
    q1 = kin.ik("ee_tip", below, HOME)
    d.submit_goal("down", TrajectoryGoal(move(position(d), q1, 3.0)))
    assert run_until(d, lambda: rec.outcome("down") is not None, 6.0)
    outcome = rec.outcome("down")
    assert outcome.status is GoalStatus.ABORTED, outcome
    assert "PROTECTIVE_STOP" in outcome.message and "unexpected_rock" in outcome.message, outcome.message
    assert d.status.mode is SafetyMode.PROTECTIVE_STOP and "unexpected_rock" in d.status.message
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)
    z = d.world.link_pose("ee_tip")[0][2]
    assert tip[2, 3] - 0.07 < z < tip[2, 3] - 0.03, z  # stopped on the box's top face, not through it


@pytest.mark.parametrize("name, size, pose_, needle", [
    ("", (0.1, 0.1, 0.1), np.eye(4), "''"),
    (None, (0.1, 0.1, 0.1), np.eye(4), "None"),
    ("a b", (0.1, 0.1, 0.1), np.eye(4), "'a b'"),
    ("box", (0.0, 0.1, 0.1), np.eye(4), "0.0"),
    ("box", (-0.1, 0.1, 0.1), np.eye(4), "-0.1"),
    ("box", (0.1, 0.1), np.eye(4), "(0.1, 0.1)"),
    ("box", (0.1, float("nan"), 0.1), np.eye(4), "nan"),
    ("box", "abc", np.eye(4), "'abc'"),
    ("box", (0.1, 0.1, 0.1), np.eye(3), "4x4"),
    ("box", (0.1, 0.1, 0.1), np.diag([2.0, 1.0, 1.0, 1.0]), "not a rigid transform"),
    ("tank_floor", (0.1, 0.1, 0.1), np.eye(4), "'tank_floor'"),   # a body of the cell
])
def test_bad_box_is_refused_naming_the_value(driver, name, size, pose_, needle):
    d, _ = driver
    bodies = d.world.client.getNumBodies()
    with pytest.raises(ValueError) as err:
        d.add_box(name, size, pose_)
    assert needle in str(err.value), str(err.value)
    d.step()
    assert d.world.client.getNumBodies() == bodies and d.sim_body_names() == ()


def test_duplicate_names_and_bad_removals_are_refused(driver):
    d, _ = driver
    first = d.add_box("crate", (0.1, 0.1, 0.1), pose(np.eye(3), (2.0, 2.0, 0.05)))
    # Refused at once, before the first one is even built.
    with pytest.raises(ValueError, match="'crate' already exists"):
        d.add_box("crate", (0.2, 0.2, 0.2), pose(np.eye(3), (-2.0, 2.0, 0.1)))
    bodies = d.world.client.getNumBodies()
    _added(d, first)
    assert d.world.client.getNumBodies() == bodies + 1
    for name, needle in (("ghost", "no simulated-only body named 'ghost'"), ("tank_floor", "'tank_floor'")):
        with pytest.raises(ValueError, match=needle):
            d.remove_body(name)
    removal = d.remove_body("crate")
    with pytest.raises(ValueError, match="'crate'"):
        d.remove_body("crate")  # already being removed
    d.step()
    removal.result(timeout=0)
    assert d.world.client.getNumBodies() == bodies and d.sim_body_names() == ()


def test_adding_and_removing_from_other_threads_while_the_simulation_runs(driver):
    d, rec = driver
    stop = threading.Event()
    sim = threading.Thread(target=d.run, args=(stop.is_set,), daemon=True)
    sim.start()
    try:
        results, errors = {}, []

        def add(i):
            try:
                results[i] = d.add_box(f"b{i}", (0.05, 0.05, 0.05),
                                       pose(np.eye(3), (2.0 + 0.1 * i, -2.0, 0.03))).result(RESULT_TIMEOUT)
            except Exception as exc:  # collected: asserted below
                errors.append(exc)

        threads = [threading.Thread(target=add, args=(i,)) for i in range(6)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(RESULT_TIMEOUT)
        assert not errors and len(set(results.values())) == 6, (errors, results)
        assert d.sim_body_names() == tuple(sorted(f"b{i}" for i in range(6)))
        # The same name from several threads: exactly one wins.
        outcomes = []

        def race():
            try:
                d.add_box("same", (0.05, 0.05, 0.05), pose(np.eye(3), (-2.0, -2.0, 0.03))).result(RESULT_TIMEOUT)
                outcomes.append("ok")
            except ValueError as exc:
                outcomes.append(str(exc))

        threads = [threading.Thread(target=race) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(RESULT_TIMEOUT)
        assert outcomes.count("ok") == 1 and all("already exists" in o for o in outcomes if o != "ok"), outcomes
        for name in d.sim_body_names():
            d.remove_body(name).result(RESULT_TIMEOUT)
        assert d.sim_body_names() == ()
        assert d.status.mode is SafetyMode.NORMAL
    finally:
        stop.set()
        sim.join(RESULT_TIMEOUT)
    assert not sim.is_alive()
    assert math.isfinite(rec.ranges[-1][1])
