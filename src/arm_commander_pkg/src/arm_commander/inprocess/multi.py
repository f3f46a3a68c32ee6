"""`InProcessCell`: several arms in one process, ONE simulated world and ONE clock.

One :class:`~arm_commander.sim.multi.MultiRobotSim` hosts every arm's SimDriver; each arm has an
:class:`~.core.InProcessCore` attached to its hosted driver (its own move group, planning worker,
executor and joint-state buffer), and a GeneralCommander over it (``cell.commander(name)``).
One thread (``<cell>-sim``) runs the world, paced by the real-time factor.

    cell = InProcessCell([ArmSpec("arm1", "config/robots/multi/arm1_ur10_camera.yaml"),
                          ArmSpec("arm2", "config/robots/multi/arm2_ur10_camera.yaml")],
                         cell="config/my_cell.yaml", real_time_factor=0)
    arm1, arm2 = cell.commander("arm1"), cell.commander("arm2")
    ...
    cell.shutdown()

Prefixed robots (`arm_commander.planning.robot_prefix`): the driver config (default
config/sim_driver.yaml) is prefixed per arm (`arm_commander.sim.multi.prefix_driver_config`)
with ``ArmSpec.prefix``, by default ``<name>_`` when every planning joint carries it, so the one
driver config serves every arm (its start configuration, sensors on the arm's own links).
"""
from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence

__all__ = ["ArmSpec", "InProcessCell"]

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ArmSpec:
    """One arm of an `InProcessCell`: its name (unique; the commander's), its robot config (a
    path or a RobotConfig), its start configuration (group order; None: the driver config's),
    and the prefix of its links and joints (None: ``<name>_`` if the planning joints carry it)."""

    name: str
    robot_config: Any
    initial_positions: Optional[Sequence[float]] = None
    prefix: Optional[str] = None


class _Host:
    """The cores' driver host: the MultiRobotSim built robot by robot (``add_robot``, called by
    each InProcessCore), then run in one thread."""

    def __init__(self, cell_obj: Any, name: str) -> None:
        self.cell_obj, self.name = cell_obj, name
        self.sim: Any = None
        self.error: Optional[str] = None
        self.failure_handlers: List[Callable[[str], None]] = []
        self.prefixes: Dict[str, str] = {}     # arm -> link prefix (the world's robot plug-ins use it)
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None

    def add_robot(self, name: str, config: Any, urdf_text: str, urdf_dir: str, listener: Any) -> Any:
        from arm_commander.sim.multi import MultiRobotSim, RobotSpec

        spec = RobotSpec(name, config, urdf_text, urdf_dir, listener, prefix=self.prefixes.get(name, ""))
        if self.sim is None:
            self.sim = MultiRobotSim([spec], cell=self.cell_obj)
        else:
            self.sim.add_robot(spec)
        return self.sim.drivers[name]

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name=f"{self.name}-sim", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            self.sim.run(self._stop.is_set)
        except Exception as exc:  # every arm is gone: every waiting move must learn it
            self.error = f"simulation stopped: {type(exc).__name__}: {exc}"
            _log.exception("in-process cell: the simulation thread failed")
            for handler in self.failure_handlers:
                handler(self.error)

    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def stop(self, timeout: float) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
        if self.sim is not None and not self.alive():
            self.sim.close()


def _prefix_of(arm: ArmSpec, robot_cfg: Any) -> str:
    if arm.prefix is not None:
        return arm.prefix
    joints = list(robot_cfg.joint_names)
    return f"{arm.name}_" if joints and all(j.startswith(f"{arm.name}_") for j in joints) else ""


def _named(exc: Exception, arm: str) -> Exception:
    try:
        return type(exc)(f"arm {arm}: {exc}")
    except Exception:  # noqa: BLE001 - an exception type with another constructor
        return RuntimeError(f"arm {arm}: {type(exc).__name__}: {exc}")


class InProcessCell:
    """Several in-process arms in one simulated world (see the module docstring)."""

    _ids = 0

    def __init__(self, arms: Sequence[ArmSpec], cell: Any = None, cell_arg: str = "", sim_config: Any = None,
                 real_time_factor: Optional[float] = None, shared_workspace: Any = None,
                 ready_timeout: float = 120.0, **core_options: Any) -> None:
        """Build every arm's core on one MultiRobotSim, start the world and wait (up to
        `ready_timeout` s) for every arm's first joint state. `cell`, `cell_arg`, `sim_config`
        and `real_time_factor` as for InProcessCore; `shared_workspace` goes to every core with
        its arm's name; `core_options` (planning_backend, worker_options, planner_options) too.
        Raises ValueError naming a bad arm list; a failing arm's error names the arm; nothing is
        left running then."""
        # long: build, start and wait, with the clean-up of each stage on failure.
        from arm_commander.cell import resolve_cell
        from arm_commander.inprocess.core import InProcessCore, default_paths
        from arm_commander.inprocess.driver_setup import load_sim_config
        from arm_commander.validation.checks import check_name, short_repr

        names = [check_name(getattr(a, "name", None), "arms[].name") for a in arms]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"arms: expected distinct arm names, got {short_repr(names)}")
        InProcessCell._ids += 1
        self.name = f"cell{InProcessCell._ids}"
        cell_obj = resolve_cell(cell, cell_arg)
        base = load_sim_config(sim_config if sim_config is not None else default_paths()["sim_config"])
        if real_time_factor is not None:
            base = base.replace(real_time_factor=float(real_time_factor))
        self.shared_workspace = shared_workspace
        self._host = _Host(cell_obj, self.name)
        self.cores: Dict[str, InProcessCore] = {}
        self._commanders: Dict[str, Any] = {}
        try:
            for arm in arms:
                try:
                    core = self._core(arm, base, cell_obj, shared_workspace, core_options)
                except (ValueError, RuntimeError, OSError) as exc:   # the arm named, the type kept
                    raise _named(exc, arm.name) from exc
                self.cores[arm.name] = core
                self._host.failure_handlers.append(core.executor.fail_all)
            self._host.start()
            deadline = time.monotonic() + ready_timeout
            for name, core in self.cores.items():
                if not core.wait_until_ready(max(0.0, deadline - time.monotonic())):
                    raise RuntimeError(f"arm {name}: not ready within {ready_timeout} s: "
                                       f"{self._host.error or 'no joint state'}")
        except BaseException:
            self.shutdown()
            raise

    def _core(self, arm: ArmSpec, base: Any, cell_obj: Any, shared_workspace: Any, core_options: Any) -> Any:
        """The arm's core on the host, with the driver config prefixed for it."""
        from arm_commander.inprocess.core import InProcessCore
        from arm_commander.planning.setup_assistant import RobotConfig
        from arm_commander.sim.config import JointsConfig
        from arm_commander.sim.multi import prefix_driver_config, urdf_link_names

        robot_cfg = arm.robot_config
        if not isinstance(robot_cfg, RobotConfig):
            robot_cfg = RobotConfig.load(robot_cfg)
        with open(robot_cfg.urdf_path, "r", encoding="utf-8") as fh:
            links = urdf_link_names(fh.read())
        prefix = self._host.prefixes[arm.name] = _prefix_of(arm, robot_cfg)
        config = prefix_driver_config(base, prefix, links)
        if base.joints == JointsConfig() and tuple(config.joints.names) != tuple(robot_cfg.joint_names):
            # The default (UR) joints are not this robot's: the core takes them from its robot
            # config (driver_joints_for), as for a single robot.
            config = config.replace(joints=JointsConfig())
        return InProcessCore(robot_cfg, cell_obj, sim_config=config, hosted=self._host,
                             initial_positions=arm.initial_positions, shared_workspace=shared_workspace,
                             arm_name=arm.name, **core_options)

    @property
    def sim(self) -> Any:
        """The MultiRobotSim (``sim.drivers[name]``: each arm's SimDriver)."""
        return self._host.sim

    def commander(self, name: str) -> Any:
        """The GeneralCommander of arm `name` (one per arm, made on first use)."""
        from arm_commander.api.general_commander import GeneralCommander
        from arm_commander.validation.checks import check_name

        check_name(name, "arm", known=self.cores)
        if name not in self._commanders:
            self._commanders[name] = GeneralCommander(self.cores[name], name=name)
        return self._commanders[name]

    def shutdown(self, timeout: float = 5.0) -> None:
        """Every core (its planning worker), then the world."""
        for core in self.cores.values():
            try:
                core.shutdown(timeout)
            except Exception:  # noqa: BLE001 - the other arms and the world must still close
                _log.exception("in-process cell: shutting a core down failed")
        self._host.stop(timeout)

    def __enter__(self) -> "InProcessCell":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.shutdown()
