"""Building a `SimDriver`'s world: the cell's bodies, plug-ins, contact monitor and sensors.

Alone, a driver builds its cell and loads every plug-in (the cell's and its config's). Hosted in
a shared world (`HostedIn`, made by :class:`arm_commander.sim.multi.MultiRobotSim`) the cell and
the cell's plug-ins exist once, built by the first robot; the other robots name the cell's bodies
and the robots already there for their contact messages, and use the cell plug-ins' image and
contact hooks (the underwater tint of every camera, a suction exemption) but not their step
hooks, which run once per physics step, with the first robot's I/O.
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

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
    cell_plugins: Optional[List[Any]] = None  # the cell's plug-ins, loaded by the first robot
    robots: Dict[int, str] = field(default_factory=dict)  # robots already in the world: id -> name

    @property
    def first(self) -> bool:
        """Whether this driver builds the cell (no robot built it yet)."""
        return self.cell_plugins is None


def _load(driver, cell, hosted: Optional[HostedIn]):
    """(cell bodies, cell plug-ins, own plug-ins, whether this driver runs the cell plug-ins' hooks)."""
    config, world = driver.config, driver.world
    cell_specs = tuple(cell.sim_plugins) if cell is not None else ()
    own_specs = tuple(s for s in config.sim_plugins if s not in cell_specs)
    if hosted is not None and not hosted.first:
        for name, body_id in (hosted.cell_bodies.bodies.items() if hosted.cell_bodies is not None else ()):
            world.add_body_name(body_id, name)
        return hosted.cell_bodies, list(hosted.cell_plugins or ()), plugins.load_plugins(own_specs, cell), False
    bodies = None
    if cell is not None:
        from arm_commander.sim.cell_bodies import build_cell  # the cell's bodies are another module's business
        mesh_dir = config.texture_dir or os.path.join(tempfile.gettempdir(), "arm_commander_cell_meshes")
        bodies = build_cell(world.client_id, cell, mesh_dir, use_true_pose=config.use_true_cell_pose)
        for name, body_id in bodies.bodies.items():
            world.add_body_name(body_id, name)
    return bodies, plugins.load_plugins(cell_specs, cell), plugins.load_plugins(own_specs, cell), True


def build_world(driver, cell, add_bodies, q0, hosted: Optional[HostedIn] = None) -> None:
    """Set up `driver`'s world (the module docstring); raises ConfigError for an initial
    configuration in contact or a sensor frame the robot lacks."""
    # long: the steps of the build in their order (bodies, plug-ins, start state, contacts, sensors).
    config, world = driver.config, driver.world
    if hosted is not None:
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
