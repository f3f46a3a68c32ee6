"""Setup assistant: generated configs for the UR10 and the Panda load, and the loader's errors
name the file, the key path and the problem."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet_data
import pytest
import yaml

from arm_commander.planning.acm import adjacent_link_pairs
from arm_commander.planning.collision import CoalBackend
from arm_commander.planning.setup_assistant import RobotConfig, RobotConfigError, auto_end_effector, chain_joints, main

REPO = Path(__file__).resolve().parents[3]
UR10 = REPO / "urdf" / "ur10_camera.urdf"
PANDA = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
COMMITTED = REPO / "config" / "robots" / "ur10_camera.yaml"


@pytest.fixture(scope="module")
def ur10_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("robots") / "ur10.yaml"
    assert main(["--urdf", str(UR10), "--end-effector-link", "ee_tip", "--samples", "1500",
                 "--output", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def panda_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("robots") / "panda.yaml"
    assert main(["--urdf", str(PANDA), "--samples", "1500", "--accel-limits", "10", "--output", str(out)]) == 0
    return out


def check_loadable(path, joints, ee):
    config = RobotConfig.load(path)
    assert config.joint_names == tuple(joints) and config.end_effector_link == ee
    robot = config.robot_model()
    scene = config.planning_scene(robot)
    for name in ("home", "zero"):
        q = config.named_pose(name)
        assert scene.is_state_valid(q).valid, (name, scene.is_state_valid(q).describe())
    backend = CoalBackend(robot)
    acm = config.acm()
    for pair in adjacent_link_pairs(robot, backend.robot_links):
        assert acm.reason(*pair) == "adjacent"
    assert {r for *_, r in config.allowed_collisions} <= {"adjacent", "always", "never"}
    return config, robot


def test_ur10_config(ur10_file):
    config, robot = check_loadable(ur10_file, ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                               "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"], "ee_tip")
    np.testing.assert_allclose(config.velocity_limits, [2.16, 2.16, 3.15, 3.2, 3.2, 3.2])
    assert config.acm_samples == 1500
    doc = yaml.safe_load(ur10_file.read_text())
    assert not Path(doc["urdf"]).is_absolute() or not str(ur10_file).startswith(str(REPO))
    # The pedestal can be hit by the forearm: never disabled.
    assert not config.acm().is_allowed("forearm_link", "robot_pedestal")


def test_panda_config(panda_file):
    config, robot = check_loadable(panda_file, [f"panda_joint{i}" for i in range(1, 8)], "panda_grasptarget")
    assert config.acceleration_limits == (10.0,) * 7
    assert "panda_finger_joint1" not in config.joint_names  # fingers are not on the arm's chain
    assert config.acm().reason("panda_leftfinger", "panda_rightfinger") in ("always", "adjacent", "never")


def test_default_scaling_is_written_and_read(ur10_file, panda_file, tmp_path):
    # MoveIt's conservative 0.1 is written into generated configs and read back; a config
    # without the keys gets 0.1 too; the committed UR10 config says 0.1.
    for path in (ur10_file, panda_file, COMMITTED):
        assert yaml.safe_load(Path(path).read_text())["default_velocity_scaling"] == 0.1
        config = RobotConfig.load(path)
        assert (config.default_velocity_scaling, config.default_acceleration_scaling) == (0.1, 0.1)
    doc = yaml.safe_load(COMMITTED.read_text())
    doc.update(urdf=str(UR10), default_velocity_scaling=0.5)
    del doc["default_acceleration_scaling"]
    (tmp_path / "fast.yaml").write_text(yaml.safe_dump(doc))
    config = RobotConfig.load(tmp_path / "fast.yaml")
    assert (config.default_velocity_scaling, config.default_acceleration_scaling) == (0.5, 0.1)


def test_committed_ur10_config_is_current():
    config = RobotConfig.load(COMMITTED)
    assert Path(config.urdf_path) == UR10.resolve()
    assert not Path(yaml.safe_load(COMMITTED.read_text())["urdf"]).is_absolute()
    check_loadable(COMMITTED, config.joint_names, "ee_tip")


def test_auto_end_effector_and_chain():
    assert auto_end_effector(str(PANDA)) == "panda_grasptarget"
    assert chain_joints(str(PANDA), "panda_hand") == [f"panda_joint{i}" for i in range(1, 8)]
    # The UR10 wrist carries several frames (tool0, ee_tip, camera, range finder): no unique tip.
    assert auto_end_effector(str(UR10)) == "wrist_3_link"


def _broken(tmp_path, source, edit):
    doc = yaml.safe_load(Path(source).read_text())
    doc["urdf"] = str(UR10)
    edit(doc)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize("edit, key, problem", [
    (lambda d: d.pop("planning_joints"), "planning_joints", "missing"),
    (lambda d: d["planning_joints"].__setitem__(2, "elbow"), "planning_joints[2]", "unknown joint 'elbow'"),
    (lambda d: d["planning_joints"].__setitem__(2, "wrist_3_link_to_tool0"), "planning_joints[2]", "not movable"),
    (lambda d: d.__setitem__("end_effector_link", "gripper"), "end_effector_link", "unknown link 'gripper'"),
    (lambda d: d["joint_limits"]["elbow_joint"].__setitem__("max_velocity", -1.0),
     "joint_limits.elbow_joint.max_velocity", "must be > 0"),
    (lambda d: d["joint_limits"]["elbow_joint"].__setitem__("lower", 4.0), "joint_limits.elbow_joint", "exceeds upper"),
    (lambda d: d["joint_limits"].pop("wrist_2_joint"), "joint_limits.wrist_2_joint", "missing"),
    (lambda d: d["allowed_collisions"]["disabled"][0].__setitem__("reason", "hunch"),
     "allowed_collisions.disabled[0].reason", "unknown reason 'hunch'"),
    (lambda d: d["allowed_collisions"]["disabled"][1].__setitem__("link2", "ghost_link"),
     "allowed_collisions.disabled[1].link2", "unknown link 'ghost_link'"),
    (lambda d: d["named_poses"]["home"].__setitem__("elbow_joint", 7.0), "named_poses.home.elbow_joint",
     "outside the joint limits"),
    (lambda d: d["named_poses"]["home"].pop("wrist_1_joint"), "named_poses.home",
     "no value for joints ['wrist_1_joint']"),
    (lambda d: d.__setitem__("urdf", "nowhere.urdf"), "urdf", "does not exist"),
    (lambda d: d.__setitem__("config_version", 99), "config_version", "unsupported version 99"),
    (lambda d: d.__setitem__("base_frame", "base_link"), "base_frame", "not the root link"),
    (lambda d: d.__setitem__("default_velocity_scaling", 1.5), "default_velocity_scaling", "must be <= 1"),
    (lambda d: d.__setitem__("default_acceleration_scaling", 0.0), "default_acceleration_scaling", "must be > 0"),
])
def test_loader_errors_name_file_key_and_problem(tmp_path, edit, key, problem):
    path = _broken(tmp_path, COMMITTED, edit)
    with pytest.raises(RobotConfigError) as info:
        RobotConfig.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {key}: "), message
    assert problem in message


def test_unreadable_files(tmp_path):
    with pytest.raises(RobotConfigError, match="cannot read"):
        RobotConfig.load(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(RobotConfigError, match="malformed YAML"):
        RobotConfig.load(bad)


def test_cli_reports_bad_arguments(tmp_path, capsys):
    assert main(["--urdf", str(tmp_path / "none.urdf"), "--output", str(tmp_path / "x.yaml")]) == 2
    assert "none.urdf" in capsys.readouterr().err
    assert main(["--urdf", str(UR10), "--end-effector-link", "gripper", "--output", str(tmp_path / "x.yaml")]) == 2
    assert "gripper" in capsys.readouterr().err
    assert not (tmp_path / "x.yaml").exists()
