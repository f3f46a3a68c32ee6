"""Tests of the CGRAS AprilTag / tile textures (cgras.textures)."""
from __future__ import annotations

import itertools
from pathlib import Path

import cv2
import numpy as np
import pytest

from cgras.cell import load_cell
from cgras.textures import apriltag_image, generate_cell_textures, tile_image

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
