"""The sim driver node's ~robots entries (sim/ros/multi_driver_node.py) without a master: parsing,
errors naming the entry, the per-robot config (merge, start configuration, prefix-free keys,
ros_plugins once) and the namespaced topic names."""
from __future__ import annotations

import pytest

from arm_commander.sim.config import ConfigError, TopicsConfig
from arm_commander.sim.ros.multi_driver_node import namespaced_topics, parse_robot_entries, robot_config


def test_entries_defaults_and_errors():
    e1, e2 = parse_robot_entries([{"name": "arm1", "prefix": "arm1_"}, {"name": "arm2", "namespace": "cell/arm2/"}])
    assert (e1.namespace, e1.robot_description, e1.prefix) == ("/arm1", "/arm1/robot_description", "arm1_")
    assert (e2.namespace, e2.robot_description) == ("/cell/arm2", "/cell/arm2/robot_description")
    with pytest.raises(ConfigError, match=r"robots\[1\].name: 'arm1' used twice"):
        parse_robot_entries([{"name": "arm1"}, {"name": "arm1"}])
    with pytest.raises(ConfigError, match=r"robots\[0\]: unknown key\(s\) \['speed'\]"):
        parse_robot_entries([{"name": "arm1", "speed": 1}])
    with pytest.raises(ConfigError, match=r"robots\[0\].overrides: expected a mapping"):
        parse_robot_entries([{"name": "arm1", "overrides": [1]}])
    with pytest.raises(ConfigError, match="non-empty list"):
        parse_robot_entries({})


def test_topics_in_the_robot_namespace():
    t = namespaced_topics(TopicsConfig(joint_states="joint_states", estop="/global/estop", command=""), "/arm2")
    assert t.joint_states == "/arm2/joint_states"
    assert t.trajectory_action == "/arm2/scaled_pos_joint_traj_controller/follow_joint_trajectory"
    assert t.estop == "/global/estop" and t.command == ""
    assert t.fixed_camera_image == TopicsConfig().fixed_camera_image   # the world's cameras: node namespace
    # Controller names are names, not topics: switch_controller under /arm2 names them as ur_robot_driver.
    assert t.velocity_command == "/arm2/joint_group_vel_controller/command"
    assert (t.trajectory_controller, t.velocity_controller) == ("scaled_pos_joint_traj_controller",
                                                                "joint_group_vel_controller")


def test_robot_config_merges_and_namespaces():
    params = {"ros_plugins": ["some.module:factory"], "robot_controller": {"speed_slider": 0.5, "unlock_delay": 1.0}}
    entry = parse_robot_entries([{"name": "arm2", "prefix": "arm2_",
                                  "overrides": {"robot_controller": {"speed_slider": 0.3}},
                                  "initial_positions": {"arm2_shoulder_pan_joint": 0.2, "elbow_joint": 1.0}}])[0]
    first = robot_config(entry, params, True, "test")
    other = robot_config(entry, params, False, "test")
    assert first.ros_plugins == ("some.module:factory",) and other.ros_plugins == ()
    assert other.robot_controller.speed_slider == 0.3 and other.robot_controller.unlock_delay == 1.0
    q0 = other.joints.initial_positions
    assert q0["shoulder_pan_joint"] == 0.2 and q0["elbow_joint"] == 1.0 and q0["wrist_1_joint"] == -1.5708
    assert other.topics.joint_states == "/arm2/joint_states"
    bad = parse_robot_entries([{"name": "arm2", "initial_positions": {"elbow": 1.0}}])[0]
    with pytest.raises(ConfigError, match=r"arm2.*initial_positions.*unknown \['elbow'\]"):
        robot_config(bad, {}, True, "test")
    bad = parse_robot_entries([{"name": "arm2", "initial_positions": {"elbow_joint": "up"}}])[0]
    with pytest.raises(ConfigError, match=r"arm2.*initial_positions.elbow_joint.*'up'"):
        robot_config(bad, {}, True, "test")
