"""The commander's frame tree (links, scene objects, attached objects, custom frames) and named poses."""
import pathlib

import numpy as np
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.moves.frames import FrameTree
from arm_commander.moves.named_poses import NamedPoses
from arm_commander.planning.collision import Box
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.setup_assistant import RobotConfig

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = ROOT / "config" / "robots" / "ur10_camera.yaml"
Q = np.array([0.1, -1.4, 1.3, -1.5, -1.6, 0.2])


@pytest.fixture(scope="module")
def config():
    return RobotConfig.load(str(CONFIG))


@pytest.fixture(scope="module")
def robot(config):
    return config.robot_model()


@pytest.fixture
def tree(config, robot):
    scene = config.planning_scene(robot)
    scene.add_object("crate", Box((0.2, 0.2, 0.2)), tf.xyzrpy_to_matrix([0.6, -0.4, 0.9, 0, 0, 0.7]))
    return FrameTree(robot, scene)


def test_planning_frame_links_and_objects(tree, robot):
    assert tree.planning_frame == "world"
    assert np.allclose(tree.pose("world", Q), np.eye(4))
    assert np.allclose(tree.pose("ee_tip", Q), robot.frame_pose(Q, "ee_tip"))
    assert np.allclose(tree.pose("crate", Q), tf.xyzrpy_to_matrix([0.6, -0.4, 0.9, 0, 0, 0.7]))
    assert tree.kind("crate") == "object" and tree.kind("tool0") == "robot" and tree.kind("nope") is None
    assert {"world", "ee_tip", "crate"} <= set(tree.names())


def test_relative_and_to_planning_are_inverse(tree):
    T = tree.relative("ee_tip", "crate", Q)
    assert np.allclose(tree.to_planning(T, "crate", Q), tree.pose("ee_tip", Q))
    assert np.allclose(tree.relative("ee_tip", None, Q), tree.pose("ee_tip", Q))


def test_attached_objects_move_with_the_arm(tree, robot):
    tree.scene.attach_object("crate", Q, "ee_tip")
    assert tree.kind("crate") == "attached"
    q2 = Q + np.array([0.3, 0, 0, 0, 0, 0])
    rel1 = np.linalg.inv(robot.frame_pose(Q, "ee_tip")) @ tree.pose("crate", Q)
    rel2 = np.linalg.inv(robot.frame_pose(q2, "ee_tip")) @ tree.pose("crate", q2)
    assert np.allclose(rel1, rel2)
    assert not np.allclose(tree.pose("crate", Q), tree.pose("crate", q2))


def test_custom_frames_chain_and_follow_their_parent(tree):
    A = tf.xyzrpy_to_matrix([0.1, 0, 0, 0, 0, 0.5])
    B = tf.xyzrpy_to_matrix([0, 0.2, 0, 0.3, 0, 0])
    tree.add_custom("a", A, "crate")
    tree.add_custom("b", B, "a")
    assert np.allclose(tree.pose("b", Q), tree.pose("crate", Q) @ A @ B)
    tree.scene.move_object("crate", np.eye(4))
    assert np.allclose(tree.pose("b", Q), A @ B)
    tree.update_custom("a", parent="ee_tip")
    assert np.allclose(tree.pose("b", Q), tree.pose("ee_tip", Q) @ A @ B)
    assert tree.custom("b")[0] == "a" and tree.parents() == {"a": "ee_tip", "b": "a"}


def test_custom_frame_names_and_cycles_are_checked(tree):
    tree.add_custom("a", np.eye(4))
    tree.add_custom("b", np.eye(4), "a")
    for name in ("ee_tip", "crate", "a", "world", ""):
        with pytest.raises(InvalidInputError):
            tree.add_custom(name, np.eye(4))
    with pytest.raises(InvalidInputError, match="cycle"):
        tree.update_custom("a", parent="b")
    with pytest.raises(InvalidInputError, match="cycle"):
        tree.update_custom("a", parent="a")
    with pytest.raises(UnknownNameError, match="nowhere"):
        tree.add_custom("c", np.eye(4), "nowhere")
    with pytest.raises(InvalidInputError, match="pose"):
        tree.add_custom("c", np.zeros((4, 4)))
    assert tree.custom_names() == ["a", "b"]


def test_a_removed_parent_is_named_when_resolving(tree):
    tree.add_custom("on_crate", np.eye(4), "crate")
    tree.scene.remove_object("crate")
    with pytest.raises(UnknownNameError, match="crate"):
        tree.pose("on_crate", Q)
    with pytest.raises(UnknownNameError, match="no_such_frame"):
        tree.pose("no_such_frame", Q)


# ------------------------------------------------------------------ named poses
@pytest.fixture
def poses(robot, config):
    return NamedPoses(robot.joint_names, robot.lower, robot.upper, dict(config.named_poses), str(CONFIG))


def test_named_poses_from_the_robot_config(poses, config):
    assert set(poses.names()) == set(config.named_poses)
    assert np.allclose(poses.values("home"), config.named_poses["home"])
    assert list(poses.get("home")) == list(poses.joint_names)


def test_add_replace_remove(poses):
    poses.add("p", [0.1] * 6)
    poses.add("p", dict(zip(poses.joint_names, [0.2] * 6, strict=False)))
    assert np.allclose(poses.values("p"), 0.2)
    poses.remove("p")
    with pytest.raises(UnknownNameError, match="'p'"):
        poses.values("p")
    with pytest.raises(UnknownNameError, match="'p'"):
        poses.remove("p")


@pytest.mark.parametrize("values, needle", [
    ([0.0] * 5, "expected 6"),
    ([0.0, 0.0, 4.0, 0.0, 0.0, 0.0], "elbow_joint = 4.0 is outside"),
    ([0.0, float("nan"), 0.0, 0.0, 0.0, 0.0], "shoulder_lift_joint = nan"),
    ({"elbow_joint": 0.0}, "no value for joints"),
    ({"knee": 0.0}, "knee"),
    ("home", "'home'"),
])
def test_bad_named_poses_are_refused(poses, values, needle):
    with pytest.raises(InvalidInputError) as info:
        poses.add("bad", values)
    assert needle in str(info.value)
    assert "bad" not in poses.names()


def test_save_and_load_round_trip_all_or_nothing(poses, tmp_path):
    poses.add("p", [0.3] * 6)
    path = tmp_path / "poses.yaml"
    poses.save(str(path))
    other = NamedPoses(poses.joint_names, poses.lower, poses.upper)
    assert set(other.load(str(path))) == set(poses.names())
    assert np.allclose(other.values("p"), 0.3)
    # The robot config file itself is a valid source.
    assert "home" in other.load(str(CONFIG))
    bad = tmp_path / "bad.yaml"
    bad.write_text("named_poses:\n  ok: [0, 0, 0, 0, 0, 0]\n  broken: [0, 0, 9, 0, 0, 0]\n")
    with pytest.raises(InvalidInputError, match="broken"):
        other.load(str(bad))
    assert "ok" not in other.names()
    (tmp_path / "garbage.yaml").write_text("named_poses: [1, 2\n")
    with pytest.raises(InvalidInputError, match="YAML"):
        other.load(str(tmp_path / "garbage.yaml"))
    with pytest.raises(InvalidInputError, match="cannot read"):
        other.load(str(tmp_path / "missing.yaml"))
    other.load(str(path), replace=True)
    assert set(other.names()) == set(poses.names())


# ------------------------------------------------------------------ kernel checks in frames and named poses
def test_custom_frame_poses_go_through_the_kernel_check(tree):
    nearly = tf.xyzrpy_to_matrix([0.1, 0.2, 0.3, 0.0, 0.0, 0.4])
    nearly[:3, :3] *= 1.0 + 1e-8                 # within the rotation tolerance: made exact
    tree.add_custom("probe", nearly, "crate")
    _, stored = tree.custom("probe")
    assert np.allclose(stored[:3, :3].T @ stored[:3, :3], np.eye(3), atol=1e-12)
    for bad, needle in [(np.eye(3), "4x4"), (np.diag([1.0, 1.0, -1.0, 1.0]), "proper rotation")]:
        with pytest.raises(InvalidInputError, match=needle):
            tree.update_custom("probe", bad)
    with pytest.raises(InvalidInputError, match="non-empty string"):
        tree.add_custom("   ", np.eye(4))


def test_named_poses_refuse_a_directory_and_bools(poses, tmp_path):
    with pytest.raises(InvalidInputError, match="not a regular file"):
        poses.load(str(tmp_path))
    with pytest.raises(InvalidInputError, match="shoulder_pan_joint = True is not a number"):
        poses.add("flag", [True, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert "flag" not in poses.names()
