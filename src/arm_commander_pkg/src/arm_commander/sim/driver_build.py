"""Building a `SimDriver`'s world: the cell's bodies, plug-ins, contact monitor and sensors.

Alone, a driver builds its cell and loads every plug-in (the cell's and its config's). Hosted in
a shared world (`HostedIn`, made by :class:`arm_commander.sim.multi.MultiRobotSim`) the cell and
the cell's *world* plug-ins exist once, built by the first robot; the other robots name the
cell's bodies and the robots already there for their contact messages, and use the world
plug-ins' image and contact hooks (the underwater tint of every camera) but not their step
hooks, which run once per physics step, with the first robot's I/O.

A cell plug-in whose object has ``per_robot = True`` (a suction cup: it reads one robot's
digital output and sets its input) is a *robot* plug-in instead: in a shared world every robot
loads its own instance and keeps it if ``applies_to(world)`` says the robot has what it needs
(the cup link, with or without the robot's prefix: `plugins.robot_link`); its hooks then run with that
robot's world and I/O. Alone, a driver keeps it whatever it says (its own checks raise then).
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from arm_commander.sim import plugins
from arm_commander.sim.camera import Camera, PinholeModel
from arm_commander.sim.config import CameraConfig, ConfigError, RangeFinderConfig
from arm_commander.sim.contacts import ContactMonitor, describe_contacts
from arm_commander.sim.fixed_cameras import build_fixed_cameras, fixed_camera_specs
from arm_commander.sim.range_finder import RangeFinder

__all__ = ["HostedIn", "build_world"]



@dataclass
class HostedIn:
    """How a driver joins a shared world: the client, and what the first robot built (None for
    the first robot itself, which builds the cell)."""

    client: Any                           # the shared BulletClient
    cell_bodies: Any = None               # CellBodies of the first robot, or None
    cell_plugins: Optional[List[Any]] = None  # the cell's world plug-ins, loaded by the first robot
    robots: Dict[int, str] = field(default_factory=dict)  # robots already in the world: id -> name
    robot_plugin_specs: Tuple[str, ...] = ()  # the cell's per-robot plug-ins, each robot loads its own
    prefix: str = ""                      # this robot's link prefix (robot plug-ins resolve links with it)
    # The first robot's body names (id -> name), shared by every robot of the world: a body a
    # plug-in spawns in one robot's hook (an object on a belt) is named for all of them.
    body_names: Optional[Dict[int, str]] = None

    @property
    def first(self) -> bool:
        """Whether this driver builds the cell (no robot built it yet)."""
        return self.cell_plugins is None


def _per_robot(plugin: Any) -> bool:
    return bool(getattr(plugin, "per_robot", False))


def _applies(plugin: Any, world: Any) -> bool:
    hook = getattr(plugin, "applies_to", None)
    return True if hook is None else bool(hook(world))


def _load(driver, cell, hosted: Optional[HostedIn]):
    """(cell bodies, world plug-ins, the robot's own plug-ins, whether this driver runs the world
    plug-ins' hooks); sets ``driver.robot_plugin_specs``."""
    config, world = driver.config, driver.world
    cell_specs = tuple(dict.fromkeys(cell.sim_plugins)) if cell is not None else ()
    own_specs = tuple(s for s in config.sim_plugins if s not in cell_specs)
    if hosted is not None and not hosted.first:
        for name, body_id in (hosted.cell_bodies.bodies.items() if hosted.cell_bodies is not None else ()):
            world.add_body_name(body_id, name)
        driver.robot_plugin_specs = hosted.robot_plugin_specs
        return (hosted.cell_bodies, list(hosted.cell_plugins or ()),
                [p for p in plugins.load_plugins(hosted.robot_plugin_specs, cell) if _applies(p, world)]
                + plugins.load_plugins(own_specs, cell), False)
    bodies = None
    if cell is not None:
        from arm_commander.sim.cell_bodies import build_cell  # the cell's bodies are another module's business
        mesh_dir = config.texture_dir or os.path.join(tempfile.gettempdir(), "arm_commander_cell_meshes")
        bodies = build_cell(world.client_id, cell, mesh_dir, use_true_pose=config.use_true_cell_pose)
        for name, body_id in bodies.bodies.items():
            world.add_body_name(body_id, name)
    loaded = [(spec, plugins.load_plugins([spec], cell)[0]) for spec in cell_specs]
    own = plugins.load_plugins(own_specs, cell)
    if hosted is None:  # alone: every cell plug-in is the world's and the robot's
        driver.robot_plugin_specs = ()
        return bodies, [p for _, p in loaded], own, True
    driver.robot_plugin_specs = tuple(spec for spec, p in loaded if _per_robot(p))
    mine = [p for _, p in loaded if _per_robot(p) and _applies(p, world)]
    return bodies, [p for _, p in loaded if not _per_robot(p)], mine + own, True


def build_world(driver, cell, add_bodies, q0, hosted: Optional[HostedIn] = None) -> None:
    """Set up `driver`'s world (the module docstring); raises ConfigError for an initial
    configuration in contact or a sensor frame the robot lacks."""
    # long: the steps of the build in their order (bodies, plug-ins, start state, contacts, sensors).
    config, world = driver.config, driver.world
    if hosted is not None:
        world.prefix = hosted.prefix
        if hosted.body_names is not None:
            world.body_names = hosted.body_names
        for body_id, name in hosted.robots.items():
            world.add_robot_name(body_id, name)
    driver.cell_bodies, cell_plugins, own, runs_cell_hooks = _load(driver, cell, hosted)
    driver.cell_plugins = cell_plugins
    driver.plugins = cell_plugins + own
    driver._step_hooks = plugins.step_hooks(driver.plugins if runs_cell_hooks else own)
    plugins.after_world_built(driver.plugins if runs_cell_hooks else own, world, driver.cell_bodies)
    if add_bodies is not None:
        add_bodies(world)
    world.reset_joints(q0)
    world.command(q0, [0.0] * len(q0), config.control.position_gain, config.control.velocity_gain)
    safety = config.safety
    driver.contacts = ContactMonitor(world, safety.contact_distance, safety.allowed_contacts,
                                     safety.check_self_collision, safety.reset_depth_margin,
                                     plugins.contact_hooks(driver.plugins))
    world.client.performCollisionDetection()
    touching = driver.contacts.current_contacts()
    if touching:
        raise ConfigError(f"joints.initial_positions: the arm starts in contact: {describe_contacts(touching)}")
    rf = config.range_finder
    driver.range_finder = None
    if _sensor_frame(driver, "range_finder", rf.frame, RangeFinderConfig.frame):
        driver.range_finder = RangeFinder(world, rf.frame, rf.min_range, rf.max_range)
    cam = config.camera
    driver.camera = None
    if _sensor_frame(driver, "camera", cam.frame, CameraConfig.frame):
        driver.camera = Camera(world, cam.frame, PinholeModel(cam.width, cam.height, cam.vertical_fov_deg,
                                                              cam.near, cam.far),
                               plugins.image_hooks(driver.plugins))
    # The cell's fixed cameras are served once, by the robot that built the cell.
    driver._fixed_specs = fixed_camera_specs(cell) if runs_cell_hooks else {}
    driver.fixed_cameras = build_fixed_cameras(world, driver.cell_bodies, driver._fixed_specs,
                                               plugins.image_hooks(driver.plugins))
    with driver._body_names_lock:
        driver._reserved_body_names.update(world.body_names.values())


def _sensor_frame(driver, sensor: str, frame: str, default: str) -> bool:
    """Whether the sensor is enabled (see `arm_commander.sim.driver`'s docstring)."""
    world = driver.world
    if not frame:
        return False
    if frame in world.link_index:
        return True
    if frame == default:
        driver.listener.on_log("info", f"{sensor} disabled: the robot has no link {frame!r} "
                                       f"(set {sensor}.frame to one of its links to enable it)")
        return False
    raise ConfigError(f"{sensor}.frame: the robot has no link {frame!r} (links: "
                      f"{', '.join(sorted(world.link_index))}; \"\" disables the {sensor})")
