"""Spawning as a run asks for it, in the sim driver's process (a driver ``ros_plugins`` entry:
``pickplace.ros.spawn_control:spawn_control``, next to ``pickplace.ros.conveyor_ros``).

A mission or a rostest wants a given number of objects at a given spacing (e.g. 6 objects, one
every 8 s of sim time), whatever the cell file's spawner says. The driver node's private
parameters ``~plugin_params/spawner`` (keys of `SpawnControlConfig`) override it:

* ``interval``: s of sim time between objects (null: the cell's; 0: on request only);
* ``max_objects``: spawning stops once the conveyor has spawned this many (0: the cell's limit).

The limit is watched by a thread paced in ROS time (sim time under /use_sim_time); it only calls
the conveyor's thread-safe API (`Conveyor.set_spawn_interval`, `Conveyor.state`).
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

    interval: Optional[float] = spec(None, non_negative=True)
    max_objects: int = spec(0, non_negative=True)
    check_rate: float = spec(20.0, positive=True, maximum=500.0)   # limit checks per sim second


class SpawnControl:
    """Applies `SpawnControlConfig` to one Conveyor (see the module docstring)."""

    def __init__(self, conveyor: Conveyor, config: SpawnControlConfig) -> None:
        self.conveyor = conveyor
        self.config = config
        self._stop = threading.Event()
        self.limited = False            # the limit was reached and spawning stopped
        if config.interval is not None:
            ok, message = conveyor.set_spawn_interval(config.interval)
            if not ok:
                raise ValueError(f"pickplace.ros.spawn_control: {message}")
        if config.max_objects:
            threading.Thread(target=self._watch, name="spawn-limit", daemon=True).start()
        rospy.loginfo(f"spawn control: interval {config.interval if config.interval is not None else 'of the cell'}"
                      f", at most {config.max_objects or 'the cell s limit of'} objects")

    def check(self) -> bool:
        """Stop spawning once ``max_objects`` were spawned; whether it is stopped."""
        if not self.limited and self.conveyor.state().spawned >= self.config.max_objects:
            self.conveyor.set_spawn_interval(0.0)
            self.limited = True
            rospy.loginfo(f"spawn control: {self.config.max_objects} objects spawned, spawning stopped")
        return self.limited

    def _watch(self) -> None:
        period = rospy.Duration.from_sec(1.0 / self.config.check_rate)
        while not (self._stop.is_set() or rospy.is_shutdown()):
            if self.check():
                return
            try:
                rospy.sleep(period)
            except (rospy.ROSInterruptException, rospy.ROSTimeMovedBackwardsException):
                if rospy.is_shutdown():
                    return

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
