"""Calibration on real rendered images: a PyBullet DIRECT world with the real cell, the tank at
its true pose (nominal * true_offset, which only the simulator applies), the UR10 at the scene's
home pose; the camera pose from forward kinematics of the planning model."""
from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.planning.robot_model import RobotModel
from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.driver import SimDriver
from cgras.calibration import detect_tags, estimate_tank_pose, pose_error
from cgras.cell import cell_description
from cgras.scene import CGRASSceneModel

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
URDF = os.path.join(REPO, "urdf", "ur10_camera.urdf")


@pytest.fixture(scope="module")
def scene():
    return CGRASSceneModel.load()


def render_at(scene, joints, tmp_path_factory, cell=None):
    """One camera image of a SimDriver built with the arm at `joints`; (rgb, K, T_world_camera)."""
    config = SimDriverConfig()
    initial = dict(zip(config.joints.names, joints, strict=False))
    joints_cfg = dataclasses.replace(config.joints, initial_positions=initial)
    config = config.replace(joints=joints_cfg, texture_dir=str(tmp_path_factory.getbasetemp() / "textures"))
    with open(URDF, encoding="utf-8") as f:
        driver = SimDriver(config, f.read(), cell=cell_description(cell or scene.cell))
    try:
        future = driver.capture()
        driver.step()
        image = future.result(timeout=10)
    finally:
        driver.close()
    robot = RobotModel.from_urdf(URDF, config.joints.names, "ee_tip")
    camera = robot.frame_pose(np.asarray(joints, dtype=float), "camera_optical_frame")
    return image.rgb, np.asarray(image.model.K()).reshape(3, 3), camera


@pytest.fixture(scope="module")
def home_image(scene, tmp_path_factory):
    return render_at(scene, scene.named_pose("home"), tmp_path_factory)


def test_home_view_shows_all_four_tags(scene, home_image):
    rgb, _, _ = home_image
    assert [d.tag_id for d in detect_tags(rgb)] == [0, 1, 2, 3]


def test_finds_the_injected_tank_offset_within_5mm_and_half_a_degree(scene, home_image):
    rgb, K, camera = home_image
    nominal, truth = scene.cell.tank_nominal_pose(), scene.cell.tank_true_pose()
    result = estimate_tank_pose(rgb, K, camera, scene.cell, nominal_pose=nominal)
    assert result.success, result.reason
    assert result.tag_ids == (0, 1, 2, 3) and result.reprojection_error_px < 1.0
    dp, dr = pose_error(result.tank_pose, truth)
    assert dp < 0.005 and math.degrees(dr) < 0.5, (dp, math.degrees(dr))
    # the offset really had to be found: the nominal pose is centimetres and degrees off
    dp0, dr0 = pose_error(nominal, truth)
    assert dp0 > 0.03 and math.degrees(dr0) > 1.5


def test_a_moved_tank_is_found_from_the_config_change(scene, tmp_path_factory):
    import yaml

    from cgras.cell import cell_from_dict
    with open(scene.cell_source, encoding="utf-8") as f:
        data = yaml.safe_load(f)
    data["tank"]["true_offset"] = [-0.02, 0.03, 0.005, 0.01, -0.008, -0.05]
    cell = cell_from_dict(data, "moved tank")
    rgb, K, camera = render_at(scene, scene.named_pose("home"), tmp_path_factory, cell=cell)
    result = estimate_tank_pose(rgb, K, camera, cell, nominal_pose=cell.tank_nominal_pose())
    assert result.success, result.reason
    dp, dr = pose_error(result.tank_pose, cell.tank_true_pose())
    assert dp < 0.005 and math.degrees(dr) < 0.5, (dp, math.degrees(dr))


def test_no_tags_in_view_fails_with_the_reason(scene, tmp_path_factory):
    away = [math.pi] + scene.named_pose("stow")[1:]     # the stow shape turned to the floor behind the robot
    rgb, K, camera = render_at(scene, away, tmp_path_factory)
    result = estimate_tank_pose(rgb, K, camera, scene.cell)
    assert not result.success and result.reason == "no AprilTags detected in the image"


def test_too_few_tags_fails_naming_what_was_seen(scene, home_image):
    rgb, K, camera = home_image
    covered = rgb.copy()
    for d in detect_tags(rgb)[:2]:       # paint over two of the tags in the real image
        x0, y0 = d.corners.min(axis=0).astype(int) - 6
        x1, y1 = d.corners.max(axis=0).astype(int) + 6
        covered[max(y0, 0):y1, max(x0, 0):x1] = 128
    result = estimate_tank_pose(covered, K, camera, scene.cell)
    assert not result.success
    assert "only 2 of the tank's tags detected (ids [2, 3]" in result.reason and "at least 3 required" in result.reason


def test_high_reprojection_error_fails(scene, home_image):
    rgb, K, camera = home_image
    wrong_K = K.copy()
    wrong_K[0, 0] *= 1.15        # a wrong focal length in x cannot fit every corner
    result = estimate_tank_pose(rgb, wrong_K, camera, scene.cell, max_reprojection_error_px=1.0)
    assert not result.success and "reprojection error" in result.reason and "exceeds 1 px" in result.reason


def test_implausible_estimate_fails(scene, home_image):
    rgb, K, camera = home_image
    far = scene.cell.tank_nominal_pose() @ tf.make_transform((0.5, 0.0, 0.0))
    result = estimate_tank_pose(rgb, K, camera, scene.cell, nominal_pose=far)
    assert not result.success and "implausible" in result.reason


def test_malformed_image_is_rejected():
    with pytest.raises(ValueError, match="expected an RGB uint8 image"):
        detect_tags(np.zeros((10, 10), dtype=np.uint8))
