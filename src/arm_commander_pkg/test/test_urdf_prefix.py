"""Prefixed robots (arm_commander.planning.urdf_prefix, .robot_prefix): names and references
renamed, the base pose on the joint from ``world`` (FK of the prefixed model = base pose * FK of
the original, every link), meshes found from elsewhere, the prefixed robot config (loads, same
named poses and limits, ACM pairs prefixed), the committed multi-arm files up to date, and the
``prefixed_urdf`` node script."""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from arm_commander.geometry.transforms import xyzrpy_to_matrix
from arm_commander.planning.errors import InvalidInputError, ModelError
from arm_commander.planning.robot_config import RobotConfig
from arm_commander.planning.robot_model import RobotModel
from arm_commander.planning.robot_prefix import main as robot_prefix_main
from arm_commander.planning.robot_prefix import prefixed_robot_files, write_prefixed_robot
from arm_commander.planning.urdf_prefix import prefix_urdf
from arm_commander.planning.urdf_tree import parse_urdf_tree

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]
URDF = REPO / "urdf"
ROBOTS = REPO / "config" / "robots"
ARM2_POSE = [1.5, 0.0, 0.0, 0.0, 0.0, np.pi]

#: The committed multi-arm robots: (folder, name, source robot, base pose) as the cells place
#: them: two camera arms across the tank (urdf/multi), a camera arm and a suction arm (urdf/mixed).
MULTI = {"multi/arm1": ("ur10_camera", [0.0] * 6), "multi/arm2": ("ur10_camera", ARM2_POSE),
         "mixed/arm1": ("ur10_camera", [0.0, 2.4, 0.0, 0.0, 0.0, 0.0]), "mixed/arm2": ("ur10_suction", [0.0] * 6)}

SYNTHETIC = """<?xml version="1.0"?>
<robot name="two_finger">
  <link name="world"/>
  <joint name="fix" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 0 0" rpy="0 0 0.5"/></joint>
  <link name="base"><visual><geometry><mesh filename="meshes/base.stl"/></geometry></visual></link>
  <joint name="finger_left" type="prismatic"><parent link="base"/><child link="left"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
  <link name="left"><visual><geometry><mesh filename="package://some_pkg/left.stl"/></geometry></visual></link>
  <joint name="finger_right" type="prismatic"><parent link="base"/><child link="right"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
    <mimic joint="finger_left" multiplier="1"/></joint>
  <link name="right"/>
  <transmission name="left_trans"><type>transmission_interface/SimpleTransmission</type>
    <joint name="finger_left"><hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_motor"><mechanicalReduction>1</mechanicalReduction></actuator></transmission>
  <gazebo reference="left"><mu1>1.0</mu1></gazebo>
  <gazebo reference="finger_left"><implicitSpringDamper>1</implicitSpringDamper></gazebo>
</robot>
"""


def _write(tmp_path, name, text) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _fk_matches(original: RobotModel, prefixed: RobotModel, prefix: str, base_pose, seed=0) -> float:
    """Largest deviation of prefixed FK from base_pose * original FK over every link but the
    shared root, at random configurations."""
    base = xyzrpy_to_matrix(base_pose)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(5):
        q = rng.uniform(np.maximum(original.lower, -3.0), np.minimum(original.upper, 3.0))
        mine, theirs = original.link_poses(q), prefixed.link_poses(q)
        assert set(theirs) == {n if n == "world" else prefix + n for n in mine}
        assert np.allclose(theirs["world"], np.eye(4))   # the shared root does not move
        for link, T in mine.items():
            if link == "world":
                continue
            worst = max(worst, float(np.abs(base @ T - theirs[link if link == "world" else prefix + link]).max()))
    return worst


def test_synthetic_urdf_every_name_and_reference_is_prefixed():
    out = prefix_urdf(SYNTHETIC, "r2_", [1.0, 2.0, 0.0, 0.0, 0.0, 0.0], urdf_dir="/opt/robot")
    tree = parse_urdf_tree(out)
    assert tree.root == "world"
    assert set(tree.links) == {"world", "r2_base", "r2_left", "r2_right"}
    assert set(tree.joints) == {"r2_fix", "r2_finger_left", "r2_finger_right"}
    assert tree.parent_link(tree.joints["r2_finger_right"]) == "r2_base"
    assert tree.joints["r2_finger_right"].find("mimic").get("joint") == "r2_finger_left"
    assert 'reference="r2_left"' in out and 'reference="r2_finger_left"' in out
    assert '<joint name="r2_finger_left"><hardwareInterface>' in out
    assert 'name="r2_left_motor"' in out and 'transmission name="r2_left_trans"' in out
    # The base pose is left-multiplied onto the joint from world: (1, 2, 0) then the old origin.
    origin = tree.joints["r2_fix"].find("origin")
    assert [float(v) for v in origin.get("xyz").split()] == pytest.approx([1.1, 2.0, 0.0])
    assert [float(v) for v in origin.get("rpy").split()] == pytest.approx([0.0, 0.0, 0.5])
    # Relative meshes absolute against urdf_dir; URLs untouched.
    assert 'filename="/opt/robot/meshes/base.stl"' in out and 'filename="package://some_pkg/left.stl"' in out


def test_ur10_prefixed_model_is_the_original_moved_by_the_base_pose(tmp_path):
    text = (URDF / "ur10_camera.urdf").read_text()
    path = _write(tmp_path, "arm2.urdf", prefix_urdf(text, "arm2_", ARM2_POSE))
    config = RobotConfig.load(ROBOTS / "ur10_camera.yaml")
    original = config.robot_model()
    prefixed = RobotModel.from_urdf(path, ["arm2_" + j for j in config.joint_names], "arm2_ee_tip")
    assert prefixed.base_frame == "world"
    assert _fk_matches(original, prefixed, "arm2_", ARM2_POSE) < 1e-9


def test_panda_prefixed_with_meshes_written_elsewhere(tmp_path):
    text = (URDF / "panda_suction.urdf").read_text()
    pose = [0.3, -1.2, 0.05, 0.0, 0.0, 1.0]
    out = prefix_urdf(text, "p2_", pose, urdf_dir=str(URDF))
    meshes = [line.split('filename="')[1].split('"')[0] for line in out.splitlines() if "filename=" in line]
    assert meshes and all(os.path.isabs(m) and os.path.isfile(m) for m in meshes)
    path = _write(tmp_path, "p2.urdf", out)   # another directory: the meshes must still be found
    config = RobotConfig.load(ROBOTS / "panda_suction.yaml")
    prefixed = RobotModel.from_urdf(path, ["p2_" + j for j in config.joint_names], "p2_" + config.end_effector_link)
    assert _fk_matches(config.robot_model(), prefixed, "p2_", pose) < 1e-9


@pytest.mark.parametrize("prefix", ["2arm_", "arm/2", "arm 2", None, 3])
def test_bad_prefix_is_named(prefix):
    with pytest.raises(InvalidInputError, match="prefix") as info:
        prefix_urdf(SYNTHETIC, prefix)
    assert repr(prefix) in str(info.value)


def test_bad_urdf_and_base_pose_are_named():
    no_world = SYNTHETIC.replace('<link name="world"/>', "").replace(
        '<joint name="fix" type="fixed"><parent link="world"/><child link="base"/>\n    '
        '<origin xyz="0.1 0 0" rpy="0 0 0.5"/></joint>', "")
    with pytest.raises(ModelError, match="'world'"):
        prefix_urdf(no_world, "a_", [0, 0, 0, 0, 0, 0])
    with pytest.raises(ModelError, match="root link 'base' is not kept"):
        prefix_urdf(no_world, "a_", [0, 0, 0, 0, 0, 0], keep=())
    assert "a_base" in prefix_urdf(no_world, "a_", keep=())   # no base pose: nothing to place
    with pytest.raises(ModelError, match="not valid XML"):
        prefix_urdf("<robot", "a_")
    with pytest.raises(InvalidInputError, match="base_pose"):
        prefix_urdf(SYNTHETIC, "a_", [0, 0, float("nan"), 0, 0, 0])
    with pytest.raises(InvalidInputError, match="base_pose"):
        prefix_urdf(SYNTHETIC, "a_", [1, 2, 3])


def test_prefixed_robot_config_loads_with_the_same_poses_limits_and_acm(tmp_path):
    source = RobotConfig.load(ROBOTS / "ur10_suction.yaml")
    config = write_prefixed_robot(str(ROBOTS / "ur10_suction.yaml"), "arm2_", "arm2", ARM2_POSE,
                                  str(tmp_path / "u" / "arm2.urdf"), str(tmp_path / "c" / "arm2.yaml"))
    assert config.robot_name == "arm2" and config.base_frame == "world"
    assert config.joint_names == tuple("arm2_" + j for j in source.joint_names)
    assert config.end_effector_link == "arm2_" + source.end_effector_link
    assert dict(config.named_poses) == dict(source.named_poses)
    assert (config.lower, config.upper, config.velocity_limits, config.acceleration_limits) == (
        source.lower, source.upper, source.velocity_limits, source.acceleration_limits)
    assert {(a, b, r) for a, b, r in config.allowed_collisions} == {
        ("arm2_" + a, "arm2_" + b, r) for a, b, r in source.allowed_collisions}
    assert config.end_effector_commands == source.end_effector_commands   # I/O pins: unchanged
    assert config.driver == source.driver                                 # relative: per namespace
    assert not os.path.isabs(open(tmp_path / "c" / "arm2.yaml").read().split("urdf: ")[1].split()[0])


def test_explicit_workspace_bound_moves_with_the_base(tmp_path):
    text = (ROBOTS / "ur10_camera.yaml").read_text().replace(
        "../../urdf/ur10_camera.urdf", str(URDF / "ur10_camera.urdf"))
    text += "workspace_bound: {minimum: [-1.0, -2.0, 0.0], maximum: [2.0, 1.0, 2.5]}\n"
    src = _write(tmp_path, "bounded.yaml", text)
    config = write_prefixed_robot(src, "arm2_", "arm2", ARM2_POSE, str(tmp_path / "a.urdf"), str(tmp_path / "a.yaml"))
    lo, hi = config.workspace_bound
    assert lo == pytest.approx([-0.5, -1.0, 0.0]) and hi == pytest.approx([2.5, 2.0, 2.5])


@pytest.mark.parametrize("name", sorted(MULTI))
def test_committed_multi_arm_files_equal_a_regeneration(name):
    robot, pose = MULTI[name]
    folder, name = name.split("/")
    urdf_out = URDF / folder / f"{name}_{robot}.urdf"
    config_out = ROBOTS / folder / f"{name}_{robot}.yaml"
    urdf, config = prefixed_robot_files(str(ROBOTS / f"{robot}.yaml"), f"{name}_", name, pose,
                                        str(urdf_out), str(config_out))
    assert urdf_out.read_text() == urdf, f"{urdf_out} is stale: regenerate it (command in {config_out})"
    assert config_out.read_text() == config, f"{config_out} is stale: regenerate it (command in its header)"
    loaded = RobotConfig.load(config_out)
    assert loaded.robot_name == name and loaded.joint_names[0] == f"{name}_shoulder_pan_joint"


def test_cli_reports_bad_input_without_writing(tmp_path, capsys):
    out = tmp_path / "x.urdf"
    code = robot_prefix_main(["--robot-config", str(ROBOTS / "ur10_camera.yaml"), "--prefix", "arm-2",
                              "--name", "arm2", "--urdf-out", str(out), "--config-out", str(tmp_path / "x.yaml")])
    assert code == 2 and "'arm-2'" in capsys.readouterr().err and not out.exists()


def test_prefixed_urdf_node_script_prints_the_prefixed_urdf():
    script = REPO / "src" / "arm_commander_pkg" / "nodes" / "prefixed_urdf"
    urdf = URDF / "ur10_camera.urdf"
    proc = subprocess.run([sys.executable, str(script), str(urdf), "arm2_", "--base-pose",
                           *map(str, ARM2_POSE)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == prefix_urdf(urdf.read_text(), "arm2_", ARM2_POSE, urdf_dir=str(URDF))
    bad = subprocess.run([sys.executable, str(script), str(urdf), "9_"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "'9_'" in bad.stderr and not bad.stdout
