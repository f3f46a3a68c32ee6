"""Task scene model: loading with validation (file, key path, problem), queries, null semantics."""
import textwrap

import pytest

from task_trees.scene.model import SceneConfigError, SceneLookupError, TaskSceneModel

SCENE = """
named_poses:
  home: [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
  stow: [0.0, -2.2, 2.4, -1.8, -1.57, 0.0]
regions:
  work: [0.4, 1.1, -0.4, 0.4]
  tank_volume: [0.5, 1.0, -0.35, 0.35, 0.5, 0.8]
positions:
  hover: [null, null, 1.2]
  above_tank: [0.75, 0.0, 1.0]
rotations:
  alpha: [-3.14, 0, 0]
  delta: [-2.80, 0, null]
poses:
  look_down: [0.7, 0.0, 1.2, 3.14, 0.0, null]
frames:
  tank_tag: {parent: tank, xyz: [0.29, 0.39, 0.25]}
  tank: {parent: world, xyz: [0.75, 0.0, 0.5], rpy: [0, 0, 0.0]}
objects:
  table: {type: box, size: [1.0, 1.0, 0.02], xyz: [0.75, 0, 0.48], frame: world}
  ball: {type: sphere, radius: 0.05, xyz: [0.5, 0.2, 0.9]}
  post: {type: cylinder, radius: 0.03, height: 0.5, xyz: [0.0, 0.5, 0.25]}
z_level_poses:
  hover: 1.2
  submerged: 1.02
tiles:
  - {tile_x: 0, tile_y: 0, origin_position: [0.21, 0.0], ee_rotation: alpha}
  - {tile_x: 1, tile_y: 0, origin_position: [0.21, 0.45], ee_rotation: beta}
"""


def write(tmp_path, text, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return str(path)


@pytest.fixture
def scene(tmp_path):
    return TaskSceneModel.load(write(tmp_path, SCENE))


def test_named_poses_regions_positions_rotations(scene):
    assert scene.named_pose("home") == [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
    assert scene.has_named_pose("stow") and not scene.has_named_pose("dance")
    assert scene.position("hover") == [None, None, 1.2]          # null = current value at use time
    assert scene.rotation("delta") == [-2.8, 0.0, None]
    assert scene.pose("look_down")[5] is None
    # queries return new lists: a caller changing one does not change the scene
    scene.position("hover")[0] = 99.0
    assert scene.position("hover") == [None, None, 1.2]


def test_regions_2d_and_3d(scene):
    assert scene.in_region([0.5, 0.0, 5.0], "work")               # 2-D: z ignored
    assert not scene.in_region([1.2, 0.0], "work")
    assert scene.in_region([0.75, 0.0, 0.6], "tank_volume")
    assert not scene.in_region([0.75, 0.0, 0.9], "tank_volume")
    with pytest.raises(ValueError, match="needs 3 coordinates"):
        scene.in_region([0.75, 0.0], "tank_volume")


def test_query_config_with_defaults_and_list_indices(scene):
    assert scene.query_config("z_level_poses.submerged") == 1.02
    assert scene.query_config("tiles.1.ee_rotation") == "beta"
    assert scene.query_config("tiles.5.ee_rotation", default="alpha") == "alpha"
    assert scene.query_config("camera.exposure", default=None) is None
    with pytest.raises(SceneLookupError, match=r"scene.yaml: no key 'camera' \(looking up 'camera.exposure'\)"):
        scene.query_config("camera.exposure")
    assert sorted(scene.application_keys()) == ["tiles", "z_level_poses"]


def test_unknown_logical_names_list_the_known_ones(scene):
    with pytest.raises(SceneLookupError, match=r"unknown named pose 'hme' \(known: home, stow\)"):
        scene.named_pose("hme")
    with pytest.raises(SceneLookupError, match="unknown region 'tank'"):
        scene.in_region([0, 0], "tank")
    with pytest.raises(SceneLookupError, match="unknown rotation 'epsilon' \\(known: alpha, delta\\)"):
        scene.rotation("epsilon")


def test_frames_come_parents_first_and_objects_are_parsed(scene):
    assert [f.name for f in scene.frames_in_order()] == ["tank", "tank_tag"]
    assert scene.objects["table"].size == (1.0, 1.0, 0.02)
    assert scene.objects["ball"].rpy == (0.0, 0.0, 0.0) and scene.objects["ball"].frame is None
    assert scene.objects["post"].height == 0.5


@pytest.mark.parametrize("text, where, problem", [
    ("regions:\n  work: [1, 2]\n", "regions.work",
     "expected [xmin, xmax, ymin, ymax] or a 3-D box [xmin, xmax, ymin, ymax, zmin, zmax] of numbers, got [1, 2]"),
    ("regions:\n  work: [1.0, 0.5, 0, 1]\n", "regions.work", "xmin 1 is greater than xmax 0.5"),
    ("named_poses:\n  home: [0, null, 1]\n", "named_poses.home[1]", "expected a number, got None"),
    ("positions:\n  hover: [1, 2]\n", "positions.hover", "expected a list of 3 numbers, got [1, 2]"),
    ("rotations:\n  alpha: [a, 0, 0]\n", "rotations.alpha[0]", "expected a number or null, got 'a'"),
    ("positions:\n  hover: [true, 0, 1]\n", "positions.hover[0]", "expected a number or null, got True"),
    ("regions: [1, 2]\n", "regions", "expected a mapping of names, got [1, 2]"),
    ("objects:\n  t: {type: pyramid}\n", "objects.t.type",
     "expected one of box, sphere, cylinder, mesh, got 'pyramid'"),
    ("objects:\n  t: {type: box, size: [1, 1, 1], colour: red}\n", "objects.t.colour", "unknown key (known: "),
    ("objects:\n  t: {type: box, size: [1, 0, 1]}\n", "objects.t.size", "dimensions must be > 0"),
    ("objects:\n  b: {type: sphere}\n", "objects.b.radius", "expected a number > 0, got None"),
    ("objects:\n  m: {type: mesh, file: nowhere.stl}\n", "objects.m.file", "mesh file not found"),
    ("frames:\n  a: {parent: b}\n  b: {parent: a}\n", "frames.", "cycle of parents"),
    ("frames:\n  a: {parent: world, xyz: [0, 0]}\n", "frames.a.xyz", "expected a list of 3 numbers"),
])
def test_validation_errors_name_file_key_path_and_problem(tmp_path, text, where, problem):
    path = write(tmp_path, text, "bad_scene.yaml")
    with pytest.raises(SceneConfigError) as info:
        TaskSceneModel.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {where}")
    assert problem in message


def test_file_level_errors(tmp_path):
    with pytest.raises(SceneConfigError, match="missing.yaml: cannot read task scene file: No such file"):
        TaskSceneModel.load(str(tmp_path / "missing.yaml"))
    with pytest.raises(SceneConfigError, match="malformed YAML"):
        TaskSceneModel.load(write(tmp_path, "regions: [1, 2\n"))
    with pytest.raises(SceneConfigError, match="expected a mapping at the top level, got list"):
        TaskSceneModel.load(write(tmp_path, "- 1\n- 2\n"))
    assert TaskSceneModel.load(write(tmp_path, "")).application_keys() == []


def test_mesh_paths_are_relative_to_the_scene_file(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tank.stl").write_text("solid tank\nendsolid tank\n")
    text = "objects:\n  tank: {type: mesh, file: meshes/tank.stl, scale: [1, 1, 1]}\n"
    scene = TaskSceneModel.load(write(tmp_path, text))
    assert scene.objects["tank"].file == str(tmp_path / "meshes" / "tank.stl")


class TankScene(TaskSceneModel):
    """An application subclass adding a validated logical entity (as CGRAS will)."""

    def validate(self):
        super().validate()
        levels = self.query_config("z_level_poses", default={})
        for name, value in levels.items():
            if not isinstance(value, (int, float)):
                raise self.error(f"z_level_poses.{name}", f"expected a height in metres, got {value!r}")
        self.z_levels = dict(levels)


def test_applications_subclass_the_model(tmp_path):
    scene = TankScene.load(write(tmp_path, SCENE))
    assert scene.z_levels["hover"] == 1.2
    with pytest.raises(SceneConfigError, match=r"z_level_poses.hover: expected a height in metres, got 'high'"):
        TankScene.load(write(tmp_path, "z_level_poses:\n  hover: high\n", "t.yaml"))
