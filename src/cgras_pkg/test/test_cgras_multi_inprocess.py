"""The two-arm CGRAS cell in one process: two prefixed UR10s in one simulated world
(`arm_commander.inprocess.multi.InProcessCell`, the cell config/cgras_cell_multi.yaml), one CGRAS
task manager per arm over its own scene (config/cgras_scene_arm{1,2}.yaml) and camera on its own
prefixed links. Both arms calibrate at the same time, then each captures a tile of its share at
the same time: every task succeeds, each calibration finds the true tank pose, each image is
the arm's own, and neither arm enters a protective stop."""
from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from cgras.calibration import pose_error
from cgras.cell import cell_description
from cgras.inprocess import inprocess_sensors
from cgras.scene import CGRASSceneModel
from cgras.tasks import CalibrateTask, CaptureTask
from cgras.tree import build_cgras_manager

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
CONFIG = os.path.join(REPO, "config")
ARMS = ("arm1", "arm2")
TIMEOUT = 300.0          # wall s per task
REAL_TIME_FACTOR = 4.0


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    from arm_commander.inprocess.multi import ArmSpec, InProcessCell
    scenes = {arm: CGRASSceneModel.load(os.path.join(CONFIG, f"cgras_scene_{arm}.yaml")) for arm in ARMS}
    textures = str(tmp_path_factory.mktemp("textures"))
    cell = InProcessCell([ArmSpec(arm, os.path.join(CONFIG, "robots", "multi", f"{arm}_ur10_camera.yaml"),
                                  initial_positions=scenes[arm].named_pose("stow")) for arm in ARMS],
                         cell=cell_description(scenes["arm1"].cell, textures), real_time_factor=REAL_TIME_FACTOR,
                         planning_backend="local")
    managers, outs = {}, {}
    try:
        for arm in ARMS:
            commander = cell.commander(arm)
            outs[arm] = str(tmp_path_factory.mktemp(f"images_{arm}"))
            camera, _ = inprocess_sensors(cell.cores[arm], commander, f"/cgras_{arm}", scenes[arm])
            managers[arm] = build_cgras_manager(commander, camera, scenes[arm], outs[arm], name=f"cgras_{arm}")
            managers[arm].start()
        yield type("Rig", (), dict(cell=cell, managers=managers, scenes=scenes, outs=outs))
    finally:
        for manager in managers.values():
            manager.shutdown()
        cell.shutdown()


def run_both(rig, tasks):
    for arm in ARMS:
        rig.managers[arm].submit_task(tasks[arm])
    for arm in ARMS:
        assert tasks[arm].wait_for_completion(TIMEOUT), f"{arm}: {tasks[arm]} did not complete"
        assert tasks[arm].state.name == "SUCCEEDED", f"{arm}: {tasks[arm]}: {tasks[arm].result}"


@pytest.fixture(autouse=True)
def no_protective_stop(rig):
    yield
    for arm in ARMS:
        status = rig.cell.sim.drivers[arm].status
        assert status.mode.name == "NORMAL", f"{arm}: {status.message}"


def test_both_arms_calibrate_at_once_and_find_the_true_tank(rig):
    run_both(rig, {arm: CalibrateTask() for arm in ARMS})
    truth = rig.scenes["arm1"].cell.tank_true_pose()
    for arm in ARMS:
        scene = rig.scenes[arm]
        assert scene.is_calibrated, arm
        dp, dr = pose_error(scene.tank_pose(), truth)
        assert dp < 0.005 and math.degrees(dr) < 0.5, (arm, dp, math.degrees(dr))


def test_each_arm_captures_a_tile_of_its_share_at_once(rig):
    tiles = {"arm1": (0, 1), "arm2": (2, 2)}
    run_both(rig, {arm: CaptureTask(*tiles[arm]) for arm in ARMS})
    for arm in ARMS:
        name = "tile_%d_%d" % tiles[arm]
        found = [os.path.join(d, f) for d, _, files in os.walk(rig.outs[arm]) for f in files if f == name + ".json"]
        assert len(found) == 1 and os.path.exists(found[0][:-5] + ".png"), f"{arm}: {found}"
        with open(found[0], encoding="utf-8") as f:
            meta = json.load(f)
        # the arm's own camera, submerged over the tile, looking from the arm's own side
        assert meta["camera_frame"] == f"{arm}_camera_optical_frame"
        ee = np.asarray(meta["ee_pose_in_tank_xyzrpy"][:3])
        origin = rig.scenes[arm].tile(*tiles[arm]).origin_position
        assert np.allclose(ee[:2], origin, atol=0.01) and ee[2] == pytest.approx(0.10, abs=0.015), (arm, ee)
