"""The sim driver node hosting several robots: the private parameter ``~robots`` (a list).

One process, one PyBullet world (`arm_commander.sim.multi.MultiRobotSim`), one /clock; each robot
has ALL the interfaces of the single-robot node (`driver_node.py`) in its namespace
(``/arm1/joint_states``, ``/arm1/scaled_pos_joint_traj_controller/follow_joint_trajectory``,
``/arm1/ur_hardware_interface/...``, ``/arm1/sim/...``). The cell's fixed cameras are served
once, under the node's namespace. Each entry of ``~robots``:

    name: arm1                       # required; contact messages name it ("arm2/arm2_wrist_3_link")
    namespace: /arm1                 # default "/<name>"
    robot_description: /arm1/robot_description   # the URDF parameter; default "<namespace>/robot_description"
    config: /path/to/driver.yaml     # optional driver config file, merged over the node's private parameters
    overrides: {robot_controller: {speed_slider: 0.5}}   # optional, merged over both
    prefix: arm1_                    # applied to the joint names, sensor frames, ... (prefix_driver_config)
    initial_positions: {shoulder_pan_joint: 0.3}          # optional, names with or without the prefix

The node's other private parameters are every robot's defaults (the cell, the physics rate, the
real-time factor are the world's: the first robot's); ``ros_plugins`` of the node's parameters
run once, with the first robot; an entry's own ``ros_plugins`` run with its robot.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping

import rospkg
import rospy

from arm_commander.cell import resolve_cell
from arm_commander.sim.config import ConfigError, SimDriverConfig, TopicsConfig
from arm_commander.sim.multi import MultiRobotSim, RobotSpec, prefix_driver_config, urdf_link_names
from arm_commander.sim.ros.driver_node import SimDriverNode
from arm_commander.sim.ros.output_thread import OutputThread, latency_bound
from arm_commander.validation.checks import check_name, finite_float, short_repr
from arm_commander.validation.config_loader import read_yaml_file

__all__ = ["RobotEntry", "parse_robot_entries", "namespaced_topics", "MultiSimDriverNode"]

# The cell's fixed cameras are the world's, not a robot's: their topics stay in the node's namespace.
_WORLD_TOPICS = ("fixed_camera_image", "fixed_camera_info")
# Controller names, not topics: switch_controller and list_controllers of /arm1/controller_manager
# name them as ur_robot_driver does ("scaled_pos_joint_traj_controller"), whatever the namespace.
_CONTROLLER_NAMES = ("trajectory_controller", "velocity_controller")
_KEYS = ("name", "namespace", "robot_description", "config", "overrides", "prefix", "initial_positions")


@dataclass(frozen=True)
class RobotEntry:
    """One entry of ``~robots`` (see the module docstring)."""

    name: str
    namespace: str
    robot_description: str
    config: str = ""
    overrides: Mapping[str, Any] = field(default_factory=dict)
    prefix: str = ""
    initial_positions: Mapping[str, float] = field(default_factory=dict)


def parse_robot_entries(value: Any, source: str = "~robots") -> List[RobotEntry]:
    """The checked entries; ConfigError naming the entry and key of a bad value."""
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{source}: expected a non-empty list of robots, got {short_repr(value)}")
    entries: List[RobotEntry] = []
    for i, item in enumerate(value):
        where = f"{source}[{i}]"
        if not isinstance(item, dict):
            raise ConfigError(f"{where}: expected a mapping, got {short_repr(item)}")
        unknown = sorted(set(item) - set(_KEYS))
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {unknown} (known: {', '.join(_KEYS)})")
        name = check_name(item.get("name"), f"{where}.name", error=ConfigError)
        if any(e.name == name for e in entries):
            raise ConfigError(f"{where}.name: {name!r} used twice")
        ns = "/" + str(check_name(item.get("namespace", name), f"{where}.namespace", error=ConfigError)).strip("/")
        for key in ("overrides", "initial_positions"):
            if not isinstance(item.get(key, {}), dict):
                raise ConfigError(f"{where}.{key}: expected a mapping, got {short_repr(item[key])}")
        entries.append(RobotEntry(name, ns, str(item.get("robot_description") or f"{ns}/robot_description"),
                                  str(item.get("config") or ""), dict(item.get("overrides") or {}),
                                  str(item.get("prefix") or ""), dict(item.get("initial_positions") or {})))
    return entries


def namespaced_topics(topics: TopicsConfig, namespace: str) -> TopicsConfig:
    """`topics` with every relative name (not "", not absolute, not private) under `namespace`,
    but for the world's fixed-camera topics and the controllers' names."""
    changes = {}
    for f in dataclasses.fields(topics):
        value = getattr(topics, f.name)
        if f.name not in _WORLD_TOPICS + _CONTROLLER_NAMES and value and not value.startswith(("/", "~")):
            changes[f.name] = f"{namespace.rstrip('/')}/{value}"
    return dataclasses.replace(topics, **changes)


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> Dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def robot_config(entry: RobotEntry, params: Mapping[str, Any], first: bool, source: str) -> SimDriverConfig:
    """The entry's driver config: the node's parameters, the entry's file, its overrides, its
    start configuration (before the prefix), its prefix and its namespace."""
    base = dict(params) if first else {k: v for k, v in params.items() if k != "ros_plugins"}
    if entry.config:
        base = _merge(base, read_yaml_file(entry.config, error=ConfigError, what="driver config") or {})
    config = SimDriverConfig.from_mapping(_merge(base, entry.overrides), f"{source} ({entry.name})")
    if entry.initial_positions:  # over the config's start configuration, joint names without the prefix
        q0 = {(k[len(entry.prefix):] if entry.prefix and k.startswith(entry.prefix) else k):
              finite_float(v, f"{source} ({entry.name}): initial_positions.{k}", error=ConfigError)
              for k, v in entry.initial_positions.items()}
        try:
            config = config.replace(joints=dataclasses.replace(
                config.joints, initial_positions={**config.joints.initial_positions, **q0}))
        except ConfigError as exc:
            raise ConfigError(f"{source} ({entry.name}): initial_positions: {exc}") from None
    return config.replace(topics=namespaced_topics(config.topics, entry.namespace))


class MultiSimDriverNode:
    """The nodes of every robot (`SimDriverNode`s, hosted) around one MultiRobotSim."""

    def __init__(self) -> None:
        params = dict(rospy.get_param("~", {}))
        source = f"{rospy.get_name()} private parameters"
        entries = parse_robot_entries(params.pop("robots", None), f"{source}: robots")
        world = SimDriverConfig.from_mapping(params, source)
        cell = resolve_cell(world.cell_config, world.cell_arg)
        specs, self.nodes = [], {}
        # One output thread for the world: the robots' output in step order.
        self.output = OutputThread(max_latency=latency_bound(world.real_time_factor, world.joint_state_rate))
        for i, entry in enumerate(entries):
            config = robot_config(entry, params, i == 0, f"{source}: robots[{i}]")
            urdf = SimDriverNode._robot_description(entry.robot_description)
            config = prefix_driver_config(config, entry.prefix, urdf_link_names(urdf))
            node = self.nodes[entry.name] = SimDriverNode(hosted=config, publish_clock=i == 0, output=self.output)
            specs.append(RobotSpec(entry.name, config, urdf, config.urdf_dir or None, node.driver_listener,
                                   prefix=entry.prefix,
                                   package_resolver=rospkg.RosPack().get_path))
        self.sim = MultiRobotSim(specs, cell=cell, real_time_factor=world.real_time_factor)
        for name, node in self.nodes.items():
            node.attach(self.sim.drivers[name])
        rospy.loginfo(f"sim_driver: {len(entries)} robots in one world: "
                      + ", ".join(f"{e.name} in {e.namespace}" for e in entries))

    def spin(self) -> None:
        """Run the world in this thread until ROS shuts down."""
        try:
            self.sim.run(rospy.is_shutdown)
        finally:
            self.output.stop()
            for node in self.nodes.values():
                for plugin in node.ros_plugins:
                    getattr(plugin, "shutdown", lambda: None)()
            self.sim.close()

