"""The two-arm CGRAS cell (issue 14) without ROS: config/cgras_cell_multi.yaml against the single
cell and the prefixed robots, the per-arm scenes (a split of the grid, off-centre homes), every
tile pose of each arm's share reachable by that arm's prefixed model (urdf/multi/...), and
calibration from arm2's home on a rendered image of its prefixed robot."""
from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.planning.kinematics import solve_ik
from arm_commander.planning.robot_config import RobotConfig
from cgras.cell_model import CellConfigError, cell_from_dict, load_cell
from cgras.conditions import TaskContext
from cgras.scene import CGRASSceneModel, SceneConfigError
from cgras.tasks import validator_for

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
CONFIG = os.path.join(REPO, "config")
ARMS = ("arm1", "arm2")


def scene_path(arm):
    return os.path.join(CONFIG, f"cgras_scene_{arm}.yaml")


@pytest.fixture(scope="module")
def scenes():
    return {arm: CGRASSceneModel.load(scene_path(arm)) for arm in ARMS}


@pytest.fixture(scope="module")
def robots():
    return {arm: RobotConfig.load(os.path.join(CONFIG, "robots", "multi", f"{arm}_ur10_camera.yaml"))
            for arm in ARMS}


@pytest.fixture(scope="module")
def models(robots):
    return {arm: robots[arm].robot_model() for arm in ARMS}


def test_the_multi_cell_is_the_single_cell_with_one_pedestal_per_arm(robots, models):
    single = load_cell(os.path.join(CONFIG, "cgras_cell.yaml"))
    multi = load_cell(os.path.join(CONFIG, "cgras_cell_multi.yaml"))
    assert multi.tank == single.tank and multi.floor == single.floor
    assert [p.name for p in multi.pedestals] == list(ARMS)
    assert multi.pedestal == multi.pedestal_of("arm1") and single.pedestals == (single.pedestal,)
    for arm in ARMS:
        # the pedestal stands under the prefixed robot's base (the URDF's fixed joint from world)
        base = models[arm].frame_pose(np.zeros(6), f"{arm}_base_link")
        assert np.allclose(base[:2, 3], multi.pedestal_of(arm).xy, atol=1e-9), arm
        assert base[2, 3] == pytest.approx(multi.pedestal_of(arm).top_z, abs=1e-6)
    with pytest.raises(ValueError, match="no pedestal for arm 'arm3'"):
        multi.pedestal_of("arm3")


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(robot_pedestal={"size": [0.3, 0.3, 0.8], "xy": [0, 0]}), "exactly one of them"),
    (lambda d: d.update(robot_pedestals=[]), "robot_pedestals: expected a non-empty list"),
    (lambda d: d["robot_pedestals"].append(dict(d["robot_pedestals"][0])), "duplicate arm name 'arm1'"),
    (lambda d: d["robot_pedestals"][1].update(xy=[1.5]), r"robot_pedestals\[1\].xy: expected 2 numbers"),
])
def test_bad_pedestal_lists_are_rejected_naming_the_key(edit, message):
    import yaml
    with open(os.path.join(CONFIG, "cgras_cell_multi.yaml"), encoding="utf-8") as f:
        data = yaml.safe_load(f)
    edit(data)
    with pytest.raises(CellConfigError, match=message):
        cell_from_dict(data, "multi")


def test_the_arms_split_the_grid_and_keep_their_own_frames_and_homes(scenes, models):
    shares = {arm: set(scenes[arm].capture_tiles) for arm in ARMS}
    assert not shares["arm1"] & shares["arm2"]
    assert shares["arm1"] | shares["arm2"] == set(scenes["arm1"].tile_indices())
    tips = {}
    for arm in ARMS:
        scene = scenes[arm]
        assert scene.camera_frame == f"{arm}_camera_optical_frame" and models[arm].has_frame(scene.camera_frame)
        assert scene.cell.source.endswith("cgras_cell_multi.yaml")
        home = models[arm].frame_pose(np.asarray(scene.named_pose("home")))
        tips[arm] = home[:3, 3]
        # home has the rotation of the arm's first tile: the first move needs no half turn of the
        # wrist (the planner's nearest goal by the largest joint change would take another branch)
        for index in scene.capture_order()[:1]:
            first = scene.tank_to_world(scene.tile_pose_in_tank(*index, "hover"))
            assert np.allclose(home[:3, :3], first[:3, :3], atol=1e-3), (arm, index)
    # the two-arm mission (cgras.ros.mission_multi.MISSION_OF): each arm's CaptureAllTask takes its
    # share from the scene; arm2 waits for arm1's capture and stow before its own
    from cgras.ros.mission_multi import MISSION_OF
    assert [n for n, _ in MISSION_OF["arm2"]][:3] == ["CalibrateTask", "WaitFor", "CaptureAllTask"]
    assert all(p == {} for arm in ARMS for n, p in MISSION_OF[arm] if n == "CaptureAllTask")
    # near halves: arm1's home over the tank's -x side, arm2's over +x, far enough apart to calibrate at once
    assert tips["arm1"][0] < 0.75 < tips["arm2"][0]
    assert np.linalg.norm(tips["arm1"] - tips["arm2"]) > 0.3


def test_base_scene_errors_name_the_file(tmp_path):
    bad = tmp_path / "scene.yaml"
    bad.write_text("base_scene: nowhere.yaml\n")
    with pytest.raises(SceneConfigError, match="nowhere.yaml"):
        CGRASSceneModel.load(str(bad))
    bad.write_text(f"base_scene: {scene_path('arm1')}\n")
    with pytest.raises(SceneConfigError, match="without a base_scene of its own"):
        CGRASSceneModel.load(str(bad))
    bad.write_text(f"base_scene: {os.path.join(CONFIG, 'cgras_scene.yaml')}\ncapture_tiles: [[0, 0], [0, 0]]\n")
    with pytest.raises(SceneConfigError, match=r"capture_tiles: tiles\[1\]: tile \[0, 0\] is listed twice"):
        CGRASSceneModel.load(str(bad))


def _tile_poses(scene, index):
    """World poses of ee_tip that CaptureTask visits for a tile: hover with the tile's rotation,
    tilted at hover, tilted submerged; and the middle at hover with that rotation."""
    x, y = index
    rot = scene.tile_rotation(x, y)
    tilt = scene.lookup_rotation(scene.tilt_rotation, current_rpy=rot)
    hover = scene.tile_pose_in_tank(x, y, "hover")
    ox, oy, zh = hover[:3]
    zs = scene.lookup_z_level_pose("submerged")
    middle = list(scene.middle_position("hover"))
    return [scene.tank_to_world(p) for p in (hover, [ox, oy, zh] + tilt, [ox, oy, zs] + tilt, middle + rot)]


@pytest.mark.parametrize("arm", ARMS)
def test_every_tile_of_an_arms_share_is_reachable_by_its_prefixed_model(arm, scenes, models):
    scene, model = scenes[arm], models[arm]
    home = np.asarray(scene.named_pose("home"))
    for true_pose in (False, True):   # the nominal tank and the true one calibration will find
        scene.set_tank_pose(scene.cell.tank_pose(true_pose), "test", calibrated=true_pose)
        for index in scene.capture_order():
            for T in _tile_poses(scene, index):
                result = solve_ik(model, T, seed=home)
                assert result.success, (arm, index, true_pose, result)
    scene.reset_tank_pose()


def test_capture_all_takes_a_tile_subset_and_validates_it(scenes):
    scene = scenes["arm1"]
    validate = validator_for("CaptureAllTask", scene, require_calibration=False)
    assert validate({}) is None and validate({"tiles": [[2, 3], [0, 0]]}) is None
    assert "tiles[0]" in validate({"tiles": [[2]]})
    assert "tile_x must be an integer in 0..2" in validate({"tiles": [[5, 0]]})
    assert "unknown parameter(s) ['tile']" in validate({"tile": [0, 0]})
    assert "non-empty list" in validate({"tiles": []})
    assert scene.capture_order([[2, 3], [0, 0], [0, 1]]) == [(2, 3), (0, 0), (0, 1)]   # as given
    assert scene.capture_order() == [(0, 1), (0, 0), (1, 0), (1, 1), (0, 2), (0, 3)]   # capture_tiles, as given
    single = CGRASSceneModel.load(os.path.join(CONFIG, "cgras_scene.yaml"))
    assert len(single.capture_order()) == 12 and single.capture_order()[:4] == [(0, 0), (0, 1), (1, 1), (1, 0)]


def test_the_task_context_walks_the_tasks_tiles(scenes):
    import py_trees

    from task_trees.manager import blackboard_keys as keys
    from task_trees.manager.task import Task
    scene = scenes["arm2"]
    context = TaskContext("/multi_cell_test", scene)
    writer = py_trees.blackboard.Client(name="multi_cell_test_writer", namespace="/multi_cell_test")
    writer.register_key(key=keys.TASK, access=py_trees.common.Access.WRITE)
    writer.set(keys.TASK, Task("CaptureAllTask", {"tiles": [[1, 3], [2, 0]]}))
    context.reset_cursor()
    assert context.target_tile() == (1, 3)
    context.advance_cursor()
    assert context.target_tile() == (2, 0) and not context.all_tiles_done()
    context.advance_cursor()
    assert context.all_tiles_done()
    writer.set(keys.TASK, Task("CaptureAllTask", {}))
    context.reset_cursor()
    assert context.target_tile() == scene.capture_order()[0] == (2, 2)


def test_arm2_calibrates_from_its_home_on_a_rendered_image(scenes, models, tmp_path_factory):
    """arm2's prefixed robot at its home in a PyBullet world with the tank at its true pose."""
    from arm_commander.sim.config import SimDriverConfig
    from arm_commander.sim.driver import SimDriver
    from cgras.calibration import estimate_tank_pose, pose_error
    from cgras.cell import cell_description
    scene, model = scenes["arm2"], models["arm2"]
    q = np.asarray(scene.named_pose("home"))
    config = SimDriverConfig()
    names = [f"arm2_{n}" for n in config.joints.names]
    limits = {f"arm2_{k}": v for k, v in config.joints.acceleration_limits.items()}
    joints = dataclasses.replace(config.joints, names=names, initial_positions=dict(zip(names, q, strict=True)),
                                 acceleration_limits=limits)
    config = config.replace(joints=joints, texture_dir=str(tmp_path_factory.getbasetemp() / "textures"),
                            camera=dataclasses.replace(config.camera, frame="arm2_camera_optical_frame"),
                            range_finder=dataclasses.replace(config.range_finder, frame="arm2_range_finder_frame"))
    with open(model.urdf_path, encoding="utf-8") as f:
        driver = SimDriver(config, f.read(), cell=cell_description(scene.cell))
    try:
        future = driver.capture()
        driver.step()
        image = future.result(timeout=10)
    finally:
        driver.close()
    camera = model.frame_pose(q, scene.camera_frame)
    result = estimate_tank_pose(image.rgb, np.asarray(image.model.K()).reshape(3, 3), camera, scene.cell,
                                nominal_pose=scene.cell.tank_nominal_pose())
    assert result.success, result.reason
    assert result.tag_ids == (0, 1, 2, 3)
    dp, dr = pose_error(result.tank_pose, scene.cell.tank_true_pose())
    assert dp < 0.005 and math.degrees(dr) < 0.5, (dp, math.degrees(dr))
    assert tf.matrix_to_xyzrpy(camera)[0] > 0.75   # it looked from arm2's side
