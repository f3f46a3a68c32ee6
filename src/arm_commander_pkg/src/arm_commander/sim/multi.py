"""`MultiRobotSim`: several robots in ONE PyBullet world with ONE clock, each a full `SimDriver`.

Each robot is a `SimDriver` on the shared client (its goals, cancels, streaming, velocity
controller, dashboard, I/O, protective stop, e-stop, reset, sensors on its own links): the
per-robot API is ``sim.drivers[name]``. A step runs every robot's requests and motor commands
(`SimDriver.step_before_physics`), ONE physics step, then every robot's measurement, contacts
and outputs (`SimDriver.step_after_physics`). The cell and its plug-ins are built once (by the
first robot, see `sim/driver_build.py`), but for the robot plug-ins (``per_robot``: a suction
cup), of which every robot that has what they need runs its own, with its own I/O.

Robots see each other as named bodies: a contact reads ``arm1_forearm_link touched
arm2/arm2_wrist_3_link``. Contact between two robots is a protective stop of BOTH, each naming
the other (as two real controllers each feel the impact), even when one of them was touched on a
part that cannot move (its pedestal), which its own contact check does not count.

The base pose of each robot is in its URDF (the origin of the fixed joint from the root link
``world``, as `arm_commander.planning.urdf_prefix` writes it).

    sim = MultiRobotSim([RobotSpec("arm1", cfg1, urdf1), RobotSpec("arm2", cfg2, urdf2)], cell=cell)
    sim.drivers["arm1"].submit_goal("g1", TrajectoryGoal(trajectory))
    sim.run_for(3.0)            # or sim.run(should_stop), paced by the real-time factor
"""
from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from typing import Callable, Dict, Iterable, List, Optional, Sequence

from arm_commander.sim.config import ConfigError, JointsConfig, SimDriverConfig
from arm_commander.sim.contacts import Contact, describe_contacts
from arm_commander.sim.driver import SimDriver
from arm_commander.sim.driver_build import HostedIn
from arm_commander.sim.listener import DriverListener
from arm_commander.sim.pacing import Pacer
from arm_commander.sim.world import open_client
from arm_commander.validation.checks import check_name, short_repr

__all__ = ["RobotSpec", "MultiRobotSim", "prefix_driver_config", "urdf_link_names"]


@dataclass
class RobotSpec:
    """One robot of a `MultiRobotSim`: its name (contact messages, ``drivers[name]``), its driver
    config, its URDF (base pose included), the directory its relative mesh paths are relative
    to, its listener, and a prefix applied to the driver config (`prefix_driver_config`)."""

    name: str
    config: SimDriverConfig
    urdf_text: str
    urdf_dir: Optional[str] = None
    listener: Optional[DriverListener] = None
    prefix: str = ""
    package_resolver: Optional[Callable[[str], str]] = None


def urdf_link_names(urdf_text: str) -> List[str]:
    """The names of the links of a URDF (for `prefix_driver_config`)."""
    return re.findall(r"<link\s+name\s*=\s*[\"']([^\"']+)", urdf_text)


def prefix_driver_config(config: SimDriverConfig, prefix: str,
                         links: Optional[Iterable[str]] = None) -> SimDriverConfig:
    """`config` for a robot whose links and joints carry `prefix` (``arm1_``): the joint names
    and the keys of the initial positions and acceleration limits, the sensor frames and the
    link names of the allowed contacts get the prefix. With `links` (the prefixed robot's link
    names), an allowed-contacts name or a sensor frame is prefixed only when the prefixed name is
    one of them (the others name cell bodies; a default sensor frame the robot lacks then disables
    the sensor as for a single robot). Names already carrying the prefix are unchanged."""
    if not prefix:
        return config
    known = None if links is None else set(links)

    def p(name: str) -> str:
        return name if not name or name.startswith(prefix) else prefix + name

    def contact(name: str) -> str:
        return p(name) if known is None or p(name) in known else name

    j = config.joints
    joints = JointsConfig(names=tuple(p(n) for n in j.names),
                          initial_positions={p(k): v for k, v in j.initial_positions.items()},
                          acceleration_limits={p(k): v for k, v in j.acceleration_limits.items()})
    safety = dataclasses.replace(config.safety, allowed_contacts=tuple(
        (contact(a), contact(b)) for a, b in config.safety.allowed_contacts))
    return config.replace(joints=joints, safety=safety,
                          range_finder=dataclasses.replace(config.range_finder,
                                                           frame=contact(config.range_finder.frame)),
                          camera=dataclasses.replace(config.camera, frame=contact(config.camera.frame)))


def _has_requests(driver: SimDriver) -> Callable[[], bool]:
    return lambda: not driver._requests.empty()


class MultiRobotSim:
    """N `SimDriver`s in one PyBullet world with one clock (see the module docstring).

    `step`, `run`, `run_for` and `close` belong to one thread (the simulation thread); every
    driver's thread-safe methods may be called from any thread, as for a single driver."""

    def __init__(self, robots: Sequence[RobotSpec], cell=None, *, physics_rate: Optional[float] = None,
                 gravity: Optional[Sequence[float]] = None, gui: Optional[bool] = None,
                 real_time_factor: Optional[float] = None) -> None:
        """Build the world: the shared client (the physics rate, gravity, GUI and real-time factor
        of the first robot's config unless given), then each robot in order (the first one builds
        the cell from `cell`, an arm_commander.cell.CellDescription or None). Every robot's
        config must have the world's physics rate. Raises ConfigError naming the robot and the
        problem (duplicate name, another physics rate, a start in contact, ...); nothing is left
        open then."""
        if not robots:
            raise ConfigError("MultiRobotSim: no robots")
        first = robots[0].config
        self.physics_rate = float(physics_rate if physics_rate is not None else first.physics_rate)
        self.physics_dt = 1.0 / self.physics_rate
        self.client = open_client(self.physics_dt, first.gravity if gravity is None else gravity,
                                  first.gui if gui is None else gui)
        self.drivers: Dict[str, SimDriver] = {}
        self._body_ids: Dict[str, int] = {}
        self._hosted: Optional[HostedIn] = None
        self.steps = 0
        self.time = 0.0
        self.pacer = Pacer(first.real_time_factor if real_time_factor is None else float(real_time_factor))
        self._cell = cell
        try:
            for spec in robots:
                self.add_robot(spec)
        except Exception:
            self.close()
            raise

    def add_robot(self, spec: RobotSpec) -> SimDriver:
        """Add a robot to the world (before the loop runs; the constructor adds its `robots` so):
        its driver, also ``drivers[spec.name]``. Raises ConfigError naming the robot."""
        name = check_name(spec.name, "robot name", error=ConfigError)
        if name in self.drivers or "/" in name:
            raise ConfigError(f"robot name {short_repr(name)}: " + ("used twice" if name in self.drivers
                                                                     else "must not contain '/'"))
        config = spec.config
        if abs(config.physics_rate - self.physics_rate) > 1e-9:
            raise ConfigError(f"robot {name}: physics_rate {config.physics_rate} Hz differs from the world's "
                              f"{self.physics_rate} Hz (one world, one clock)")
        if spec.prefix:
            config = prefix_driver_config(config, spec.prefix, urdf_link_names(spec.urdf_text))
        robots = {b: n for n, b in self._body_ids.items()}
        hosted = HostedIn(self.client, robots=robots, prefix=spec.prefix) if self._hosted is None \
            else dataclasses.replace(self._hosted, robots=robots, prefix=spec.prefix)
        try:
            driver = SimDriver(config, spec.urdf_text, spec.listener, cell=self._cell if self._hosted is None else None,
                               package_resolver=spec.package_resolver, urdf_dir=spec.urdf_dir, hosted=hosted)
        except ConfigError as exc:
            raise ConfigError(f"robot {name}: {exc}") from None
        if self._hosted is None:  # the first robot built the cell: the others share it
            self._hosted = HostedIn(self.client, driver.cell_bodies, driver.cell_plugins,
                                    robot_plugin_specs=driver.robot_plugin_specs, body_names=driver.world.body_names)
        for other_driver in self.drivers.values():
            other_driver.world.add_robot_name(driver.world.robot, name)
        self.drivers[name] = driver
        self._body_ids[name] = driver.world.robot
        return driver

    # ------------------------------------------------------------------ the loop

    def step(self) -> None:
        """Every robot's requests and motor commands, one physics step, every robot's outputs;
        then the protective stop of every robot another one touched."""
        drivers = self.drivers
        for driver in drivers.values():
            driver.step_before_physics()
        self.client.stepSimulation()
        self.steps += 1
        self.time = self.steps * self.physics_dt
        stopped: Dict[str, List[Contact]] = {name: d.step_after_physics() for name, d in drivers.items()}
        for name, contacts in stopped.items():
            for contact in contacts:
                other, _, link = contact.b.partition("/")
                if other in drivers and other != name and not self._names(stopped[other], name):
                    # The other robot's view: its link touched this robot's link.
                    mirrored = Contact(link, f"{name}/{contact.a}", contact.distance)
                    drivers[other]._protective_stop("contact: " + describe_contacts([mirrored]))

    @staticmethod
    def _names(contacts: List[Contact], robot: str) -> bool:
        return any(c.b.startswith(robot + "/") for c in contacts)

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Step until should_stop() is true, paced by the real-time factor (a robot streaming
        velocities with a lockstep wait holds the world, bounded, as a single driver does)."""
        self.pacer.anchor(self.time)
        for driver in self.drivers.values():
            driver.velocity.free_running = True     # commands expire in sim and wall time
        try:
            while not should_stop():
                waited = False
                for driver in self.drivers.values():
                    if driver._claiming == driver.controllers.velocity and driver.lockstep.wait(
                            driver.velocity, driver.time, _has_requests(driver)):
                        waited = True
                if waited:
                    self.pacer.anchor(self.time)    # the wait is not lag to catch up on
                self.step()
                self.pacer.wait_until(self.time)
        finally:
            for driver in self.drivers.values():
                driver.velocity.free_running = False

    def run_for(self, duration: float) -> None:
        """Step (unpaced) for `duration` seconds of sim time; for tests and tools."""
        end_step = self.steps + int(round(duration / self.physics_dt))
        while self.steps < end_step:
            self.step()

    def close(self) -> None:
        """Close every driver and disconnect the shared client."""
        for driver in self.drivers.values():
            driver.close()
        try:
            self.client.disconnect()
        except Exception:  # noqa: BLE001 - already disconnected
            pass
