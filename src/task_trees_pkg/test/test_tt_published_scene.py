"""Task scene files in the published task_trees format (our own files, written here), the
published query API, the published region order, loud errors; pose tools; scene markers."""
from __future__ import annotations

import math
import textwrap

import pytest

from task_trees.behaviours import binding
from task_trees.scene.model import SceneConfigError, SceneLookupError, TaskSceneModel
from task_trees.scene.published_format import LinkConfig, Scene, TaskScene
from task_trees.tools import pose_tools
from task_trees.views import scene_markers

SCENE_TEXT = """\
---
scenes:
  root:
    named_poses:
      stow: [0.1, -1.2, 1.1, -1.5, -1.6, 0.0]
      ready: [0.0, -1.5, 1.5, -1.5, -1.5, 0.0]
    regions:
      bench: [-0.8, -0.4, 0.9, 0.6]              # min_x, min_y, max_x, max_y
      cell3d: [-1.0, -0.9, 0.0, 1.1, 0.7, 1.5]   # min_x, min_y, min_z, max_x, max_y, max_z
    positions:
      low_z: [null, null, 1.10]
      left: [0.6, 0.3, null]
    rotations:
      down: [3.14159, 0.0, 0.0]
    tool_offset: [0, 0, 0.05]
  shelf:
    link:
      type: box
      dimensions: [0.3, 0.5, 0.02]
      xyz: [0.7, 0.0, 0.9]
      rpy: [0, 0, 1.5708]
      parent_frame: root
    rotation: rotations.down
    positions:
      over: [null, null, 0.25]
    slots:
      - label: first
        xy: [0.1, 0.2]
      - label: second
        xy: [0.3, 0.4]
  marker_frame:
    link:
      type: frame
      xyz: [0.5, -0.5, 0.0]
      rpy: [0, 0, 0]
      frame: shelf
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "task_scene.yaml"
    path.write_text(SCENE_TEXT)
    return path


def write(tmp_path, text: str):
    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent(text))
    return str(path)


def test_a_published_file_loads_with_its_named_poses_regions_and_links(scene_file):
    scene = Scene(str(scene_file))
    assert Scene is TaskScene and isinstance(scene, TaskSceneModel)
    assert scene.has_named_pose("named_poses.stow") and scene.named_pose("stow")[0] == pytest.approx(0.1)
    assert scene.get_named_poses_of_root_as_dict()["named_poses.ready"][1] == pytest.approx(-1.5)
    assert sorted(scene.objects) == ["shelf"] and sorted(scene.frames) == ["marker_frame"]
    assert scene.objects["shelf"].size == (0.3, 0.5, 0.02) and scene.objects["shelf"].frame is None  # root = world
    assert scene.frames["marker_frame"].parent == "shelf"
    assert [f.name for f in scene.frames_in_order()] == ["marker_frame"]


def test_regions_are_read_in_the_published_order(scene_file):
    scene = Scene(str(scene_file))
    bench = scene.region("regions.bench")
    # [min_x, min_y, max_x, max_y]: our own order [xmin, xmax, ymin, ymax] would have read x in [-0.8, -0.4]
    assert (bench.xmin, bench.xmax, bench.ymin, bench.ymax) == (-0.8, 0.9, -0.4, 0.6)
    assert scene.in_region([0.5, 0.5], "bench") and not scene.in_region([0.5, 0.7], "bench")
    cell = scene.region("cell3d")
    assert (cell.xmin, cell.ymin, cell.zmin, cell.xmax, cell.ymax, cell.zmax) == (-1.0, -0.9, 0.0, 1.1, 0.7, 1.5)
    assert pose_tools.in_region([0.5, 0.5], scene.query_config("regions.bench"))
    assert not pose_tools.in_region([0.5, 0.5, 1.6], scene.query_config("regions.cell3d"))


def test_the_published_query_api(scene_file):
    scene = Scene(str(scene_file))
    assert scene.query_config("positions.low_z") == [None, None, 1.10]
    assert scene.query_config("root.positions.left") == [0.6, 0.3, None]
    assert scene.query_config("shelf.slots.1.label") == "second"
    assert scene.query_config("shelf.rotation") == "rotations.down"        # a reference, as stored
    # ... followed when a target is resolved (the move library's compositional targets)
    assert binding.compose("shelf.rotation", scene.query_config, 3, "t") == [3.14159, 0.0, 0.0]
    assert binding.compose(["shelf.positions.over", "positions.left"], scene.query_config, 3, "t") == [0.6, 0.3, 0.25]
    assert scene.position("shelf.positions.over") == [None, None, 0.25]
    assert scene.exists_config("tool_offset") and not scene.exists_config("nothing.here")
    assert scene.key_list_under_config_key("named_poses") == ["stow", "ready"]
    assert scene.key_list_under_config_key("tool_offset") == []
    assert scene.len_of_key_list_under_config_key("shelf.slots") == 2
    assert scene.list_scene_names() == ["root", "shelf", "marker_frame"]
    assert scene.query_position_as_xyz("positions.left") == [0.6, 0.3, None]
    assert scene.query_config("missing.key", None) is None
    with pytest.raises(SceneLookupError, match="missing"):
        scene.query_config("missing")
    link = scene.get_link_of_scene("shelf")
    assert isinstance(link, LinkConfig) and link.type == "box" and link.xyz + link.rpy == [0.7, 0.0, 0.9, 0, 0, 1.5708]
    assert scene.get_link_of_scene("marker_frame") is None and scene.get_link_of_frame("marker_frame").type == "frame"
    assert scene.list_frame_names() == ["marker_frame"] and scene.list_object_names() == ["shelf"]


def test_returned_values_are_copies(scene_file):
    scene = Scene(str(scene_file))
    scene.query_config("positions.left")[0] = 99.0
    scene.get_link_of_scene("shelf").xyz[0] = 99.0
    scene.get_scene_config_as_dict("shelf")["positions"]["over"][2] = 99.0
    assert scene.query_config("positions.left")[0] == 0.6
    assert scene.get_link_of_scene("shelf").xyz[0] == 0.7 and scene.position("shelf.positions.over")[2] == 0.25


def test_our_model_never_loads_a_published_file_as_an_empty_scene(scene_file):
    loaded = TaskSceneModel.load(str(scene_file))
    assert isinstance(loaded, TaskScene) and loaded.has_named_pose("named_poses.stow")
    with pytest.raises(SceneConfigError, match=r"scenes: .*published task_trees format"):
        TaskSceneModel({"scenes": {"root": {}}})


@pytest.mark.parametrize("text, key, problem", [
    ("scenes:\n  shelf: {}\n", "scenes", "'root' scene is missing"),
    ("named_poses: {a: [1]}\nscenes:\n  root: {}\n", "named_poses", "unknown top-level key"),
    ("scenes:\n  root:\n    regions:\n      r: [1.0, 0.0, 0.0, 1.0]\n", "scenes.root.regions.r",
     "min_x 1 is greater than max_x 0"),
    ("scenes:\n  root:\n    regions:\n      r: [1, 2, 3]\n", "scenes.root.regions.r", "the published order"),
    ("scenes:\n  root: {}\n  t:\n    link: {type: cone, xyz: [0, 0, 0], rpy: [0, 0, 0]}\n", "scenes.t.link.type",
     "expected one of box, sphere, object, frame"),
    ("scenes:\n  root: {}\n  t:\n    link: {type: box, xyz: [0, 0, 0], rpy: [0, 0, 0]}\n",
     "scenes.t.link.dimensions", "missing"),
    ("scenes:\n  root: {}\n  t:\n    link: {type: box, dimensions: [1, 1, 1], xyz: [0, 0, 0]}\n",
     "scenes.t.link.rpy", "missing"),
    ("scenes:\n  root: {}\n  t:\n    link: {type: frame, xyz: [0, 0, 0], rpy: [0, 0, 0], colour: red}\n",
     "scenes.t.link.colour", "unknown key"),
    ("scenes:\n  root:\n    positions:\n      p: [1, 2]\n", "scenes.root.positions.p", "3 numbers"),
    ("scenes:\n  root:\n    rotations:\n      r: rotations.nowhere\n", "scenes.root.rotations.r",
     "refers to 'rotations.nowhere'"),
    ("scenes:\n  root:\n    named_poses:\n      stow: [0.0, fast]\n", "scenes.root.named_poses.stow[1]", "number"),
    ("scenes:\n  root: {}\n  m:\n    link: {type: object, model_file: nothere.stl, dimensions: 1,"
     " xyz: [0, 0, 0], rpy: [0, 0, 0]}\n", "scenes.m.link.model_file", "mesh file not found"),
])
def test_unreadable_parts_are_errors_naming_the_key(tmp_path, text, key, problem):
    path = write(tmp_path, text)
    with pytest.raises(SceneConfigError) as info:
        TaskSceneModel.load(path)
    assert f"{path}: {key}" in str(info.value) and problem in str(info.value)


def test_pose_tools_with_the_published_names():
    xyzq = pose_tools.list_to_xyzq([1.0, 2.0, 3.0, math.pi, 0.0, 0.0])
    assert xyzq[:3] == [1.0, 2.0, 3.0] and abs(abs(xyzq[3]) - 1.0) < 1e-9
    back = pose_tools.list_to_xyzrpy(xyzq)
    assert pose_tools.same_pose_with_tolerence(back, [1.0, 2.0, 3.0, -math.pi, 0.0, 0.0], 1e-6)
    pose = pose_tools.list_to_pose([0.1, 0.2, 0.3, 0.0, 0.0, 0.5])
    assert pose_tools.pose_to_xyzrpy(pose) == pytest.approx([0.1, 0.2, 0.3, 0.0, 0.0, 0.5])
    stamped = pose_tools.list_to_pose_stamped([0.1, 0.2, 0.3, 0.0, 0.0, 0.5], "world")
    assert stamped.header.frame_id == "world" and pose_tools.pose_to_xyzq(stamped) == pose_tools.pose_to_xyzq(pose)
    assert not pose_tools.same_xyz_with_tolerance([0, 0, 0], [0, 0, 0.02], 0.01)
    assert pose_tools.same_joint_values_with_tolerence([0.0, 1.0], [0.05, 1.05], 0.1)
    assert pose_tools.overlap_regions([0, 0, 1, 1], [0.5, 0.5, 2, 2]) and not pose_tools.overlap_regions(
        [0, 0, 1, 1], [1, 0, 2, 1])
    with pytest.raises(ValueError, match="6 .*or 7"):
        pose_tools.list_to_xyzq([1, 2, 3])


def test_scene_markers_of_regions_positions_rotations_and_links(scene_file):
    scene = Scene(str(scene_file))
    regions = scene_markers.region_markers("regions", scene.query_config("regions"), "world")
    bench = next(m for m in regions if m.ns == "regions.bench")
    assert bench.type == "cube" and bench.xyzrpy[:2] == pytest.approx([0.05, 0.1])
    assert bench.scale[:2] == pytest.approx([1.7, 1.0])
    positions = {m.ns: m for m in scene_markers.position_markers("positions", scene.query_config("positions"), "w")}
    assert positions["positions.low_z"].type == "cube" and positions["positions.low_z"].xyzrpy[2] == 1.10
    assert positions["positions.left"].type == "line" and positions["positions.left"].points[0][:2] == [0.6, 0.3]
    (arrow,) = scene_markers.rotation_markers("rotations.down", scene.query_config("rotations.down"), "w")
    assert arrow.type == "arrow" and arrow.xyzrpy[3] == pytest.approx(3.14159)
    (shelf,) = scene_markers.link_markers(scene, "shelf")
    assert shelf.type == "cube" and shelf.scale == [0.3, 0.5, 0.02] and shelf.frame == "world"
    assert scene_markers.link_markers(scene, "marker_frame") == []
    with pytest.raises(ValueError, match="rgba"):
        scene_markers.region_markers("regions", scene.query_config("regions"), "w", rgba=[2, 0, 0, 1])
