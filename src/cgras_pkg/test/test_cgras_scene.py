"""The CGRAS task scene: loading config/cgras_scene.yaml, lookups, validation errors."""
from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from arm_commander.geometry import transforms as tf
from cgras.scene import DEFAULT_SCENE_PATH, CGRASSceneModel, SceneConfigError, SceneLookupError


@pytest.fixture(scope="module")
def raw():
    with open(DEFAULT_SCENE_PATH, encoding="utf-8") as f:
        data = yaml.safe_load(f)
    # Tests load variants from dicts: make the cell path absolute.
    import os
    data["cell_config"] = os.path.join(os.path.dirname(DEFAULT_SCENE_PATH), data["cell_config"])
    return data


@pytest.fixture(scope="module")
def scene():
    return CGRASSceneModel.load()


def variant(raw, edit):
    data = copy.deepcopy(raw)
    edit(data)
    return data


def test_loads_the_workspace_scene(scene):
    assert scene.grid_shape == (3, 4) and len(scene.tiles) == 12
    assert scene.lookup_z_level_pose("hover") == pytest.approx(0.35)
    assert scene.lookup_z_level_pose("submerged") == pytest.approx(0.10)
    assert set(scene.rotation_names()) >= {"alpha", "beta", "gamma", "delta"}
    assert scene.has_named_pose("home") and scene.has_named_pose("stow")
    # the tank pose is the cell's nominal pose, not repeated in the scene file
    assert np.allclose(scene.tank_pose(), scene.cell.tank_nominal_pose())
    assert not scene.is_calibrated


def test_z_levels_clear_the_rim_and_stay_under_water(scene):
    tank = scene.cell.tank
    assert scene.lookup_z_level_pose("hover") > tank.wall_height + tank.apriltags.plate_thickness
    assert 0.05 < scene.lookup_z_level_pose("submerged") < tank.water_depth


def test_null_rotation_component_is_the_current_value_at_use(scene):
    assert scene.lookup_rotation("delta")[2] is None
    assert scene.lookup_rotation("delta", current_rpy=[3.1, 0.0, 1.25]) == [pytest.approx(2.7925268), 0.0, 1.25]
    assert scene.lookup_rotation("alpha", current_rpy=[0, 0, 1.25])[2] == 0.0


def test_tile_lookup_and_pose_in_tank(scene):
    spec = scene.tile(1, 2)
    assert spec.index == (1, 2) and spec.ee_rotation == "beta"
    pose = scene.tile_pose_in_tank(1, 2, "submerged")
    assert pose[:3] == [pytest.approx(0.0), pytest.approx(0.0436), pytest.approx(0.10)]
    assert pose[3:] == scene.lookup_rotation("beta")
    # the tilted optical axis from the tile's origin at the submerged level meets the tile centre
    tilted = scene.lookup_rotation("delta", current_rpy=pose[3:])
    axis = tf.rpy_to_matrix(tilted)[:, 2]
    hit = np.array(pose[:3]) + axis * (-pose[2] / axis[2])
    assert np.allclose(hit[:2], scene.tile_centre_in_tank(1, 2)[:2], atol=0.002)


@pytest.mark.parametrize("index", [(3, 0), (0, 4), (-1, 0), (1.0, 2), ("1", 2), (True, 1)])
def test_tile_out_of_range_or_malformed_is_a_clear_error(scene, index):
    with pytest.raises(SceneLookupError, match=r"tile \(.*\): tile_[xy] must be an integer in 0\.\.[23]"):
        scene.tile(*index)


def test_unknown_names_list_the_known_ones(scene):
    with pytest.raises(SceneLookupError, match=r"unknown z-level pose 'deep' \(known: default, hover, submerged\)"):
        scene.lookup_z_level_pose("deep")
    with pytest.raises(SceneLookupError, match=r"unknown rotation 'epsilon' \(known: alpha, beta, delta, gamma\)"):
        scene.lookup_rotation("epsilon")


def test_capture_order_is_serpentine_with_one_rotation_change(scene):
    order = scene.capture_order()
    assert sorted(order) == scene.tile_indices()
    rotations = [scene.tile(*t).ee_rotation for t in order]
    assert sum(a != b for a, b in zip(rotations, rotations[1:], strict=False)) == 1
    # neighbours in the order are neighbours on the grid (serpentine) within a rotation group
    for a, b in zip(order, order[1:], strict=False):
        if scene.tile(*a).ee_rotation == scene.tile(*b).ee_rotation:
            assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1


def test_tank_pose_set_by_calibration_is_used_for_conversions(raw):
    scene = CGRASSceneModel(copy.deepcopy(raw), source="config/cgras_scene.yaml")
    moved = scene.cell.tank_true_pose()
    scene.set_tank_pose(moved, "calibration test")
    assert scene.is_calibrated and np.allclose(scene.tank_pose(), moved)
    T = scene.tank_to_world([0.1, 0.2, 0.3, 0, 0, 0])
    assert np.allclose(scene.world_to_tank(T)[:3, 3], [0.1, 0.2, 0.3])
    scene.reset_tank_pose()
    assert not scene.is_calibrated


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["tiles"][3].update(ee_rotation="epsilon"),
     "config/cgras_scene.yaml: tiles[3].ee_rotation: unknown rotation 'epsilon' (known: alpha, beta, gamma, delta)"),
    (lambda d: d["tiles"][0].update(tile_x=3), "tiles[0].tile_x: expected an integer in 0..2"),
    (lambda d: d["tiles"].pop(), "tiles [(2, 3)] of the cell's 3 x 4 grid are not defined"),
    (lambda d: d["tiles"].append(dict(d["tiles"][0])), "tiles[12]: tile (0, 0) is defined twice"),
    (lambda d: d["tiles"][1].update(origin_position=[0.0, 0.33]), "tiles[1].origin_position: [0.0, 0.33] puts the "
                                                                  "camera housing"),
    (lambda d: d["tiles"][1].update(origin_position=[0.0]), "tiles[1].origin_position: expected a list of 2 numbers"),
    (lambda d: d["tiles"][2].update(colour="red"), "tiles[2].colour: unknown key"),
    (lambda d: d["tiles"][2].pop("ee_rotation"), "tiles[2].ee_rotation: missing"),
    (lambda d: d["tiles"][2].update(ee_rotation="delta"), "tiles[2].ee_rotation: rotation 'delta' has null"),
    (lambda d: d["z_level_poses"].update(hover=0.2), "z_level_poses.hover: 0.2 m does not clear the rim"),
    (lambda d: d["z_level_poses"].update(submerged=0.3), "z_level_poses.submerged: 0.3 m is not under the water"),
    (lambda d: d["z_level_poses"].pop("hover"), "z_level_poses: z-level 'hover' is required"),
    (lambda d: d["ee_rotation_poses"].update(alpha=[3.14, 0]), "ee_rotation_poses.alpha: expected a list of 3"),
    (lambda d: d.update(tilt_rotation="omega"), "tilt_rotation: unknown rotation 'omega'"),
    (lambda d: d.update(cell_config="/nonexistent/cell.yaml"), "cell_config: cannot load the cell description"),
    (lambda d: d["named_poses"].pop("stow"), "named_poses: named pose 'stow' is required"),
    (lambda d: d["tolerances"].update(xy=-1), "tolerances.xy: expected a number > 0"),
])
def test_malformed_scene_is_rejected_naming_file_key_and_value(raw, edit, message):
    with pytest.raises(SceneConfigError) as err:
        CGRASSceneModel(variant(raw, edit), source="config/cgras_scene.yaml")
    assert message in str(err.value)
