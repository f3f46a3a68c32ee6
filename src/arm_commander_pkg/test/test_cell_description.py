"""The generic cell description: YAML format and its errors, the frame tree, the builder, the URDF
writer and the planning-scene objects (a frame moved moves what hangs on it)."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np
import pinocchio as pin
import pytest
import yaml

from arm_commander.cell import (
    Box,
    CellBuilder,
    CellDescription,
    CellDescriptionError,
    CellObject,
    Frame,
    TexturedQuad,
    load_cell_description,
    resolve_cell,
)
from arm_commander.cell.planning_scene import add_cell_to_scene, cell_objects
from arm_commander.cell.urdf_writer import cell_urdf_string
from arm_commander.cell.urdf_writer import main as urdf_main
from arm_commander.geometry import transforms as tf
from arm_commander.planning import collision

FIXTURE = [0.8, 0.0, 0.4, 0.0, 0.0, 0.5]
OFFSET = [0.01, -0.02, 0.0, 0.0, 0.0, 0.05]


@pytest.fixture()
def image(tmp_path) -> Path:
    path = tmp_path / "label.png"
    cv2.imwrite(str(path), np.full((16, 16, 3), 180, np.uint8))
    return path


def neutral_yaml(tmp_path: Path, **changes) -> Path:
    data = {
        "root": "world",
        "frames": [{"name": "fixture", "pose": FIXTURE, "true_offset": OFFSET},
                   {"name": "plate", "parent": "fixture", "pose": [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]}],
        "objects": [
            {"name": "floor", "box": [2.0, 2.0, 0.02], "pose": [0, 0, -0.01, 0, 0, 0]},
            {"name": "table", "frame": "fixture", "box": [0.6, 0.4, 0.02], "rgba": [0.4, 0.4, 0.4, 1.0]},
            {"name": "ball", "frame": "plate", "sphere": {"radius": 0.05}},
            {"name": "post", "cylinder": {"radius": 0.02, "length": 0.3}, "pose": [1, 1, 0.15, 0, 0, 0]},
            {"name": "label", "frame": "plate", "textured_quad": {"size": [0.1, 0.05], "texture": "label.png"},
             "pose": [0, 0, 0.06, 0, 0, 0]},
        ],
    }
    data.update(changes)
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_yaml_loads_frames_objects_and_relative_texture_paths(tmp_path, image):
    cell = load_cell_description(neutral_yaml(tmp_path))
    assert cell.root == "world" and cell.frame_names() == ("fixture", "plate")
    assert cell.source == str(tmp_path / "cell.yaml")
    label = cell.object("label")
    assert isinstance(label.shape, TexturedQuad) and label.shape.texture == str(image.resolve())
    assert not label.collision and label.visual                  # a quad is visual only by default
    assert cell.object("table").rgba == (0.4, 0.4, 0.4, 1.0)
    assert [o.name for o in cell.collision_objects()] == ["floor", "table", "ball", "post"]


def test_frame_tree_nominal_and_true_poses(tmp_path, image):
    cell = load_cell_description(neutral_yaml(tmp_path))
    T_fixture = tf.xyzrpy_to_matrix(FIXTURE)
    np.testing.assert_allclose(cell.frame_pose("fixture"), T_fixture)
    np.testing.assert_allclose(cell.frame_pose("fixture", true_pose=True), T_fixture @ tf.xyzrpy_to_matrix(OFFSET))
    np.testing.assert_allclose(cell.frame_pose("plate"), T_fixture @ tf.make_transform((0, 0, 0.1)))
    np.testing.assert_allclose(cell.object_pose("label"), T_fixture @ tf.make_transform((0, 0, 0.16)))
    np.testing.assert_allclose(cell.frame_pose("world"), np.eye(4))
    assert cell.subtree("fixture") == ("fixture", "plate")
    assert [o.name for o in cell.objects_on("fixture")] == ["table", "ball", "label"]
    assert [o.name for o in cell.objects_on("world")] == [o.name for o in cell.objects]
    moved = cell.with_frame_pose("fixture", np.eye(4))
    np.testing.assert_allclose(moved.object_pose("ball"), tf.make_transform((0, 0, 0.1)))
    with pytest.raises(KeyError, match="no frame 'nope'"):
        cell.frame_pose("nope")


@pytest.mark.parametrize("change, message", [
    ({"frames": [{"name": "a", "parent": "b"}]}, r"frames\[0\]\.parent: unknown frame 'b'"),
    ({"frames": [{"name": "a"}, {"name": "a"}]}, r"frames\[1\]\.name: duplicate frame name 'a'"),
    ({"frames": [{"name": "a", "pose": [1, 2, 3]}]}, r"frames\[0\]: pose: expected 6 numbers"),
    ({"objects": [{"name": "x", "frame": "fixtur", "box": [1, 1, 1]}]}, r"objects\[0\]\.frame: unknown frame 'fixtur'"),
    ({"objects": [{"name": "x", "box": [1, 1, 1], "sphere": {"radius": 1}}]},
     r"objects\[0\]: expected exactly one shape"),
    ({"objects": [{"name": "x"}]}, r"objects\[0\]: expected exactly one shape key .* got none"),
    ({"objects": [{"name": "x", "box": [1, -1, 1]}]}, r"objects\[0\]\.box"),
    ({"objects": [{"name": "x", "mesh": {"path": "nope.stl"}}]}, r"objects\[0\]\.mesh\.path: no such file"),
    ({"objects": [{"name": "x", "box": [1, 1, 1], "rgba": [2, 0, 0, 1]}]}, r"objects\[0\]\.rgba"),
    ({"objects": [{"name": "x", "box": [1, 1, 1]}, {"name": "x", "box": [1, 1, 1]}]},
     r"objects\[1\]\.name: duplicate object name 'x'"),
    ({"objects": [{"name": "x", "textured_quad": {"size": [1, 1], "texture": "label.png"}, "collision": True}]},
     r"objects\[0\]: .*textured quad has no thickness"),
    ({"colour": "red"}, r"\(top level\): unknown key\(s\) colour"),
    ({"sim_plugins": ["not a spec"]}, r"sim_plugins\[0\]: expected 'package.module:attribute'"),
])
def test_yaml_errors_name_the_file_and_key_path(tmp_path, image, change, message):
    path = neutral_yaml(tmp_path, **change)
    with pytest.raises(CellDescriptionError, match=rf"^{path}: {message}"):
        load_cell_description(path)


def test_unreadable_and_malformed_files_are_named(tmp_path):
    with pytest.raises(CellDescriptionError, match=rf"^{tmp_path}/missing.yaml: cannot read cell description"):
        load_cell_description(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("root: [unclosed")
    with pytest.raises(CellDescriptionError, match=rf"^{bad}: malformed YAML"):
        load_cell_description(bad)


def test_python_api_builds_the_same_description(tmp_path, image):
    built = (CellBuilder("world")
             .frame("fixture", FIXTURE, true_offset=OFFSET)
             .frame("plate", [0, 0, 0.1, 0, 0, 0], parent="fixture")
             .box("table", (0.6, 0.4, 0.02), frame="fixture")
             .sphere("ball", 0.05, frame="plate")
             .textured_quad("label", (0.1, 0.05), str(image), frame="plate", pose=[0, 0, 0.06, 0, 0, 0])
             .sim_plugin("some.module:factory").extra("app", {"k": 1})
             .build())
    loaded = load_cell_description(neutral_yaml(tmp_path))
    for name in ("table", "ball", "label"):
        np.testing.assert_allclose(built.object_pose(name, True), loaded.object_pose(name, True))
    assert built.sim_plugins == ("some.module:factory",) and built.extras == {"app": {"k": 1}}
    with pytest.raises(ValueError, match="parent 'nowhere' is not the root or an earlier frame"):
        CellDescription("world", (Frame("a", "nowhere"),))
    with pytest.raises(ValueError, match="unknown frame 'a'"):
        CellDescription("world", (), (CellObject("x", Box((1, 1, 1)), "a"),))
    with pytest.raises(ValueError, match="neither collision nor visual"):
        CellObject("x", Box((1, 1, 1)), "world", collision=False, visual=False)


def test_resolve_cell_from_empty_yaml_and_factory(tmp_path, image):
    path = neutral_yaml(tmp_path)
    assert resolve_cell("") is None and resolve_cell(None) is None
    assert resolve_cell(str(path)).frame_names() == ("fixture", "plate")
    cell = resolve_cell("arm_commander.cell.loader:load_cell_description", str(path))
    assert cell.frame_names() == ("fixture", "plate")
    assert resolve_cell(cell) is cell
    with pytest.raises(CellDescriptionError, match="cannot import 'no_such_module'"):
        resolve_cell("no_such_module:make")
    with pytest.raises(CellDescriptionError, match="returned dict, not a CellDescription"):
        resolve_cell("builtins:dict")


def test_planning_scene_objects_and_frames(tmp_path, image):
    cell = load_cell_description(neutral_yaml(tmp_path))
    objects = {name: (shape, pose) for name, shape, pose in cell_objects(cell)}
    assert set(objects) == {"floor", "table", "ball", "post"}           # the quad is not a collision object
    assert objects["ball"][0] == collision.Sphere(0.05) and objects["post"][0] == collision.Cylinder(0.02, 0.3)
    np.testing.assert_allclose(objects["table"][1], cell.frame_pose("fixture"))   # nominal, no true offset

    class Scene:
        frame = "world"
        added: dict = {}

        def add_object(self, name, shape, pose):
            self.added[name] = pose

    names, frames, members = add_cell_to_scene(Scene(), cell)
    assert names == ("floor", "table", "ball", "post")
    assert list(frames) == ["fixture", "plate"] and frames["plate"][0] == "fixture"
    np.testing.assert_allclose(frames["plate"][1], tf.make_transform((0, 0, 0.1)))
    assert members == {"fixture": ("table", "ball"), "plate": ("ball",)}
    other = Scene()
    other.frame = "base"
    with pytest.raises(ValueError, match="root frame 'world' differs from the planning frame 'base'"):
        add_cell_to_scene(other, cell)


@pytest.mark.parametrize("use_true_pose", [False, True])
def test_urdf_places_every_frame_and_object(tmp_path, image, use_true_pose):
    cell = load_cell_description(neutral_yaml(tmp_path))
    path = tmp_path / "cell.urdf"
    path.write_text(cell_urdf_string(cell, use_true_pose=use_true_pose, mesh_dir=tmp_path / "meshes"))
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for name in ("fixture", "plate"):
        np.testing.assert_allclose(data.oMf[model.getFrameId(name)].homogeneous,
                                   cell.frame_pose(name, use_true_pose), atol=1e-9)
    for obj in cell.objects:
        np.testing.assert_allclose(data.oMf[model.getFrameId(obj.name)].homogeneous,
                                   cell.object_pose(obj.name, use_true_pose), atol=1e-9)
    links = {link.get("name"): link for link in ET.parse(path).getroot().findall("link")}
    assert links["label"].find("collision") is None
    uri = links["label"].find("visual/geometry/mesh").get("filename")
    assert uri.startswith("file://") and Path(uri[len("file://"):]).is_file()
    assert links["ball"].find("collision/geometry/sphere").get("radius") == "0.05"


def test_urdf_command_line(tmp_path, image, capsys):
    out = tmp_path / "out" / "cell.urdf"
    assert urdf_main([str(neutral_yaml(tmp_path)), str(out)]) == 0
    assert str(out) in capsys.readouterr().out and "frames at their nominal poses" in out.read_text()
