"""A small neutral cell description in PyBullet (arm_commander.sim.cell_bodies), the sim plug-in
hook in a real SimDriver, and a frame moved in the commander's planning scene."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pybullet
import pytest

from arm_commander.cell import CellBuilder
from arm_commander.geometry import transforms as tf
from arm_commander.moves.move_group import MoveGroup
from arm_commander.sim.cell_bodies import build_cell, move_frame
from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.driver import SimDriver
from arm_commander.sim.plugins import PluginError, RenderedImage, load_plugins
from sim_test_helpers import URDF

REPO = Path(__file__).resolve().parents[3]
ROBOT_CONFIG = REPO / "config" / "robots" / "ur10_camera.yaml"
FIXTURE = [0.8, 0.0, 0.3, 0.0, 0.0, 0.3]
OFFSET = [0.02, 0.0, 0.0, 0.0, 0.0, 0.0]
START = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    d = tmp_path_factory.mktemp("cell")
    png = d / "label.png"
    img = np.zeros((32, 32, 3), np.uint8)
    img[:, :16] = (255, 0, 0)            # left half red, right half blue (RGB)
    img[:, 16:] = (0, 0, 255)
    cv2.imwrite(str(png), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    return (CellBuilder("world")
            .box("floor", (3, 3, 0.02), pose=[0, 0, -0.01, 0, 0, 0], rgba=(0.5, 0.5, 0.5, 1))
            .frame("fixture", FIXTURE, true_offset=OFFSET)
            .frame("plate", [0.0, 0.0, 0.05, 0, 0, 0], parent="fixture")
            .box("table", (0.4, 0.3, 0.02), frame="fixture", rgba=(0.2, 0.6, 0.2, 1))
            .sphere("ball", 0.03, frame="plate", pose=[0.1, 0.1, 0.03, 0, 0, 0], visual=False)
            .cylinder("post", 0.02, 0.2, pose=[-0.5, 0.5, 0.1, 0, 0, 0], collision=False)
            .textured_quad("label", (0.2, 0.2), str(png), frame="plate", pose=[0, 0, 0.001, 0, 0, 0])
            .build())


@pytest.fixture
def client():
    cid = pybullet.connect(pybullet.DIRECT)
    yield cid
    pybullet.disconnect(cid)


@pytest.mark.parametrize("use_true_pose", [False, True])
def test_bodies_sit_at_their_frames(client, cell, tmp_path, use_true_pose):
    bodies = build_cell(client, cell, tmp_path, use_true_pose=use_true_pose)
    assert set(bodies.bodies) == {"floor", "table", "ball", "post", "label"}
    assert set(bodies.collision_bodies()) == {"floor", "table", "ball"}
    for name in bodies.bodies:
        pos, quat = pybullet.getBasePositionAndOrientation(bodies.body_id(name), physicsClientId=client)
        np.testing.assert_allclose(tf.pose_to_matrix(pos, quat), cell.object_pose(name, use_true_pose), atol=1e-6)
    np.testing.assert_allclose(bodies.frame_pose("plate"), cell.frame_pose("plate", use_true_pose))
    lo, hi = pybullet.getAABB(bodies.body_id("ball"), -1, physicsClientId=client)
    np.testing.assert_allclose(np.subtract(hi, lo), [0.06] * 3, atol=2e-3)
    for visual_only in ("post", "label"):
        assert pybullet.getCollisionShapeData(bodies.body_id(visual_only), -1, physicsClientId=client) == ()
    # Collision only: nothing to see (PyBullet would draw the collision shape; it is transparent).
    assert all(shape[7][3] == 0.0 for shape in pybullet.getVisualShapeData(bodies.body_id("ball"),
                                                                           physicsClientId=client))
    assert bodies.name_of(bodies.body_id("table")) == "table"
    with pytest.raises(KeyError, match="no cell body named 'nope'"):
        bodies.body_id("nope")


def test_the_camera_sees_the_texture_as_drawn(client, cell, tmp_path):
    bodies = build_cell(client, cell, tmp_path)
    T = cell.object_pose("label", True)
    eye = tf.transform_points(T, [0, 0, 0.3])
    view = pybullet.computeViewMatrix(list(eye), list(T[:3, 3]), list(T[:3, 1]))
    proj = pybullet.computeProjectionMatrixFOV(30.0, 1.0, 0.01, 2.0)
    _, _, rgba, _, _ = pybullet.getCameraImage(64, 64, view, proj, renderer=pybullet.ER_TINY_RENDERER,
                                               physicsClientId=client)
    rgb = np.reshape(np.asarray(rgba, np.uint8), (64, 64, 4))[:, :, :3].astype(int)
    left, right = rgb[32, 24], rgb[32, 40]
    assert left[0] > 150 and left[2] < 80, f"left of the label should be red, got {left}"
    assert right[2] > 150 and right[0] < 80, f"right of the label should be blue, got {right}"
    assert bodies.collision_names == ("floor", "table", "ball")


def test_a_disconnected_client_is_refused(cell, tmp_path):
    cid = pybullet.connect(pybullet.DIRECT)
    pybullet.disconnect(cid)
    with pytest.raises(ValueError, match=f"PyBullet client {cid} is not connected"):
        build_cell(cid, cell, tmp_path)


# ------------------------------------------------------------------ the plug-in hook
class Recorder:
    """A plug-in: records the hooks' calls and inverts the camera image."""

    instances: list = []

    def __init__(self, cell):
        self.cell = cell
        self.built = None
        self.images = 0
        Recorder.instances.append(self)

    def after_world_built(self, world, bodies):
        self.built = (world, bodies)

    def post_process_image(self, image: RenderedImage) -> np.ndarray:
        self.images += 1
        assert image.depth.shape == image.rgb.shape[:2] and np.all(image.depth > 0)
        return 255 - image.rgb


def recorder(cell):
    return Recorder(cell)


def test_plugins_run_after_the_build_and_on_every_image(cell, tmp_path):
    Recorder.instances.clear()
    config = SimDriverConfig().replace(texture_dir=str(tmp_path), sim_plugins=("test_sim_cell_bodies:recorder",))
    driver = SimDriver(config, URDF.read_text(), cell=cell)
    try:
        (plugin,) = Recorder.instances
        assert plugin.cell is cell and plugin.built == (driver.world, driver.cell_bodies)
        assert driver.world.body_label(driver.cell_bodies.body_id("table"), -1) == "table"
        future = driver.capture()
        driver.step()
        inverted = future.result(timeout=10).rgb.astype(int)
        driver.camera.post_processors = ()
        future = driver.capture()
        driver.step()
        plain = future.result(timeout=10).rgb.astype(int)
        assert plugin.images == 1
        np.testing.assert_array_equal(inverted, 255 - plain)
    finally:
        driver.close()


def test_plugin_specs_are_checked():
    with pytest.raises(PluginError, match="cannot import 'no_such_module'"):
        load_plugins(["no_such_module:x"], None)
    with pytest.raises(PluginError, match="has no attribute 'nope'"):
        load_plugins(["test_sim_cell_bodies:nope"], None)
    assert len(load_plugins(["test_sim_cell_bodies:recorder"] * 2, None)) == 1


# ------------------------------------------------------------------ moving a frame (planning scene)
def test_moving_a_frame_moves_what_hangs_on_it(cell):
    group = MoveGroup.from_robot_config(str(ROBOT_CONFIG), cell, backend="local")
    try:
        assert set(group.cell_frame_names()) == {"fixture", "plate"}
        assert set(group.baseline_object_names()) == {"floor", "table", "ball"}
        floor = group.get_object("floor", START).pose
        moved = tf.xyzrpy_to_matrix([0.7, 0.1, 0.35, 0.0, 0.0, -0.2])
        group.set_cell_frame_pose("fixture", moved, None, START)
        np.testing.assert_allclose(group.frame_pose("fixture", None, START), moved, atol=1e-9)
        np.testing.assert_allclose(group.get_object("table", START).pose, moved, atol=1e-9)
        np.testing.assert_allclose(group.get_object("ball", START).pose,
                                   moved @ tf.make_transform((0.1, 0.1, 0.08)), atol=1e-9)
        np.testing.assert_allclose(group.frame_pose("plate", None, START), moved @ tf.make_transform((0, 0, 0.05)),
                                   atol=1e-9)
        np.testing.assert_allclose(group.get_object("floor", START).pose, floor)   # on the root: stays
        group.set_cell_frame_pose("plate", tf.make_transform((0, 0, 0.1)), "fixture", START)
        np.testing.assert_allclose(group.get_object("ball", START).pose,
                                   moved @ tf.make_transform((0.1, 0.1, 0.13)), atol=1e-9)
        np.testing.assert_allclose(group.get_object("table", START).pose, moved, atol=1e-9)
    finally:
        group.close()


# ------------------------------------------------------------------ moving a frame (simulation)
def _body_pose(client, bodies, name):
    return tf.pose_to_matrix(*pybullet.getBasePositionAndOrientation(bodies.body_id(name), physicsClientId=client))


def test_moving_a_frame_in_the_sim_moves_its_subtree(client, cell, tmp_path):
    bodies = build_cell(client, cell, tmp_path, use_true_pose=False)
    floor = _body_pose(client, bodies, "floor")
    moved = tf.xyzrpy_to_matrix([0.6, -0.2, 0.25, 0.0, 0.0, 0.5])
    names = move_frame(bodies, "fixture", moved)
    assert set(names) == {"table", "ball", "label"}
    np.testing.assert_allclose(bodies.frame_pose("fixture"), moved, atol=1e-9)
    np.testing.assert_allclose(_body_pose(client, bodies, "table"), moved, atol=1e-6)
    np.testing.assert_allclose(_body_pose(client, bodies, "ball"), moved @ tf.make_transform((0.1, 0.1, 0.08)),
                               atol=1e-6)
    np.testing.assert_allclose(_body_pose(client, bodies, "floor"), floor, atol=1e-9)
    with pytest.raises(KeyError, match="no movable cell frame 'world'"):
        move_frame(bodies, "world", moved)


def test_the_driver_moves_a_cell_frame_on_its_thread_and_refuses_bad_input(cell, tmp_path):
    driver = SimDriver(SimDriverConfig().replace(texture_dir=str(tmp_path)), URDF.read_text(), cell=cell)
    try:
        before = driver.cell_bodies.frame_pose("plate")
        for bad, match in (("nope", "unknown cell frame 'nope'"), ("world", "unknown cell frame 'world'")):
            with pytest.raises(ValueError, match=match):
                driver.move_cell_frame(bad, np.eye(4))
        with pytest.raises(ValueError, match="contains NaN"):
            driver.move_cell_frame("fixture", np.full((4, 4), np.nan))
        np.testing.assert_allclose(driver.cell_bodies.frame_pose("plate"), before)   # nothing moved
        target = tf.make_transform((0.9, 0.1, 0.3))
        future = driver.move_cell_frame("plate", target)
        driver.step()
        assert set(future.result(timeout=10)) == {"ball", "label"}
        np.testing.assert_allclose(driver.cell_bodies.frame_pose("plate"), target, atol=1e-9)
    finally:
        driver.close()
