"""The in-process core: the move group, planning in a worker process, and the PyBullet SimDriver
running in its own thread of this process. No ROS master.

Threads of an :class:`InProcessCore`:

* ``sim``: ``SimDriver.run`` (paced by the real-time factor: 0 = as fast as possible). Its
  listener (:class:`~.driver_events.DriverEvents`) feeds the joint-state buffer and routes goal
  events to the :class:`~.sim_executor.SimTrajectoryExecutor` (goal ids are unique, so outcomes
  never cross between moves).
* one ``move-<id>`` thread per move, running the shared pipeline
  (:class:`arm_commander.moves.pipeline.MoveRun`): plan (in the worker process, cancellable),
  then execute through the SimDriver. Cancelling a move cancels its plan if it is planning and
  brakes the arm if it executes; the move ends once a joint state shows the arm at rest.
* one ``servo-<id>`` thread per servo session (see :mod:`arm_commander.moves.servo`).

The planning scene lives in the move group; the PyBullet world has the cell's real bodies (at
their *true* poses) but not the objects clients add to the planning scene: those are planning
obstacles only, as in MoveIt. Conversely, :attr:`InProcessCore.sim_driver`'s ``add_box`` /
``remove_body`` put objects into the simulated world only (the planner does not know them).

Robot agnostic: the arm is the robot config's (setup assistant); see
:func:`~.driver_setup.driver_joints_for` for how the driver gets the robot's joints.
"""
from __future__ import annotations

import dataclasses
import itertools
import logging
import os
import threading
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from arm_commander.api.core import CommanderCore, MoveHandle, MoveResult, SceneObjectInfo
from arm_commander.api.poses import TargetError
from arm_commander.api.requests import MoveRequest, ServoRequest
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.inprocess.controller_switch import InProcessControllerSwitch
from arm_commander.inprocess.driver_setup import driver_joints_for, load_sim_config
from arm_commander.inprocess.end_effector import InProcessEndEffector
from arm_commander.inprocess.shared import join_workspace, stream_zone
from arm_commander.inprocess.sim_executor import ExecutionBudget, SimTrajectoryExecutor
from arm_commander.moves.execution import StateSync
from arm_commander.moves.move_group import MoveGroup
from arm_commander.moves.pipeline import MoveContext, start_move
from arm_commander.moves.plan_store import PlanStore
from arm_commander.moves.resolve import MoveError, error_from_exception
from arm_commander.moves.robot_state import reset_sequence
from arm_commander.moves.scene_colours import SceneColours
from arm_commander.moves.servo import ServoIO, ServoSession
from arm_commander.moves.shared_moves import zoned_io
from arm_commander.moves.track import start_tracking
from arm_commander.planning.collision import Box, Cylinder, Mesh, Sphere

# A move ends once every joint is slower than this [rad/s] (the ROS node's rest_velocity) ...
REST_VELOCITY = 1e-3
# ... in a joint state after the driver's result, within this many wall seconds (x 1/rtf if slow).
REST_TIMEOUT = 5.0
# A move plans from a joint state at least as new as its request, waiting this long (x 1/rtf).
STATE_SYNC_TIMEOUT = 5.0

__all__ = ["InProcessCore", "default_paths"]

_log = logging.getLogger(__name__)
S, C = GeneralCommanderStates, CommanderErrorCode

_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), *([os.pardir] * 5)))


def default_paths() -> Dict[str, str]:
    """The workspace's robot config and driver config."""
    return {"robot_config": os.path.join(_ROOT, "config", "robots", "ur10_camera.yaml"),
            "sim_config": os.path.join(_ROOT, "config", "sim_driver.yaml")}


class InProcessCore(InProcessControllerSwitch, InProcessEndEffector, CommanderCore):
    """CommanderCore over the planning library and an in-process PyBullet SimDriver."""

    _ids = itertools.count(1)

    def __init__(self, robot_config: Any = None, cell: Any = None, *, cell_arg: str = "",
                 sim_config: Any = None, real_time_factor: Optional[float] = None,
                 planning_backend: str = "worker", worker_options: Optional[dict] = None,
                 planner_options: Any = None, ready_timeout: float = 120.0,
                 initial_positions: Optional[Sequence[float]] = None, hosted: Any = None,
                 shared_workspace: Any = None, arm_name: Optional[str] = None, workspace_wait: float = 60.0) -> None:
        """Build and start everything (the worker process takes a few seconds).

        Args:
            robot_config: robot config YAML (default: config/robots/ur10_camera.yaml).
            cell: the cell: a CellDescription, a cell description YAML, a ``module:function``
                factory (called with ``cell_arg``), or None for the robot alone.
            sim_config: SimDriverConfig, a mapping, or a YAML path (default:
                config/sim_driver.yaml).
            real_time_factor: overrides the driver config's (0 = as fast as possible).
            planning_backend: "worker" (a planning process) or "local" (the move thread).
            initial_positions: start configuration of the simulated arm (group order).
            ready_timeout: seconds to wait for the first joint state.
            hosted: a driver host (:class:`~.multi.InProcessCell`'s): the robot joins its shared
                world (``hosted.add_robot``); the host runs it and waits for the core to be ready.
            shared_workspace, arm_name, workspace_wait: :func:`~.shared.join_workspace`.
        """
        super().__init__()
        from arm_commander.cell import resolve_cell
        from arm_commander.planning.setup_assistant import RobotConfig

        paths = default_paths()
        robot_config = robot_config or paths["robot_config"]
        cell_obj = resolve_cell(cell, cell_arg)
        config = load_sim_config(sim_config if sim_config is not None else paths["sim_config"])
        if real_time_factor is not None:
            config = config.replace(real_time_factor=float(real_time_factor))
        self.core_id = f"inprocess{next(self._ids)}"
        self.shared_workspace, self.arm_name, self._host = shared_workspace, arm_name, hosted
        robot_cfg = robot_config if isinstance(robot_config, RobotConfig) else RobotConfig.load(robot_config)
        self.robot_config = robot_cfg
        self.colours = SceneColours()   # display colours of objects and walls (rgba=)
        self.move_group = MoveGroup.from_robot_config(robot_cfg, cell_obj, backend=planning_backend,
                                                      worker_options=worker_options,
                                                      planner_options=planner_options)
        self._status = None
        self._range: Optional[Tuple[float, float]] = None
        self._moves = itertools.count(1)
        self._stop = threading.Event()
        self._closed = False
        self._sim_error: Optional[str] = None
        try:
            self.sim_config = config = self._robot_driver_config(config, robot_cfg, initial_positions)
            self.driver = self._start_driver(config, cell_obj, workspace_wait)
        except Exception:
            self.move_group.close()
            raise
        if hosted is not None:
            return
        self._sim_thread = threading.Thread(target=self._run_sim, name=f"{self.core_id}-sim", daemon=True)
        self._sim_thread.start()
        if not self.wait_until_ready(ready_timeout):
            self.shutdown()
            why = self._sim_error or "no joint state"
            raise RuntimeError(f"in-process core not ready within {ready_timeout} s: {why}")

    def _robot_driver_config(self, config, robot_cfg, initial_positions):
        robot = self.move_group.robot
        config = driver_joints_for(config, robot_cfg, robot)
        if initial_positions is not None:
            q0 = robot.check_configuration(initial_positions, "initial_positions")
            config = config.replace(joints=dataclasses.replace(config.joints, initial_positions=dict(
                zip(robot.joint_names, (float(v) for v in q0), strict=True))))
        return config

    def _start_driver(self, config, cell_obj, workspace_wait: float = 60.0):
        """The SimDriver, its listener, the executor and the move context (the sim thread is not
        started yet)."""
        from arm_commander.inprocess.driver_events import DriverEvents
        from arm_commander.sim.driver import SimDriver

        robot = self.move_group.robot
        with open(robot.urdf_path, "r", encoding="utf-8") as fh:
            urdf_text = fh.read()
        events = DriverEvents(self.joint_states, lambda reading: setattr(self, "_range", reading),
                              lambda status: setattr(self, "_status", status))
        urdf_dir = os.path.dirname(os.path.abspath(robot.urdf_path))
        driver = SimDriver(config, urdf_text, events, cell=cell_obj, urdf_dir=urdf_dir) if self._host is None \
            else self._host.add_robot(self.arm_name or self.core_id, config, urdf_text, urdf_dir, events)
        budget = ExecutionBudget(real_time_factor=config.real_time_factor,
                                 margin=config.tolerances.goal_time + config.stop.settle_timeout + 2.0)
        self.robot_state = events.robot_state
        self.executor = events.executor = SimTrajectoryExecutor(driver, self.robot_time, budget,
                                                                name=f"{self.core_id} sim driver",
                                                                robot_state=self.robot_state)
        self.states = StateSync(self.joint_states, "the simulated driver",
                                sync_timeout=STATE_SYNC_TIMEOUT * budget.slow, rest_velocity=REST_VELOCITY,
                                rest_timeout=REST_TIMEOUT * budget.slow)
        self.move_context = MoveContext(self.move_group, self.executor, self.states, self._not_ready,
                                        plans=PlanStore())
        if self.shared_workspace is not None:   # the other arms: obstacles of its plans, its motions reserved
            self.move_context.workspace = join_workspace(self, self.shared_workspace, self.arm_name, workspace_wait)
        self.move_group.frames.clock = self.robot_time   # moving frames are extrapolated to robot time
        return driver

    def _not_ready(self) -> Optional[str]:
        if self.is_ready():
            return None
        error = self._sim_error or (None if self._host is None else self._host.error)
        return f"the in-process core is not ready ({error or 'no robot state'})"

    def _run_sim(self) -> None:
        try:
            self.driver.run(self._stop.is_set)
        except Exception as exc:  # the robot is gone: every waiting move must learn it
            self._sim_error = f"simulation stopped: {type(exc).__name__}: {exc}"
            _log.exception("in-process core: the simulation thread failed")
            self.executor.fail_all(self._sim_error)

    # ================================================================== lifecycle
    def wait_until_ready(self, timeout: float) -> bool:
        deadline = time.monotonic() + max(0.0, float(timeout))
        while time.monotonic() < deadline:
            if self.is_ready():
                return True
            self.joint_states.wait_for_sample(-1.0, min(0.1, max(0.0, deadline - time.monotonic())))
        return self.is_ready()

    def is_ready(self) -> bool:
        sim_alive = self._sim_thread.is_alive() if self._host is None else self._host.alive()
        return (not self._closed and sim_alive and self.joint_states.latest() is not None
                and self.move_group.backend.alive)

    def shutdown(self, timeout: float = 5.0) -> None:
        if self._closed:
            return
        self._closed = True
        if self._host is not None:  # the host stops and closes the shared world
            self.move_group.close()
            return
        self._stop.set()
        self._sim_thread.join(timeout)
        try:
            self.move_group.close()
        finally:
            if not self._sim_thread.is_alive():
                self.driver.close()

    def __enter__(self) -> "InProcessCore":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.shutdown()

    # ================================================================== description
    def joint_names(self) -> Tuple[str, ...]:
        return tuple(self.move_group.robot.joint_names)

    def planning_frame(self) -> str:
        return self.move_group.planning_frame

    def end_effector_link(self) -> str:
        return self.move_group.end_effector_link

    def set_end_effector_link(self, link: str) -> None:
        self.move_group.set_end_effector_link(link)

    def link_names(self) -> Tuple[str, ...]:
        return tuple(self.move_group.robot.link_names)

    def default_scaling(self) -> Tuple[float, float]:
        return self.robot_config.default_velocity_scaling, self.robot_config.default_acceleration_scaling

    def info(self) -> Dict[str, Any]:
        out = {"core": self.core_id, "real_time_factor": self.sim_config.real_time_factor,
               "robot_time": round(self.robot_time(), 3),
               "driver_status": None if self._status is None else f"{self._status.mode.name}: {self._status.message}"}
        out.update(self.move_group.info())
        return out

    @property
    def sim_driver(self):
        """The SimDriver of this core (thread-safe API: ``add_box``, ``remove_body``,
        ``sim_body_names``, ``capture``, ``status``, ...), e.g. to put an object the planner does
        not know into the simulated world."""
        return self.driver

    def range_reading(self) -> Optional[Tuple[float, float]]:
        """The latest (sim time, distance) of the range finder, or None (none yet or no range finder)."""
        return self._range

    def robot_status(self):
        """The driver's latest status (safety mode, message, moving)."""
        return self.driver.status

    def reset_robot(self, timeout: float = 10.0) -> Tuple[bool, str]:
        """Leave a protective stop as on the real robot, through the sim's dashboard:
        unlock_protective_stop, then play if the program stopped (see
        :func:`~arm_commander.moves.robot_state.reset_sequence`): (ok, what was done)."""
        return reset_sequence(self.robot_state, self.driver.dashboard, timeout * self.executor.budget.slow,
                              restore_controllers=lambda _timeout: self._restore_trajectory_controller())

    # ================================================================== state and frames
    def _q(self) -> np.ndarray:
        s = self.joint_states.latest()
        if s is None:
            raise ValueError("no joint state received yet")
        return np.asarray(s.position, dtype=float)

    def _q_or_none(self) -> Optional[np.ndarray]:
        """The latest configuration, None before the first joint state (the workspace-bound
        check of a link-relative frame then uses the zero configuration)."""
        s = self.joint_states.latest()
        return None if s is None else np.asarray(s.position, dtype=float)

    def frame_pose(self, frame: str, reference_frame: Optional[str] = None,
                   joint_positions: Optional[Sequence[float]] = None) -> np.ndarray:
        q = self._q() if joint_positions is None else joint_positions
        return self.move_group.frame_pose(frame, reference_frame, q)

    def has_frame(self, frame: str) -> bool:
        return self.move_group.has_frame(frame)

    def frame_names(self) -> Tuple[str, ...]:
        return self.move_group.frame_names()

    def transform_pose(self, pose, from_frame, to_frame) -> np.ndarray:
        q = self._q()
        src = self.move_group.frame_pose(from_frame or self.planning_frame(), None, q)
        dst = self.move_group.frame_pose(to_frame or self.planning_frame(), None, q)
        return np.linalg.inv(dst) @ src @ np.asarray(pose, dtype=float)

    def forward_kinematics(self, joint_positions, link=None, reference_frame=None) -> np.ndarray:
        return self.move_group.forward_kinematics(joint_positions, link, reference_frame, self._q())

    # ================================================================== scene
    def _add(self, name, shape, pose, reference_frame, rgba) -> None:
        colour = self.colours.check(rgba, f"object {name!r} rgba")   # before anything changes
        self.move_group.add_object(name, shape, pose, reference_frame, self._q())
        self.colours.set_object(name, colour)

    def add_box(self, name, size, pose, reference_frame=None, rgba=None) -> None:
        self._add(name, _shape(name, Box, tuple(size)), pose, reference_frame, rgba)

    def add_sphere(self, name, radius, pose, reference_frame=None, rgba=None) -> None:
        self._add(name, _shape(name, Sphere, radius), pose, reference_frame, rgba)

    def add_cylinder(self, name, radius, length, pose, reference_frame=None, rgba=None) -> None:
        self._add(name, _shape(name, Cylinder, radius, length), pose, reference_frame, rgba)

    def add_mesh(self, name, path, pose, scale=(1.0, 1.0, 1.0), reference_frame=None, rgba=None) -> None:
        self._add(name, _shape(name, Mesh, path, tuple(scale)), pose, reference_frame, rgba)

    def remove_object(self, name) -> None:
        self.move_group.remove_object(name)

    def clear_objects(self) -> None:
        self.move_group.clear_objects()

    def object_names(self) -> List[str]:
        return self.move_group.object_names()

    def get_object(self, name) -> SceneObjectInfo:
        info = self.move_group.get_object(name, self._q())
        return dataclasses.replace(info, rgba=self.colours.object(info.name))

    def attach_object(self, name, link=None, touch_links=()) -> None:
        self.move_group.attach_object(name, link, tuple(touch_links), self._q())

    def detach_object(self, name) -> None:
        self.move_group.detach_object(name, self._q())

    def attached_object_names(self) -> List[str]:
        return self.move_group.attached_object_names()

    def set_workspace_walls(self, minimum, maximum, rgba=None) -> None:
        colour = self.colours.check(rgba, "workspace walls rgba")
        self.move_group.set_workspace_walls(minimum, maximum)
        self.colours.set_walls(colour)

    def clear_workspace_walls(self) -> None:
        self.move_group.clear_workspace_walls()

    def workspace_walls(self):
        return self.move_group.workspace_walls()

    # ================================================================== custom frames
    def add_custom_frame(self, name, pose, parent_frame=None, velocity=None, stamp=None) -> None:
        self.move_group.add_custom_frame(name, pose, parent_frame, self._q_or_none(), velocity=velocity, stamp=stamp)

    def update_custom_frame(self, name, pose=None, parent_frame=None, velocity=None, stamp=None) -> None:
        self.move_group.update_custom_frame(name, pose, parent_frame, self._q_or_none(), velocity=velocity,
                                            stamp=stamp)

    def remove_custom_frame(self, name) -> None:
        self.move_group.remove_custom_frame(name)

    def custom_frame_names(self) -> List[str]:
        return self.move_group.custom_frame_names()

    def custom_frame(self, name) -> Tuple[str, np.ndarray]:
        return self.move_group.custom_frame(name)

    def cell_frame_names(self) -> List[str]:
        return self.move_group.cell_frame_names()

    def set_cell_frame_pose(self, name, pose, reference_frame=None) -> None:
        self.move_group.set_cell_frame_pose(name, pose, reference_frame, self._q())

    # ================================================================== named poses
    def named_pose_names(self) -> List[str]:
        return self.move_group.named_poses.names()

    def named_pose(self, name) -> Dict[str, float]:
        return self.move_group.named_poses.get(name)

    def add_named_pose(self, name, joint_values) -> None:
        self.move_group.named_poses.add(name, joint_values)

    def remove_named_pose(self, name) -> None:
        self.move_group.named_poses.remove(name)

    def save_named_poses(self, path) -> None:
        self.move_group.named_poses.save(path)

    def load_named_poses(self, path, replace=False) -> List[str]:
        return self.move_group.named_poses.load(path, replace)

    # ================================================================== moves
    def _new_id(self, what: str) -> str:
        return f"{self.core_id}-{what}{next(self._moves)}"

    def execute(self, request: MoveRequest) -> MoveHandle:
        return start_move(self.move_context, request, self.robot_time(), self._new_id("move"))

    def plans_ahead(self) -> bool:
        # a shared workspace refuses plan-only runs (moves/pipeline.py): do not offer them there
        return self.move_context.plans is not None and self.move_context.workspace is None

    def plan_ahead(self, request: MoveRequest, start_state: Optional[Sequence[float]] = None) -> MoveHandle:
        return start_move(self.move_context, request, self.robot_time(), self._new_id("plan"), plan_only=True,
                          start_state=start_state)

    # ================================================================== servo
    def servo(self, request: ServoRequest) -> MoveHandle:
        rid = self._new_id("servo")
        holder: Dict[str, ServoSession] = {}

        def cancel() -> None:
            holder["session"].cancel()

        def twist(values) -> None:
            holder["session"].update_twist(values)

        handle = MoveHandle(rid, request, cancel_fn=cancel, twist_fn=twist)
        try:
            if not isinstance(request, ServoRequest):
                raise TargetError(f"servo: expected a ServoRequest, got {type(request).__name__}")
            request.validated()
            link = request.link or self.end_effector_link()
            if link not in self.link_names():
                raise MoveError(C.UNKNOWN_NAME, f"servo: unknown link {link!r}")
            if request.frame is not None and not self.has_frame(request.frame):
                raise MoveError(C.UNKNOWN_NAME, f"servo: unknown frame {request.frame!r}")
            request = request if request.link else dataclasses.replace(request, link=link)
        except (MoveError, TargetError, ValueError) as exc:
            err = error_from_exception(exc)
            handle._finish(MoveResult(err.code.failure_state, err.code, err.message))
            return handle
        session = ServoSession(handle, request, self._servo_io())
        holder["session"] = session
        session.start()
        return handle

    def _servo_io(self) -> ServoIO:
        io = ServoIO(robot=self.move_group.robot, joint_states=self.joint_states,
                     frame_pose=lambda frame, q: self.move_group.frame_pose(frame, None, q),
                     state_problem=self._state_problem, stream=self._stream,
                     wait_until_at_rest=lambda timeout: self.wait_until_at_rest(timeout),
                     prepare=lambda: self._switch(velocity=True),
                     release=lambda: self._switch(velocity=False),
                     robot_stopped=self.robot_state.blocking_reason)
        return zoned_io(io, stream_zone(self.move_context))

    def track(self, request):
        """A tracking session (:mod:`arm_commander.moves.track`) through the sim's velocity controller."""
        return start_tracking(self._new_id("track"), request, self.move_group, self._servo_io())

    def _state_problem(self, q) -> str:
        validity = self.move_group.state_validity(q)
        return "" if validity.valid else validity.describe()

    def _stream(self, names, positions, velocities, t: float, start_time=None) -> None:
        """Joint velocities to the sim's velocity controller (zeros brake), as on the real driver."""
        values = [0.0] * len(names) if positions is None else [float(v) for v in velocities]
        ok, message = self.driver.velocity_command(values)
        if not ok:
            _log.warning("servo: velocity command refused: %s", message)

    @classmethod
    def for_robot(cls, robot_name: str, *, robot_config_dirs: Optional[Sequence[str]] = None,
                  **options: Any) -> "InProcessCore":
        """An in-process core of the robot config named ``robot_name`` (a config file's name, its
        robot_name or one of its moveit_group_names: :mod:`arm_commander.planning.robot_registry`)."""
        from arm_commander.planning.robot_registry import find_robot_config

        return cls(find_robot_config(robot_name, robot_config_dirs), **options)


def _shape(name: str, cls, *args):
    from arm_commander.planning.errors import InvalidInputError

    try:
        return cls(*args)
    except InvalidInputError as exc:
        raise InvalidInputError(f"object {name!r}: {exc}") from None
