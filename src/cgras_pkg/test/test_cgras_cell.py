"""Tests of the CGRAS cell config loader (cgras.cell_model) and the URDF of its generic description."""
from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from arm_commander.cell.urdf_writer import main as cell_urdf_main
from arm_commander.cell.urdf_writer import write_cell_urdf
from arm_commander.geometry import transforms as tf
from cgras.cell import TILE_LIFT, CellConfigError, cell_description, cell_from_dict, load_cell

REPO = Path(__file__).resolve().parents[3]
CONFIG = REPO / "config" / "cgras_cell.yaml"


@pytest.fixture(scope="module")
def raw_config() -> dict:
    return yaml.safe_load(CONFIG.read_text())


@pytest.fixture(scope="module")
def cell():
    return load_cell(CONFIG)


def write_config(tmp_path: Path, data) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# ---------------------------------------------------------------------------------------------
# Loading the real config


def test_real_config_loads_with_its_values(cell):
    assert cell.frame == "world"
    assert cell.floor.size == (4.0, 4.0, 0.02)
    assert cell.pedestal.top_z == pytest.approx(0.80)
    t = cell.tank
    assert t.inner_size == (0.50, 0.70)
    assert t.outer_size == pytest.approx((0.54, 0.74))
    assert (t.tiles.rows, t.tiles.cols) == (3, 4)
    assert t.apriltags.ids == [0, 1, 2, 3]
    assert t.apriltags.plate_thickness == pytest.approx(0.005)
    assert cell.source == str(CONFIG)


def test_tank_true_pose_is_nominal_composed_with_offset_in_tank_frame(cell):
    nominal, true = cell.tank_nominal_pose(), cell.tank_true_pose()
    np.testing.assert_allclose(nominal, tf.xyzrpy_to_matrix([0.75, 0.0, 0.50, 0, 0, 0]))
    # The nominal pose has no rotation, so the offset appears unchanged in the world.
    np.testing.assert_allclose(true[:3, 3] - nominal[:3, 3], [0.03, -0.02, 0.0], atol=1e-12)
    assert tf.rotation_angle(nominal[:3, :3], true[:3, :3]) == pytest.approx(0.035)
    assert not np.allclose(true, nominal)
    np.testing.assert_allclose(cell.tank_pose(True), true)
    np.testing.assert_allclose(cell.tank_pose(False), nominal)


def test_true_offset_is_applied_in_the_rotated_tank_frame(raw_config):
    data = copy.deepcopy(raw_config)
    data["tank"]["nominal_pose"] = [0.75, 0.0, 0.50, 0.0, 0.0, np.pi / 2]
    data["tank"]["true_offset"] = [0.03, 0.0, 0.0, 0.0, 0.0, 0.1]
    c = cell_from_dict(data)
    true = c.tank_true_pose()
    # Tank x points along world y, so +3 cm along the tank's x moves the tank along world +y.
    np.testing.assert_allclose(true[:3, 3], [0.75, 0.03, 0.50], atol=1e-12)
    np.testing.assert_allclose(tf.matrix_to_rpy(true[:3, :3]), [0, 0, np.pi / 2 + 0.1], atol=1e-12)


def test_tile_centres_in_tank_and_world(cell):
    np.testing.assert_allclose(cell.tile_centre(0, 0)[:3, 3], [-0.16, -0.24, 0.0])
    np.testing.assert_allclose(cell.tile_centre(2, 3)[:3, 3], [0.16, 0.24, 0.0], atol=1e-12)
    np.testing.assert_allclose(cell.tile_centre(1, 2)[:3, :3], np.eye(3))
    np.testing.assert_allclose(cell.tile_centre_in_world(0, 0)[:3, 3], [0.59, -0.24, 0.50], atol=1e-12)
    true_world = cell.tile_centre_in_world(2, 3, use_true_pose=True)
    np.testing.assert_allclose(true_world, cell.tank_true_pose() @ cell.tile_centre(2, 3))
    assert len(cell.tank.tiles.indices()) == 12


@pytest.mark.parametrize("index", [(3, 0), (0, 4), (-1, 0), (0.5, 1), (True, 0)])
def test_tile_index_outside_grid_is_rejected(cell, index):
    with pytest.raises(ValueError, match=r"tile \(.*\): tile_[xy] must be an integer"):
        cell.tile_centre(*index)


def test_marker_poses_and_water_surface(cell):
    np.testing.assert_allclose(cell.tank.marker_pose(2)[:3, 3], [0.29, 0.39, 0.255], atol=1e-12)
    np.testing.assert_allclose(cell.marker_pose_in_world(0)[:3, 3], [0.46, -0.39, 0.755], atol=1e-12)
    with pytest.raises(ValueError, match=r"no AprilTag with id 9 \(ids: \[0, 1, 2, 3\]\)"):
        cell.tank.marker_pose(9)
    assert cell.water_surface_z() == pytest.approx(0.68)
    assert cell.water_surface_z(use_true_pose=True) == pytest.approx(0.68)


# ---------------------------------------------------------------------------------------------
# Validation errors: each names the file, the key path and the bad value


def _set(data, dotted, value):
    *parents, last = dotted.split(".")
    node = data
    for p in parents:
        node = node[int(p)] if isinstance(node, list) else node[p]
    if value is _DELETE:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


_DELETE = object()

BAD_VALUES = [
    ("tank.inner_size", [0.5], "tank.inner_size: expected 2 positive numbers, got [0.5]"),
    ("tank.inner_size", _DELETE, "tank.inner_size: missing key"),
    ("floor.size", [4.0, -4.0, 0.02], "floor.size: expected 3 positive numbers, got [4.0, -4.0, 0.02]"),
    ("tank.wall_height", "high", "tank.wall_height: expected a positive number, got 'high'"),
    ("tank.wall_thickness", -0.02, "tank.wall_thickness: expected a positive number, got -0.02"),
    ("tank.floor_thickness", True, "tank.floor_thickness: expected a positive number, got True"),
    ("tank.nominal_pose", [0.75, 0.0, 0.5], "tank.nominal_pose: expected 6 numbers, got [0.75, 0.0, 0.5]"),
    ("tank.true_offset", [0, 0, 0, 0, 0, "x"], "tank.true_offset: expected 6 numbers, got [0, 0, 0, 0, 0, 'x']"),
    ("tank.rgba", [1.0, 0.5, 0.5, 2.0], "tank.rgba: expected 4 numbers in [0, 1], got [1.0, 0.5, 0.5, 2.0]"),
    ("tank.stand.height", _DELETE, "tank.stand.height: missing key"),
    ("tank.stand", 0.48, "tank.stand: expected a mapping, got 0.48"),
    ("tank.tiles.rows", 0, "tank.tiles.rows: expected an integer >= 1, got 0"),
    ("tank.tiles.cols", 2.5, "tank.tiles.cols: expected an integer >= 1, got 2.5"),
    ("tank.tiles.size", 0.2, "tank.tiles.size: tiles of size 0.2 overlap at pitch [0.16, 0.16]"),
    ("tank.tiles.first_centre", [-0.20, -0.24], "tank.tiles: tile (0, 0) reaches 0.27 from the centre along x"),
    ("tank.water_depth", 0.30, "tank.water_depth: water depth 0.3 exceeds the wall height 0.25"),
    ("tank.stand.height", 0.40, "tank.nominal_pose: z = 0.5 but the tank floor top must be at stand.height"),
    ("tank.apriltags.family", "tag25h9", "tank.apriltags.family: unsupported AprilTag family 'tag25h9'"),
    ("tank.apriltags.plate_size", 0.05, "tank.apriltags.plate_size: plate (0.05) must be larger than the tag (0.06)"),
    ("tank.apriltags.markers.1.id", 0, "tank.apriltags.markers[1].id: duplicate AprilTag id 0"),
    ("tank.apriltags.markers.2.id", 587, "tank.apriltags.markers[2].id: id 587 outside tag36h11 (0..586)"),
    ("tank.apriltags.markers.3.xy", [0.29], "tank.apriltags.markers[3].xy: expected 2 numbers, got [0.29]"),
    ("tank.apriltags.markers", [], "tank.apriltags.markers: expected a non-empty list, got []"),
    ("tank.inner_sise", [0.5, 0.7], "tank: unknown key(s) ['inner_sise']"),
    ("frame", "", "frame: expected a non-empty string, got ''"),
]


# Ids the same in every process (pytest-xdist compares them): the deletion marker by name.
_IDS = [f"{k}=" + ("<deleted>" if v is _DELETE else repr(v)) for k, v, _ in BAD_VALUES]


@pytest.mark.parametrize("key, value, message", BAD_VALUES, ids=_IDS)
def test_bad_config_value_names_file_key_and_value(tmp_path, raw_config, key, value, message):
    data = copy.deepcopy(raw_config)
    _set(data, key, value)
    path = write_config(tmp_path, data)
    with pytest.raises(CellConfigError) as info:
        load_cell(path)
    text = str(info.value)
    assert text.startswith(f"{path}: "), text
    assert message in text, text


def test_malformed_yaml_is_reported_with_the_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("frame: world\ntank: [1, 2\n")
    with pytest.raises(CellConfigError, match=rf"^{path}: malformed YAML"):
        load_cell(path)


def test_top_level_must_be_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(CellConfigError, match=r"<top level>: expected a mapping, got \[1, 2\]"):
        load_cell(path)


def test_missing_file_is_reported(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(CellConfigError, match=rf"^{path}: cannot read cell config"):
        load_cell(path)


def test_dict_source_name_appears_in_messages(raw_config):
    data = copy.deepcopy(raw_config)
    data["floor"]["size"] = [1, 2]
    with pytest.raises(CellConfigError, match=r"^param:/cell: floor.size: expected 3 positive numbers"):
        cell_from_dict(data, source="param:/cell")


# ---------------------------------------------------------------------------------------------
# Cell URDF


@pytest.mark.parametrize("use_true_pose", [False, True])
def test_cell_urdf_frames_match_the_cell(tmp_path, cell, use_true_pose):
    path = write_cell_urdf(cell_description(cell, tmp_path / "textures"), tmp_path / "cell.urdf",
                           use_true_pose=use_true_pose)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))

    def placement(name):
        assert model.existFrame(name), f"frame {name} missing from the cell URDF"
        return data.oMf[model.getFrameId(name)].homogeneous

    np.testing.assert_allclose(placement("tank"), cell.tank_pose(use_true_pose), atol=1e-9)
    for tx, ty in cell.tank.tiles.indices():
        # The tile quads float TILE_LIFT above the tank floor (no z-fighting in the renderer).
        np.testing.assert_allclose(placement(f"tile_{tx}_{ty}"),
                                   cell.tile_centre_in_world(tx, ty, use_true_pose)
                                   @ tf.make_transform((0, 0, TILE_LIFT)),
                                   atol=1e-9)
    for tag_id in cell.tank.apriltags.ids:
        np.testing.assert_allclose(placement(f"apriltag_{tag_id}_print"),
                                   cell.marker_pose_in_world(tag_id, use_true_pose), atol=1e-9)
    np.testing.assert_allclose(placement("water")[2, 3], cell.water_surface_z(use_true_pose), atol=1e-9)


def test_cell_urdf_geometry_and_textured_meshes(tmp_path, cell):
    path = write_cell_urdf(cell_description(cell, tmp_path / "textures"), tmp_path / "cell.urdf",
                           mesh_dir=tmp_path / "meshes", name="cgras_cell")
    root = ET.parse(path).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    assert root.get("name") == "cgras_cell"
    tank_parts = [links[n] for n in ("tank_floor", "tank_wall_x_pos", "tank_wall_x_neg", "tank_wall_y_pos",
                                     "tank_wall_y_neg")]
    assert sum(len(link.findall("collision")) for link in tank_parts) == 5
    assert links["water"].find("collision") is None
    sizes = {tuple(float(v) for v in b.get("size").split()) for link in tank_parts for b in link.iter("box")}
    assert (0.54, 0.74, 0.02) in sizes and (0.02, 0.74, 0.25) in sizes and (0.5, 0.02, 0.25) in sizes
    for name, link in links.items():
        for mesh in link.iter("mesh"):
            uri = mesh.get("filename")
            assert uri.startswith("file://") and Path(uri[len("file://"):]).is_file(), f"{name}: {uri}"
    meshes = [name for name in links
              if name.startswith(("tile_", "apriltag_")) and links[name].find("visual/geometry/mesh") is not None]
    assert len(meshes) == 12 + 4


def test_cell_urdf_command_line(tmp_path, capsys):
    out = tmp_path / "cli" / "cell.urdf"
    assert cell_urdf_main(["cgras.cell:cell_description", str(out), "--arg", str(CONFIG), "--true-pose"]) == 0
    assert out.is_file() and str(out) in capsys.readouterr().out
    assert "frames at their true poses" in out.read_text()
