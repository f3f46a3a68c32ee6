"""The commander's workspace bound (arm_commander.planning.workspace_bound) on a real move group
(UR10 robot config, a generic cell with a fixture frame, local planning backend): cell-frame
moves, custom frames and scene objects outside the bound are refused naming the value and the
bound, and nothing changes."""
import pathlib

import numpy as np
import pytest
import yaml

from arm_commander.cell import CellBuilder
from arm_commander.geometry import transforms as tf
from arm_commander.moves.move_group import MoveGroup
from arm_commander.planning.collision import Box
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.robot_config import RobotConfig, RobotConfigError
from arm_commander.planning.workspace_bound import WorkspaceBound, default_bound, reach_of

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = ROOT / "config" / "robots" / "ur10_camera.yaml"
Q = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
FIXTURE = [0.8, 0.0, 0.4, 0.0, 0.0, 0.0]


def _cell():
    return (CellBuilder("world")
            .box("floor", (3, 3, 0.02), pose=[0, 0, -0.01, 0, 0, 0])
            .frame("fixture", FIXTURE)
            .box("table", (0.4, 0.3, 0.02), frame="fixture")
            .build("test cell"))


@pytest.fixture
def group():
    g = MoveGroup.from_robot_config(str(CONFIG), _cell(), backend="local")
    yield g
    g.close()


def _state(g):
    """Everything a refused change must leave as it was."""
    return ({n: g.frame_pose(n, None, Q).round(12).tolist() for n in g.frames.custom_names()},
            {n: np.asarray(g.scene.objects[n].pose).round(12).tolist() for n in g.scene.object_names()})


def test_the_default_bound_comes_from_the_reach():
    config = RobotConfig.load(str(CONFIG))
    robot = config.robot_model()
    centre, reach = reach_of(robot)
    assert np.allclose(centre, robot.frame_pose(np.zeros(6), "shoulder_link")[:3, 3])
    # The reach bounds every end-effector position over random configurations.
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = robot.random_configuration(rng)
        assert np.linalg.norm(robot.frame_pose(q, robot.end_effector_link)[:3, 3] - centre) <= reach + 1e-9
    bound = config.bound(robot)
    assert bound == default_bound(robot) and "reach" in bound.source
    assert np.allclose(np.array(bound.maximum) - centre, 2.0 * reach)


@pytest.mark.parametrize("xyz, axes", [([1e6, 0.0, 0.4], "on x"), ([0.8, -50.0, 0.4], "on y"),
                                       ([0.8, 0.0, -9.0], "on z"), ([1e6, 1e6, 1e6], "on x, y, z")])
def test_cell_frame_moves_outside_the_bound_are_refused_and_change_nothing(group, xyz, axes):
    before = _state(group)
    with pytest.raises(InvalidInputError) as info:
        group.set_cell_frame_pose("fixture", tf.xyzrpy_to_matrix(xyz + [0, 0, 0]), None, Q)
    text = str(info.value)
    assert "cell frame 'fixture'" in text and "outside the commander's workspace bound" in text and axes in text
    assert f"{xyz[0]:.6g}" in text and f"{group.bound.maximum[0]:.6g}" in text
    assert _state(group) == before


def test_a_move_inside_the_bound_is_accepted_and_takes_its_objects_along(group):
    group.set_cell_frame_pose("fixture", tf.xyzrpy_to_matrix([0.9, 0.1, 0.4, 0, 0, 0]), None, Q)
    assert np.allclose(group.frame_pose("fixture", None, Q)[:3, 3], [0.9, 0.1, 0.4])
    assert np.allclose(np.asarray(group.scene.objects["table"].pose)[:3, 3], [0.9, 0.1, 0.4])


def test_a_move_relative_to_another_frame_is_checked_in_the_planning_frame(group):
    before = _state(group)
    # 1e6 m along x of the end-effector: wherever the arm points, outside.
    with pytest.raises(InvalidInputError, match="workspace bound"):
        group.set_cell_frame_pose("fixture", tf.xyzrpy_to_matrix([1e6, 0, 0, 0, 0, 0]), "ee_tip", Q)
    assert _state(group) == before


def test_custom_frames_outside_the_bound_are_refused_and_nothing_changes(group):
    with pytest.raises(InvalidInputError, match=r"custom frame 'far'.*1e\+06"):
        group.add_custom_frame("far", tf.xyzrpy_to_matrix([1e6, 0, 0, 0, 0, 0]), None, Q)
    assert "far" not in group.custom_frame_names()
    group.add_custom_frame("probe", tf.xyzrpy_to_matrix([0.1, 0, 0, 0, 0, 0]), "ee_tip", Q)
    before = _state(group)
    with pytest.raises(InvalidInputError, match="custom frame 'probe'"):
        group.update_custom_frame("probe", tf.xyzrpy_to_matrix([0, 0, 100.0, 0, 0, 0]), None, Q)
    with pytest.raises(InvalidInputError, match="custom frame 'probe'"):     # a link parent, no state yet
        group.update_custom_frame("probe", tf.xyzrpy_to_matrix([0, 0, 100.0, 0, 0, 0]), None, None)
    assert _state(group) == before and group.custom_frame("probe")[0] == "ee_tip"


def test_scene_objects_outside_the_bound_are_refused(group):
    before = _state(group)
    with pytest.raises(InvalidInputError, match=r"object 'crate'.*outside the commander's workspace bound"):
        group.add_object("crate", Box((0.1, 0.1, 0.1)), tf.xyzrpy_to_matrix([0, 1e6, 0, 0, 0, 0]), None, Q)
    assert "crate" not in group.object_names()
    group.add_object("crate", Box((0.1, 0.1, 0.1)), tf.xyzrpy_to_matrix([0.5, 0.5, 0.5, 0, 0, 0]), None, Q)
    before = _state(group)
    for frame in (None, "fixture"):
        with pytest.raises(InvalidInputError, match="object 'crate'"):
            group.move_object("crate", tf.xyzrpy_to_matrix([-1e4, 0, 0, 0, 0, 0]), frame, Q)
    with pytest.raises(InvalidInputError, match="object 'table'"):                 # a cell object too
        group.move_object("table", tf.xyzrpy_to_matrix([0, 0, 1e3, 0, 0, 0]), None, Q)
    assert _state(group) == before


def test_the_robot_config_sets_the_bound(tmp_path):
    doc = yaml.safe_load(CONFIG.read_text())
    doc["urdf"] = str((CONFIG.parent / doc["urdf"]).resolve())
    doc["workspace_bound"] = {"minimum": [-1.0, -1.0, 0.0], "maximum": [1.5, 1.0, 2.0]}
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(doc))
    g = MoveGroup.from_robot_config(str(path), _cell(), backend="local")
    try:
        assert g.bound.minimum == (-1.0, -1.0, 0.0) and g.bound.maximum == (1.5, 1.0, 2.0)
        assert g.info()["workspace_bound"]["source"] == f"workspace_bound of {path}"
        with pytest.raises(InvalidInputError, match=r"1\.6.*\[1\.5, 1, 2\]"):
            g.set_cell_frame_pose("fixture", tf.xyzrpy_to_matrix([1.6, 0, 0.4, 0, 0, 0]), None, Q)
        g.set_cell_frame_pose("fixture", tf.xyzrpy_to_matrix([1.4, 0, 0.4, 0, 0, 0]), None, Q)
    finally:
        g.close()
    doc["workspace_bound"] = {"minimum": [1.0, -1.0, 0.0], "maximum": [0.5, 1.0, 2.0]}
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(RobotConfigError, match="workspace_bound.*not below"):
        RobotConfig.load(str(path))


@pytest.mark.parametrize("lo, hi", [([0, 0], [1, 1, 1]), ([0, 0, float("nan")], [1, 1, 1]), ([0, 0, 2], [1, 1, 1])])
def test_bad_bounds_are_refused(lo, hi):
    with pytest.raises(InvalidInputError):
        WorkspaceBound(lo, hi)
