"""The CGRAS cell description built by arm_commander.sim.cell_bodies.build_cell in a real PyBullet
DIRECT client, and the water plug-in (cgras.water)."""
from __future__ import annotations

import itertools
from pathlib import Path

import cv2
import numpy as np
import pybullet
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.sim import cell_bodies
from cgras.cell import TILE_LIFT, cell_description, load_cell
from cgras.water import water_plugin

REPO = Path(__file__).resolve().parents[3]
CONFIG = REPO / "config" / "cgras_cell.yaml"
WIDTH, HEIGHT = 640, 480


@pytest.fixture(scope="module")
def cell():
    return load_cell(CONFIG)


@pytest.fixture(scope="module")
def texture_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("textures")


@pytest.fixture
def client():
    cid = pybullet.connect(pybullet.DIRECT)
    yield cid
    pybullet.disconnect(cid)


def build_cell(client, cell, texture_dir, use_true_pose=True):
    """The CGRAS description's bodies, with the water plug-in's start-up (water hidden in DIRECT)."""
    description = cell_description(cell, texture_dir)
    bodies = cell_bodies.build_cell(client, description, texture_dir / "meshes", use_true_pose=use_true_pose)
    water_plugin(description).prepare(bodies)
    return bodies


def box_corners(T: np.ndarray, centre, half) -> np.ndarray:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return tf.transform_points(T, np.asarray(centre) + signs * np.asarray(half))


def aabb(client, body):
    lo, hi = pybullet.getAABB(body, -1, physicsClientId=client)
    return np.array(lo), np.array(hi)


class Camera:
    """Pinhole camera for the tests: renders with TinyRenderer and projects world points."""

    def __init__(self, client, eye, target, up, fov_deg=60.0):
        self.client = client
        self.view = pybullet.computeViewMatrix(list(eye), list(target), list(up))
        self.proj = pybullet.computeProjectionMatrixFOV(fov_deg, WIDTH / HEIGHT, 0.01, 5.0)

    def render(self) -> np.ndarray:
        _, _, rgba, _, _ = pybullet.getCameraImage(WIDTH, HEIGHT, self.view, self.proj,
                                                   renderer=pybullet.ER_TINY_RENDERER, physicsClientId=self.client)
        return np.reshape(np.asarray(rgba, np.uint8), (HEIGHT, WIDTH, 4))[:, :, :3]

    def project(self, point) -> np.ndarray:
        # PyBullet returns OpenGL column-major matrices.
        V = np.array(self.view).reshape(4, 4).T
        P = np.array(self.proj).reshape(4, 4).T
        clip = P @ V @ np.append(point, 1.0)
        ndc = clip[:3] / clip[3]
        return np.array([(ndc[0] + 1) / 2 * WIDTH, (1 - ndc[1]) / 2 * HEIGHT])


def detect_tags(rgb: np.ndarray):
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11),
                                       cv2.aruco.DetectorParameters())
    corners, ids, _ = detector.detectMarkers(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY))
    if ids is None:
        return {}
    return {int(i): c.reshape(4, 2) for i, c in zip(ids.ravel(), corners, strict=False)}


@pytest.mark.parametrize("use_true_pose", [False, True])
def test_collision_bodies_match_the_config(client, cell, texture_dir, use_true_pose):
    bodies = build_cell(client, cell, texture_dir, use_true_pose=use_true_pose)
    T = cell.tank_pose(use_true_pose)
    np.testing.assert_allclose(bodies.frame_pose("tank"), T)
    t = cell.tank
    ox, oy = t.outer_size
    ix, iy = t.inner_size
    wt, wh = t.wall_thickness, t.wall_height
    expected = {
        "floor": box_corners(np.eye(4), (0, 0, -0.01), (2.0, 2.0, 0.01)),
        "tank_stand": box_corners(T, (0, 0, -t.floor_thickness - t.stand.height / 2),
                                  (ox / 2, oy / 2, t.stand.height / 2)),
        "tank_floor": box_corners(T, (0, 0, -t.floor_thickness / 2), (ox / 2, oy / 2, t.floor_thickness / 2)),
        "tank_wall_x_pos": box_corners(T, ((ix + wt) / 2, 0, wh / 2), (wt / 2, oy / 2, wh / 2)),
        "tank_wall_x_neg": box_corners(T, (-(ix + wt) / 2, 0, wh / 2), (wt / 2, oy / 2, wh / 2)),
        "tank_wall_y_pos": box_corners(T, (0, (iy + wt) / 2, wh / 2), (ix / 2, wt / 2, wh / 2)),
        "tank_wall_y_neg": box_corners(T, (0, -(iy + wt) / 2, wh / 2), (ix / 2, wt / 2, wh / 2)),
    }
    tags = t.apriltags
    for m in tags.markers:
        expected[f"apriltag_{m.id}"] = box_corners(T @ t.marker_pose(m.id), (0, 0, -tags.plate_thickness / 2),
                                                   (tags.plate_size / 2, tags.plate_size / 2, tags.plate_thickness / 2))
    assert set(bodies.collision_bodies()) == set(expected)
    for name, corners in expected.items():
        lo, hi = aabb(client, bodies.body_id(name))
        np.testing.assert_allclose(lo, corners.min(axis=0), atol=1e-4, err_msg=name)
        np.testing.assert_allclose(hi, corners.max(axis=0), atol=1e-4, err_msg=name)
    # The tank rests on its stand, which stands on the floor.
    assert aabb(client, bodies.body_id("tank_stand"))[0][2] == pytest.approx(0.0, abs=0.02)
    water_z = pybullet.getBasePositionAndOrientation(bodies.body_id("water"), physicsClientId=client)[0][2]
    assert water_z == pytest.approx(cell.water_surface_z(use_true_pose))


def test_visual_only_bodies_sit_where_the_config_says(client, cell, texture_dir):
    bodies = build_cell(client, cell, texture_dir)
    T = cell.tank_true_pose()
    for tx, ty in cell.tank.tiles.indices():
        body = bodies.body_id(f"tile_{tx}_{ty}")
        assert pybullet.getCollisionShapeData(body, -1, physicsClientId=client) == ()
        pos, quat = pybullet.getBasePositionAndOrientation(body, physicsClientId=client)
        expected = T @ cell.tile_centre(tx, ty) @ tf.make_transform((0, 0, TILE_LIFT))
        np.testing.assert_allclose(tf.pose_to_matrix(pos, quat), expected, atol=1e-6)
    water = bodies.body_id("water")
    assert pybullet.getCollisionShapeData(water, -1, physicsClientId=client) == ()
    assert pybullet.getBasePositionAndOrientation(water, physicsClientId=client)[0][2] == pytest.approx(0.68)
    assert bodies.name_of(water) == "water"
    with pytest.raises(KeyError, match="no cell body named 'tile_9_9'"):
        bodies.body_id("tile_9_9")


def test_view_from_above_detects_all_tags_where_they_are(client, cell, texture_dir, tmp_path):
    bodies = build_cell(client, cell, texture_dir)
    centre = bodies.frame_pose("tank")[:3, 3]
    camera = Camera(client, centre + [0, 0, 1.2], centre, up=(0, 1, 0))
    image = camera.render()
    cv2.imwrite(str(tmp_path / "top.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))  # kept for inspection
    found = detect_tags(image)
    assert sorted(found) == cell.tank.apriltags.ids
    for tag_id, corners in found.items():
        T_marker = cell.marker_pose_in_world(tag_id, use_true_pose=True)
        expected_centre = camera.project(T_marker[:3, 3])
        assert np.linalg.norm(corners.mean(axis=0) - expected_centre) < 3.0, f"tag {tag_id} off its pose"
        # Corner 0 is the tag's top-left: printed top towards the tank's +y, right towards +x.
        top_left = camera.project(tf.transform_points(T_marker, [-0.03, 0.03, 0]))
        assert np.linalg.norm(corners[0] - top_left) < 3.0, f"tag {tag_id} is rotated or mirrored"


def tile_view(client, cell, tile, height=0.12) -> Camera:
    """Camera looking straight down at a tile from `height` above it (under the water surface)."""
    T = cell.tile_centre_in_world(*tile, use_true_pose=True)
    eye = tf.transform_points(T, [0, 0, height])
    return Camera(client, eye, T[:3, 3], up=T[:3, 1])


def saturated_mean_colour(rgb: np.ndarray) -> np.ndarray:
    """Mean RGB of the coloured pixels (not the white disc, black print or grey tank)."""
    saturated = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[:, :, 1] > 80
    assert saturated.mean() > 0.3, "too few coloured pixels: is the tile texture missing?"
    return rgb[saturated].astype(float).mean(axis=0)


def test_images_centred_on_different_tiles_differ(client, cell, texture_dir):
    build_cell(client, cell, texture_dir)
    images = {tile: tile_view(client, cell, tile).render() for tile in cell.tank.tiles.indices()}
    np.testing.assert_array_equal(tile_view(client, cell, (0, 0)).render(), images[(0, 0)])  # deterministic
    colours = {tile: saturated_mean_colour(img) for tile, img in images.items()}
    for a, b in itertools.combinations(images, 2):
        pixel_diff = np.abs(images[a].astype(float) - images[b].astype(float)).mean()
        colour_diff = np.linalg.norm(colours[a] - colours[b])
        assert pixel_diff > 15.0, f"tiles {a} and {b}: images differ by {pixel_diff:.1f} grey levels only"
        assert colour_diff > 30.0, f"tiles {a} and {b}: colours differ by {colour_diff:.1f} only"


def test_water_surface_hidden_in_direct_mode_unless_asked(client, cell, texture_dir):
    camera_above = lambda: tile_view(client, cell, (1, 1), height=0.40)  # noqa: E731
    description = cell_description(cell, texture_dir)
    bodies = cell_bodies.build_cell(client, description, texture_dir / "meshes")
    plugin = water_plugin(description)
    plugin.prepare(bodies)
    clear = camera_above().render().astype(float)
    plugin.prepare(bodies, show_water=True)
    murky = camera_above().render().astype(float)
    assert np.abs(clear - murky).mean() > 30.0
    # With the water drawn (opaque in TinyRenderer) the centre pixel takes the water colour.
    water = np.array(cell.tank.water_rgba[:3]) * 255
    assert np.abs(murky[HEIGHT // 2, WIDTH // 2] - water).max() < 60
    plugin.prepare(bodies, show_water=False)
    np.testing.assert_array_equal(camera_above().render().astype(float), clear)


def test_build_cell_rejects_a_disconnected_client(cell, texture_dir):
    cid = pybullet.connect(pybullet.DIRECT)
    pybullet.disconnect(cid)
    with pytest.raises(ValueError, match=f"PyBullet client {cid} is not connected"):
        cell_bodies.build_cell(cid, cell_description(cell, texture_dir), texture_dir / "meshes")
