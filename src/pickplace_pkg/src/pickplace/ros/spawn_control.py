"""Spawning as a run asks for it, in the sim driver's process (a driver ``ros_plugins`` entry:
``pickplace.ros.spawn_control:spawn_control``, next to ``pickplace.ros.conveyor_ros``).

A mission or a rostest wants a given number of objects at a given spacing on the belt (e.g. 6
objects, 8 s of belt travel apart), whatever the cell file's spawner says, and a belt held still
while the graph comes up must not shorten the spacing. The driver node's private parameters
``~plugin_params/spawner`` (keys of `SpawnControlConfig`) say so:

* ``interval``: s of belt *running* time between objects. The conveyor's own timed spawner is
  switched off and this plug-in asks for each object (`Conveyor.spawn`: seeded kind, colour,
  lateral offset and yaw): the first at once (unless the cell's spawner made one before this
  plug-in began), the next once the belt has run ``interval`` s more, so objects lie
  ``interval`` x speed apart however the belt stops and starts. null: the cell's timed spawner;
* ``max_objects``: no object after this many (0: the cell's limit; with the cell's spawner the
  limit switches it off once reached).

A thread paced in ROS time (sim time under /use_sim_time) does it; it only calls the conveyor's
thread-safe API (`set_spawn_interval`, `spawn`, `speed`, `state`).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any, Optional, Sequence

import rospy

from arm_commander.validation.config_loader import from_mapping, spec
from pickplace.conveyor import Conveyor

__all__ = ["SpawnControl", "SpawnControlConfig", "spawn_control"]


@dataclass(frozen=True)
class SpawnControlConfig:
    """The ``~plugin_params/spawner`` parameters of the driver node."""

    interval: Optional[float] = spec(None, positive=True)
    max_objects: int = spec(0, non_negative=True)
    check_rate: float = spec(20.0, positive=True, maximum=500.0)   # checks per sim second


class SpawnControl:
    """Applies `SpawnControlConfig` to one Conveyor (see the module docstring)."""

    def __init__(self, conveyor: Conveyor, config: SpawnControlConfig) -> None:
        self.conveyor = conveyor
        self.config = config
        self.spawned = 0                # objects on the belt so far (the conveyor's and ours)
        self.running_time = 0.0         # s the belt ran since the last of them
        self.done = False               # no more objects from here on
        self._last: Optional[float] = None
        self._stop = threading.Event()
        if config.interval is not None:
            conveyor.set_spawn_interval(0.0)        # every object from here
        if config.interval is not None or config.max_objects:
            threading.Thread(target=self._run, name="spawn-control", daemon=True).start()
        rospy.loginfo("spawn control: " + (f"one object every {config.interval:g} s of belt running time"
                                           if config.interval is not None else "the cell's spawner")
                      + (f", at most {config.max_objects}" if config.max_objects else ""))

    def step(self, now: float) -> None:
        """One check at ROS time ``now``: ask for the next object when it is due, stop at the limit."""
        state = self.conveyor.state()
        if state.time <= 0.0:
            return      # not classified yet: a spawn of the cell's at the start may not be counted
        limit = self.config.max_objects
        if self.config.interval is None:            # the cell's spawner, limited here
            if limit and state.spawned >= limit:
                self.conveyor.set_spawn_interval(0.0)
                self.done = True
            return
        if self._last is not None and now > self._last and self.conveyor.speed() > 0:
            self.running_time += now - self._last
        self._last = now
        count = max(state.spawned, self.spawned)    # with one the cell's spawner made before we began
        if limit and count >= limit:
            self.done = True
        elif count == 0 or self.running_time >= self.config.interval - 1e-9:
            self.conveyor.spawn()
            self.spawned = count + 1
            self.running_time = 0.0

    def _run(self) -> None:
        period = rospy.Duration.from_sec(1.0 / self.config.check_rate)
        while not (self.done or self._stop.is_set() or rospy.is_shutdown()):
            try:
                self.step(rospy.get_time())
                rospy.sleep(period)
            except rospy.ROSTimeMovedBackwardsException:
                self._last = None                   # a new sim world: count from its clock
            except rospy.ROSInterruptException:
                return
            except Exception as exc:  # noqa: BLE001 - logged; the loop goes on
                rospy.logerr_throttle(10.0, f"spawn control: {type(exc).__name__}: {exc}")
        if self.done:
            rospy.loginfo(f"spawn control: {self.config.max_objects} objects, no more")

    def shutdown(self) -> None:
        self._stop.set()


def spawn_control(driver: Any, plugins: Sequence[Any]) -> SpawnControl:
    """The ``ros_plugins`` factory: spawn control of the Conveyor among ``plugins``."""
    conveyor = next((p for p in plugins if isinstance(p, Conveyor)), None)
    if conveyor is None:
        raise ValueError("pickplace.ros.spawn_control: no conveyor among the sim plug-ins "
                         "(cell_config:=pickplace.cell:cell_description names it)")
    config = from_mapping(SpawnControlConfig, rospy.get_param("~plugin_params/spawner", {}) or {},
                          source=f"{rospy.get_name()} private parameters", path="plugin_params.spawner")
    return SpawnControl(conveyor, config)
