"""The SimDriver configuration of the in-process core: read it, and give it the robot's joints
when it has the default ones (robot agnostic: the arm is the robot config's)."""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

__all__ = ["load_sim_config", "driver_joints_for"]


def load_sim_config(value: Any):
    """A SimDriverConfig of a SimDriverConfig, a mapping or a YAML path (errors name the file
    and key)."""
    from arm_commander.sim.config import ConfigError, SimDriverConfig
    from arm_commander.validation.config_loader import read_yaml_file

    if isinstance(value, SimDriverConfig):
        return value
    if isinstance(value, dict):
        return SimDriverConfig.from_mapping(value, "sim_config")
    return SimDriverConfig.from_mapping(read_yaml_file(value, error=ConfigError, what="driver config") or {},
                                        str(value))


def driver_joints_for(config, robot_config, robot):
    """The driver config with the robot's joints; ValueError when the driver config gives its own
    joints and they are not the planning group's.

    When the config's ``joints`` section is the default one and the robot is another, the joints
    come from the robot config: its planning joints, its ``home`` pose (else ``zero``, else
    mid-range) as the start configuration and its acceleration limits. Link pairs the robot
    config found always in contact are not checked by the driver's protective stop either.
    """
    from arm_commander.sim.config import JointsConfig

    names = tuple(robot.joint_names)
    # Link pairs in contact in every sampled configuration (the Panda's closed fingers) cannot
    # be checked by the protective stop either.
    always = tuple((a, b) for a, b, *rest in robot_config.allowed_collisions if rest and rest[-1] == "always")
    known = {frozenset(p) for p in config.safety.allowed_contacts}
    extra = tuple(p for p in always if frozenset(p) not in known)
    if extra:
        config = config.replace(safety=dataclasses.replace(config.safety,
                                                           allowed_contacts=config.safety.allowed_contacts + extra))
    if tuple(config.joints.names) == names:
        return config
    if config.joints != JointsConfig():
        raise ValueError(f"driver joints {list(config.joints.names)} differ from the planning group "
                         f"{list(names)} of {robot_config.source}")
    for pose in ("home", "zero"):
        if pose in robot_config.named_poses:
            q0 = robot_config.named_pose(pose)
            break
    else:  # no named pose: mid-range, where every joint is within its limits
        q0 = (np.asarray(robot.lower, dtype=float) + np.asarray(robot.upper, dtype=float)) / 2.0
    accel = np.asarray(robot.acceleration_limits, dtype=float)
    joints = JointsConfig(names=names, initial_positions={n: float(v) for n, v in zip(names, q0, strict=True)},
                          acceleration_limits={n: float(a) for n, a in zip(names, accel, strict=True)})
    return config.replace(joints=joints)
