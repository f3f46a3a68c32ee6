"""Wiring of the pick-and-place application to the in-process commander core (no ROS).

`PickPlaceRig.start(robot=...)` builds everything one process needs, as the ROS launch file does
with nodes: the in-process core (planning library + PyBullet SimDriver) over the pick-and-place
cell with its conveyor plug-in, the GeneralCommander, the perception loop and the task manager
(`pickplace.tree.build_pickplace_manager`), whose frame feeder turns the perception output and the
conveyor's speed into the commander's moving object frames.

* `PerceptionLoop`: an `ObjectSource` over the overhead camera: every 1/rate s of sim time it
  captures (``SimDriver.capture_camera``), runs `pickplace.perception.Perception` in its own
  thread and keeps the newest result; the belt speed goes to the tracker for objects out of view.
* `ConveyorBelt`: a `BeltSource` over the conveyor plug-in (its speed, thread-safe).
"""
from __future__ import annotations

import logging
import os
import threading
import time
from typing import Any, Callable, Optional

import numpy as np

from pickplace.targets import Observation, ObservedObject

__all__ = ["PerceptionLoop", "ConveyorBelt", "PickPlaceRig", "ROBOT_CONFIGS", "CELL_FACTORY", "CAMERA_NAME"]

_log = logging.getLogger("pickplace.inprocess")
_REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "..", ".."))
ROBOT_CONFIGS = {"ur10_suction": os.path.join(_REPO, "config", "robots", "ur10_suction.yaml"),
                 "panda_suction": os.path.join(_REPO, "config", "robots", "panda_suction.yaml")}
CELL_FACTORY = "pickplace.cell:cell_description"
CELL_CONFIG = os.path.join(_REPO, "config", "pickplace_cell.yaml")
CAMERA_NAME = "overhead_camera"


class ConveyorBelt:
    """`BeltSource` over the conveyor sim plug-in (anything with a ``speed`` read)."""

    def __init__(self, conveyor: Any) -> None:
        self.conveyor = conveyor

    def belt_speed(self) -> Optional[float]:
        speed = self.conveyor.speed
        return float(speed() if callable(speed) else speed)


def _observation(result: Any) -> Observation:
    objects = tuple(ObservedObject(int(o.id), tuple(o.position), float(o.yaw), tuple(o.velocity), tuple(o.size),
                                   str(o.shape), str(o.colour)) for o in result.objects)
    return Observation(float(result.stamp), objects)


class PerceptionLoop:
    """The overhead camera's perception in-process (see the module docstring)."""

    def __init__(self, driver: Any, perception: Any, camera_pose: np.ndarray, *, camera: str = CAMERA_NAME,
                 rate: float = 10.0, belt: Optional[Any] = None, capture_timeout: float = 5.0) -> None:
        self.driver = driver
        self.perception = perception
        self.camera_pose = np.asarray(camera_pose, dtype=float)
        self.camera = camera
        self.period = 1.0 / float(rate)
        self.belt = belt
        self.capture_timeout = float(capture_timeout)
        self._latest: Optional[Observation] = None
        self.results: list = []            # (stamp, FrameResult) kept for scoring, bounded
        self.keep_results = 0
        # Called as on_frame(result, image) after each frame (e.g. scoring against the sim's truth).
        self.frame_observers: list = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.frames = 0
        self.errors = 0

    def latest(self) -> Optional[Observation]:
        with self._lock:
            return self._latest

    def start(self) -> "PerceptionLoop":
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="pickplace_perception", daemon=True)
            self._thread.start()
        return self

    def stop(self, timeout: float = 3.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def _run(self) -> None:
        next_time = self.driver.time
        while not self._stop.is_set():
            if self.driver.time < next_time:
                self._stop.wait(0.003)
                continue
            next_time = max(next_time + self.period, self.driver.time)
            try:
                self.step()
            except Exception as exc:  # noqa: BLE001 - one bad frame must not end the loop
                self.errors += 1
                if self.errors <= 3:
                    _log.warning("perception loop: %s: %s", type(exc).__name__, exc)

    def step(self) -> None:
        """One frame: capture, process, publish (blocks up to capture_timeout; own thread)."""
        image = self.driver.capture_camera(self.camera).result(timeout=self.capture_timeout)
        if self.belt is not None:
            self.perception.set_belt_speed(self.belt.belt_speed())
        K = np.asarray(image.model.K(), dtype=float).reshape(3, 3)
        result = self.perception.process(np.asarray(image.rgb), K, self.camera_pose, float(image.time))
        observation = _observation(result)
        for observer in list(self.frame_observers):
            observer(result, image)
        with self._lock:
            self._latest = observation
            self.frames += 1
            if self.keep_results:
                self.results.append(result)
                del self.results[:-self.keep_results]


def plugin_of(driver: Any, cls: type) -> Any:
    """The SimDriver's loaded plug-in of class `cls` (LookupError naming the loaded ones)."""
    for plugin in getattr(driver, "plugins", ()):
        if isinstance(plugin, cls):
            return plugin
    loaded = [type(p).__name__ for p in getattr(driver, "plugins", ())]
    raise LookupError(f"the simulator has no {cls.__name__} plug-in (loaded: {loaded or 'none'})")


def camera_pose_from_cell(cell: Any, driver: Any, name: str = CAMERA_NAME) -> np.ndarray:
    """T_world_optical of a fixed camera from the cell description (nominal frame poses)."""
    spec = driver.fixed_camera_specs()[name]
    parent = spec.parent or cell.frame_names()[0]
    return cell.frame_pose(parent) @ spec.pose_in_parent()


class PickPlaceRig:
    """Everything of one in-process pick-and-place run; `close()` stops it all."""

    def __init__(self, core: Any, commander: Any, conveyor: Any, perception: PerceptionLoop, manager: Any,
                 robot: str) -> None:
        self.core, self.commander, self.conveyor = core, commander, conveyor
        self.perception, self.manager, self.robot = perception, manager, robot
        self.book = manager.book
        self.context = manager.pickplace.context

    @property
    def driver(self) -> Any:
        return self.core.driver

    @property
    def suction(self) -> Any:
        """The simulator's suction gripper plug-in (arm_commander.sim.suction.SuctionGripper)."""
        from arm_commander.sim.suction import SuctionGripper
        return plugin_of(self.core.driver, SuctionGripper)

    @classmethod
    def start(cls, robot: str = "ur10_suction", *, scene: Any = None, real_time_factor: float = 2.0,
              name: str = "pickplace", planning_backend: str = "local", start_manager: bool = True,
              conveyor_setup: Optional[Callable[[Any], None]] = None, perception_tuning: Optional[str] = None,
              perception_rate: float = 10.0, lockstep_wait: float = 0.0) -> "PickPlaceRig":
        """Build and start the core, perception and the manager for `robot` (a ROBOT_CONFIGS key
        or a robot config path). `scene`: a PickPlaceScene, a path or None (the default scene with
        the robot's overrides). `conveyor_setup(conveyor)` runs before anything moves (e.g. set
        the speed, spawn objects). `lockstep_wait` > 0: the sim waits (up to that many wall s) for
        a servo loop lagging in sim time (`arm_commander.sim.lockstep`: for a loaded machine)."""
        from arm_commander.api.general_commander import GeneralCommander
        from arm_commander.cell import resolve_cell
        from arm_commander.inprocess.core import InProcessCore
        from pickplace.conveyor import Conveyor
        from pickplace.perception import Perception
        from pickplace.perception.from_cell import perception_config_for_cell
        from pickplace.tree import build_pickplace_manager

        robot_name = robot if robot in ROBOT_CONFIGS else os.path.splitext(os.path.basename(robot))[0]
        config = ROBOT_CONFIGS.get(robot, robot)
        core = InProcessCore(config, cell=CELL_FACTORY, cell_arg=robot_name, real_time_factor=real_time_factor,
                             planning_backend=planning_backend)
        core.driver.lockstep.max_wait = float(lockstep_wait)
        try:
            commander = GeneralCommander(core)
            conveyor = plugin_of(core.driver, Conveyor)
            if conveyor_setup is not None:
                conveyor_setup(conveyor)
            belt = ConveyorBelt(conveyor)
            cell = resolve_cell(CELL_FACTORY, robot_name)
            perception = PerceptionLoop(core.driver,
                                        Perception(perception_config_for_cell(CELL_CONFIG, robot_name,
                                                                              perception_tuning)),
                                        camera_pose_from_cell(cell, core.driver), rate=perception_rate,
                                        belt=belt).start()
            manager = build_pickplace_manager(commander, perception, belt, scene, clock=lambda: core.driver.time,
                                              robot=robot_name, name=name)
            rig = cls(core, commander, conveyor, perception, manager, robot_name)
            if start_manager:
                manager.start()
            return rig
        except BaseException:
            core.shutdown()
            raise

    def close(self) -> None:
        try:
            self.manager.shutdown()
        finally:
            self.perception.stop()
            self.core.shutdown()

    def wait_for(self, predicate: Callable[[], bool], timeout: float, poll: float = 0.05) -> bool:
        """Wait (wall clock) until predicate() or timeout; True if it held."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            time.sleep(poll)
        return predicate()
