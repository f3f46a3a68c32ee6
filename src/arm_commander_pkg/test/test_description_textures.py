"""Tests of the AprilTag / tile textures and the textured OBJ meshes."""
from __future__ import annotations

import itertools
from pathlib import Path

import cv2
import numpy as np
import pytest

from arm_commander.cell import load_cell
from arm_commander.cell.textures import (
    apriltag_image,
    generate_cell_textures,
    tile_image,
    write_textured_plate_obj,
    write_textured_quad_obj,
)

REPO = Path(__file__).resolve().parents[3]
CONFIG = REPO / "config" / "cgras_cell.yaml"


@pytest.fixture(scope="module")
def cell():
    return load_cell(CONFIG)


def detect_tags(gray: np.ndarray):
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11),
                                       cv2.aruco.DetectorParameters())
    corners, ids, _ = detector.detectMarkers(gray)
    return corners, ([] if ids is None else ids.ravel().tolist())


@pytest.mark.parametrize("tag_id", [0, 1, 2, 3, 586])
def test_apriltag_image_decodes_to_its_id(tag_id):
    img = apriltag_image(tag_id, "tag36h11", 0.06, 0.08)
    _, ids = detect_tags(img)
    assert ids == [tag_id]


def test_apriltag_quiet_zone_matches_plate_to_tag_ratio():
    img = apriltag_image(5, "tag36h11", 0.06, 0.08, pixels_per_bit=16)
    dark_rows = np.flatnonzero((img < 128).any(axis=1))
    dark_cols = np.flatnonzero((img < 128).any(axis=0))
    black = dark_rows[-1] - dark_rows[0] + 1
    assert black == 8 * 16
    assert img.shape[0] == img.shape[1]
    assert black / img.shape[0] == pytest.approx(0.06 / 0.08, abs=1.0 / img.shape[0])
    assert dark_rows[0] == dark_cols[0] == img.shape[0] - 1 - dark_rows[-1]  # centred
    assert (img[: dark_rows[0]] == 255).all()


@pytest.mark.parametrize("args, fragment", [
    ((587, "tag36h11", 0.06, 0.08), "AprilTag id 587 outside tag36h11"),
    ((1, "tag16h5", 0.06, 0.08), "family 'tag16h5' not supported"),
    ((1, "tag36h11", 0.08, 0.08), "smaller than plate_size"),
])
def test_apriltag_image_rejects_bad_input(args, fragment):
    with pytest.raises(ValueError, match=fragment):
        apriltag_image(*args)


def test_tile_images_are_pairwise_distinct(cell):
    grid = cell.tank.tiles
    images = {ij: tile_image(*ij, grid).astype(float) for ij in grid.indices()}
    for a, b in itertools.combinations(images, 2):
        diff = np.abs(images[a] - images[b]).mean()
        assert diff > 20.0, f"tiles {a} and {b} differ by only {diff:.1f} grey levels on average"
    with pytest.raises(ValueError, match=r"tile \(3, 0\)"):
        tile_image(3, 0, grid)


def test_generation_is_deterministic_and_cached(tmp_path, cell):
    first = generate_cell_textures(cell, tmp_path / "a")
    stamps = {p: p.stat().st_mtime_ns for p in first.directory.iterdir()}
    again = generate_cell_textures(cell, tmp_path / "a")
    assert again.tile_png == first.tile_png and again.apriltag_obj == first.apriltag_obj
    assert {p: p.stat().st_mtime_ns for p in first.directory.iterdir()} == stamps, "cached files were rewritten"
    other = generate_cell_textures(cell, tmp_path / "b")
    for ij, png in first.tile_png.items():
        assert png.read_bytes() == other.tile_png[ij].read_bytes()
    for tag_id, png in first.apriltag_png.items():
        assert png.read_bytes() == other.apriltag_png[tag_id].read_bytes()
        _, ids = detect_tags(cv2.imread(str(png), cv2.IMREAD_GRAYSCALE))
        assert ids == [tag_id]
    assert set(first.tile_obj) == set(cell.tank.tiles.indices())
    assert set(first.apriltag_obj) == set(cell.tank.apriltags.ids)
    assert not [p for p in first.directory.iterdir() if p.name.startswith(".")], "temporary files left behind"


def parse_obj(path: Path):
    v, vt, faces, mtllib = [], [], [], None
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            v.append([float(x) for x in parts[1:]])
        elif parts[0] == "vt":
            vt.append([float(x) for x in parts[1:]])
        elif parts[0] == "f":
            faces.append([tuple(int(i) - 1 for i in corner.split("/")) for corner in parts[1:]])
        elif parts[0] == "mtllib":
            mtllib = parts[1]
    return np.array(v), np.array(vt), faces, mtllib


def test_quad_obj_maps_image_right_to_x_and_top_to_y(tmp_path):
    png = tmp_path / "t.png"
    cv2.imwrite(str(png), np.zeros((4, 4, 3), np.uint8))
    obj = write_textured_quad_obj(tmp_path / "quad.obj", 0.2, 0.1, png)
    v, vt, faces, mtllib = parse_obj(obj)
    assert mtllib == "quad.mtl" and f"map_Kd {png.name}" in (tmp_path / "quad.mtl").read_text()
    np.testing.assert_allclose(v.min(axis=0), [-0.1, -0.05, 0])
    np.testing.assert_allclose(v.max(axis=0), [0.1, 0.05, 0])
    for face in faces:
        for vi, ti, _ in face:
            # u grows with x, v with y (OBJ v = 0 is the bottom of the image).
            np.testing.assert_allclose(vt[ti], [(v[vi][0] + 0.1) / 0.2, (v[vi][1] + 0.05) / 0.1])
        a, b, c = (v[vi] for vi, _, _ in face)
        assert np.cross(b - a, c - a)[2] > 0, "quad faces must point along +z"


def test_plate_obj_is_a_closed_box_with_outward_faces(tmp_path):
    png = tmp_path / "t.png"
    cv2.imwrite(str(png), np.zeros((4, 4, 3), np.uint8))
    v, _, faces, _ = parse_obj(write_textured_plate_obj(tmp_path / "plate.obj", 0.08, 0.08, 0.005, png))
    np.testing.assert_allclose(v.min(axis=0), [-0.04, -0.04, -0.005])
    np.testing.assert_allclose(v.max(axis=0), [0.04, 0.04, 0.0])
    assert len(faces) == 12
    centre = np.array([0, 0, -0.0025])
    for face in faces:
        a, b, c = (v[vi] for vi, _, _ in face)
        assert np.dot(np.cross(b - a, c - a), (a + b + c) / 3 - centre) > 0


def test_mesh_and_texture_must_share_a_directory(tmp_path):
    (tmp_path / "sub").mkdir()
    with pytest.raises(ValueError, match="must be in the same directory"):
        write_textured_quad_obj(tmp_path / "sub" / "q.obj", 1, 1, tmp_path / "t.png")
