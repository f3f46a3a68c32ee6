"""InProcessCell: two prefixed UR10s (config/robots/multi) in one MultiRobotSim, one in-process core
and GeneralCommander per arm, no ROS. Real PyBullet, the planning library (local backend), sim
time at real_time_factor 0 (as fast as possible). No assertion on durations."""
from __future__ import annotations

import time

import numpy as np
import pytest

from arm_commander.api.states import GeneralCommanderStates
from arm_commander.inprocess.multi import ArmSpec, InProcessCell
from arm_commander.sim.safety import SafetyMode
from sim_test_helpers import REPO

S = GeneralCommanderStates
CONFIGS = REPO / "config" / "robots" / "multi"


@pytest.fixture(scope="module")
def cell():
    arms = [ArmSpec(n, str(CONFIGS / f"{n}_ur10_camera.yaml")) for n in ("arm1", "arm2")]
    c = InProcessCell(arms, real_time_factor=0, planning_backend="local", shared_workspace=None)
    yield c
    c.shutdown()


def move(commander, q):
    commander.reset_state()
    outcome = commander.move_to_joint_pose([float(v) for v in q])
    assert outcome.state is S.SUCCEEDED, outcome


def positions(commander):
    return np.array(commander.current_joint_positions_as_list())


def test_one_world_per_arm_cores(cell):
    sim = cell.sim
    assert set(cell.cores) == set(sim.drivers) == {"arm1", "arm2"}
    for name, core in cell.cores.items():
        assert core.driver is sim.drivers[name] and core.arm_name == name
        assert core.joint_names()[0] == f"{name}_shoulder_pan_joint"
        assert sim.drivers[name].camera is not None      # the prefixed driver config: its own camera link
    assert cell.commander("arm1") is cell.commander("arm1")
    with pytest.raises(ValueError, match="arm3"):
        cell.commander("arm3")


def test_a_move_of_one_arm_leaves_the_other_at_rest(cell):
    arm1, arm2 = cell.commander("arm1"), cell.commander("arm2")
    arm1.set_scaling(1.0, 1.0)
    before = positions(arm2)
    start = positions(arm1)
    target = start + np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    move(arm1, target)
    assert np.allclose(positions(arm1), target, atol=0.01)
    assert np.allclose(positions(arm2), before, atol=1e-4)
    # One clock: both cores read the same robot time.
    t1, t2 = cell.cores["arm1"].robot_time(), cell.cores["arm2"].robot_time()
    assert abs(t1 - t2) < 0.05
    move(arm1, start)


def test_a_protective_stop_of_one_arm_leaves_the_other_running(cell):
    d1, d2 = cell.sim.drivers["arm1"], cell.sim.drivers["arm2"]
    d1.trigger_protective_stop("test stop")
    deadline = time.monotonic() + 20.0
    while d1.status.mode is not SafetyMode.PROTECTIVE_STOP and time.monotonic() < deadline:
        time.sleep(0.01)
    assert d1.status.mode is SafetyMode.PROTECTIVE_STOP
    arm2 = cell.commander("arm2")
    arm2.set_scaling(1.0, 1.0)
    start = positions(arm2)
    move(arm2, start + np.array([0.2, 0, 0, 0, 0, 0]))
    move(arm2, start)
    assert d2.status.mode is SafetyMode.NORMAL
    ok, message = cell.commander("arm1").reset_robot(timeout=20.0)
    assert ok, message
    assert d1.status.mode is SafetyMode.NORMAL


def test_bad_arm_lists_are_errors_naming_them(tmp_path):
    spec = ArmSpec("arm1", str(CONFIGS / "arm1_ur10_camera.yaml"))
    with pytest.raises(ValueError, match="distinct arm names"):
        InProcessCell([spec, spec], planning_backend="local")
    with pytest.raises(Exception, match="arm2"):
        InProcessCell([spec, ArmSpec("arm2", str(tmp_path / "missing.yaml"))], planning_backend="local")


def test_a_prefixed_panda_beside_a_prefixed_ur10(tmp_path):
    """Not only UR10s: a prefixed Panda takes its joints from its robot config and has no camera
    or range finder (the UR's default sensor frames are not forced on it), next to arm1."""
    from arm_commander.planning.robot_prefix import write_prefixed_robot

    write_prefixed_robot(str(REPO / "config" / "robots" / "panda_suction.yaml"), "p1_", "p1",
                         [0.0, 1.2, 0.0, 0.0, 0.0, 0.0], str(tmp_path / "p1.urdf"), str(tmp_path / "p1.yaml"))
    arms = [ArmSpec("arm1", str(CONFIGS / "arm1_ur10_camera.yaml")), ArmSpec("p1", str(tmp_path / "p1.yaml"))]
    c = InProcessCell(arms, real_time_factor=0, planning_backend="local")
    try:
        panda = c.sim.drivers["p1"]
        assert panda.limits.names[0] == "p1_panda_joint1"
        assert panda.camera is None and panda.range_finder is None
        assert c.sim.drivers["arm1"].camera is not None
    finally:
        c.shutdown()
