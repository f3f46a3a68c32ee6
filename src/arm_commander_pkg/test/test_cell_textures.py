"""Tests of the generic textured OBJ meshes (arm_commander.cell.textures)."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from arm_commander.cell.textures import textured_quad_mesh, write_textured_plate_obj, write_textured_quad_obj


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


def test_textured_quad_mesh_copies_the_image_and_is_cached(tmp_path):
    png = tmp_path / "label.png"
    cv2.imwrite(str(png), np.full((8, 8, 3), 200, np.uint8))
    obj = textured_quad_mesh(tmp_path / "meshes", (0.2, 0.1), png)
    v, _, _, mtllib = parse_obj(obj)
    np.testing.assert_allclose(v.max(axis=0), [0.1, 0.05, 0])
    copy = obj.with_suffix(".png")
    assert copy.read_bytes() == png.read_bytes() and copy.name in obj.with_suffix(".mtl").read_text()
    stamp = obj.stat().st_mtime_ns
    assert textured_quad_mesh(tmp_path / "meshes", (0.2, 0.1), png) == obj and obj.stat().st_mtime_ns == stamp
    cv2.imwrite(str(png), np.full((8, 8, 3), 10, np.uint8))
    assert textured_quad_mesh(tmp_path / "meshes", (0.2, 0.1), png) != obj, "a changed image must give new files"
