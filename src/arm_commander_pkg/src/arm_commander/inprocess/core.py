"""The in-process core: the move group, planning in a worker process, and the PyBullet SimDriver
running in its own thread of this process. No ROS master.

Threads of an :class:`InProcessCore`:

* ``sim``: ``SimDriver.run`` (paced by the real-time factor: 0 = as fast as possible). Its
  listener (:class:`_DriverEvents`) feeds the joint-state buffer and routes goal events to the
  move that owns the goal id (ids are unique per core, so outcomes never cross between moves).
* one ``move-<id>`` thread per move: resolve + plan (in the worker process, cancellable) + time
  parameterization, then ``submit_goal`` and the wait for the goal's outcome. Cancelling a move
  cancels its plan if it is planning and ``cancel_goal`` if it executes; the driver reports the
  cancelled goal only once the arm is at rest, so the handle ends when the arm has stopped.
* one ``servo-<id>`` thread per servo session (see :mod:`.servo`).

The planning scene lives in the move group; the PyBullet world has the cell's real bodies (with
the tank at its *true* pose) but not the objects clients add to the planning scene: those are
planning obstacles only, as in MoveIt. Conversely, :attr:`InProcessCore.sim_driver`'s
``add_box`` / ``remove_body`` put objects into the simulated world only (the planner does not
know them).

Robot agnostic: the arm is the robot config's (setup assistant). When the driver config's
``joints`` section is the default one (the CGRAS UR10's) and the robot is another, the driver's
joints come from the robot config: its planning joints, its ``home`` pose (else ``zero``) as
the start configuration and its acceleration limits; sensors whose frames the robot lacks are
disabled by the driver. Link pairs the robot config found always in contact are not checked
by the driver's protective stop either.
"""
from __future__ import annotations

import dataclasses
import itertools
import logging
import os
import threading
import time
from typing import Any, Dict, Hashable, List, Optional, Sequence, Tuple

import numpy as np

from arm_commander.api.core import CommanderCore, JointStateSample, MoveHandle, MovePhase, MoveResult, SceneObjectInfo
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.api.targets import MoveRequest, ServoRequest, TargetError
from arm_commander.moves.backends import CancelToken
from arm_commander.moves.move_group import MoveGroup, MovePlan
from arm_commander.moves.resolve import MoveError, error_from_exception
from arm_commander.moves.servo import ServoIO, ServoSession
from arm_commander.planning.collision import Box, Cylinder, Mesh, Sphere

# A move ends once every joint is slower than this [rad/s] (the ROS node's rest_velocity) ...
REST_VELOCITY = 1e-3
# ... in a joint state after the driver's result, within this many wall seconds (x 1/rtf if slow).
REST_TIMEOUT = 5.0

__all__ = ["InProcessCore", "default_paths"]

_log = logging.getLogger(__name__)
S, C = GeneralCommanderStates, CommanderErrorCode

_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), *([os.pardir] * 5)))


def default_paths() -> Dict[str, str]:
    """The workspace's robot config and driver config."""
    return {"robot_config": os.path.join(_ROOT, "config", "robots", "ur10_cgras.yaml"),
            "sim_config": os.path.join(_ROOT, "config", "sim_driver.yaml")}


class _Execution:
    """The driver-side state of one submitted goal."""

    def __init__(self) -> None:
        self.accepted = threading.Event()
        self.finished = threading.Event()
        self.rejection: Optional[str] = None
        self.outcome = None
        self.started_time = 0.0


class _DriverEvents:
    """DriverListener of the core (runs in the sim thread: every handler returns at once)."""

    def __init__(self, core: "InProcessCore") -> None:
        self.core = core

    def on_goal_accepted(self, goal_id: Hashable) -> None:
        ex = self.core._executions.get(goal_id)
        if ex is not None:
            ex.started_time = self.core.robot_time()
            ex.accepted.set()

    def on_goal_rejected(self, goal_id: Hashable, code, message: str) -> None:
        ex = self.core._executions.get(goal_id)
        if ex is not None:
            ex.rejection = f"{getattr(code, 'name', code)}: {message}"
            ex.accepted.set()
            ex.finished.set()

    def on_goal_finished(self, outcome) -> None:
        ex = self.core._executions.get(outcome.goal_id)
        if ex is not None:
            ex.outcome = outcome
            ex.accepted.set()
            ex.finished.set()

    def on_goal_feedback(self, goal_id, feedback) -> None:
        pass

    def on_joint_state(self, time_: float, names, measurement) -> None:
        self.core.joint_states.push(JointStateSample(float(time_), tuple(names),
                                                     tuple(float(v) for v in measurement.position),
                                                     tuple(float(v) for v in measurement.velocity)))

    def on_clock(self, time_: float) -> None:
        pass

    def on_range(self, time_: float, distance: float) -> None:
        self.core._range = (time_, distance)

    def on_status(self, time_: float, status) -> None:
        self.core._status = status

    def on_command_status(self, time_: float, accepted: bool, message: str) -> None:
        if not accepted:
            _log.warning("stream command rejected: %s", message)

    def on_log(self, level: str, message: str) -> None:
        # The driver logs every streamed command at info level: keep those to debug.
        getattr(_log, {"warn": "warning", "info": "debug"}.get(level, level), _log.debug)("sim driver: %s", message)


class InProcessCore(CommanderCore):
    """CommanderCore over the planning library and an in-process PyBullet SimDriver."""

    _ids = itertools.count(1)

    def __init__(self, robot_config: Optional[str] = None, cell: Any = None, *, cell_arg: str = "",
                 sim_config: Any = None, real_time_factor: Optional[float] = None,
                 planning_backend: str = "worker", worker_options: Optional[dict] = None,
                 planner_options: Any = None, ready_timeout: float = 120.0,
                 initial_positions: Optional[Sequence[float]] = None) -> None:
        """Build and start everything (the worker process takes a few seconds).

        Args:
            robot_config: robot config YAML (default: config/robots/ur10_cgras.yaml).
            cell: the cell: a CellDescription, a cell description YAML, a ``module:function``
                factory (called with ``cell_arg``), or None for the robot alone.
            sim_config: SimDriverConfig, a mapping, or a YAML path (default:
                config/sim_driver.yaml).
            real_time_factor: overrides the driver config's (0 = as fast as possible).
            planning_backend: "worker" (a planning process) or "local" (the move thread).
            initial_positions: start configuration of the simulated arm (group order).
            ready_timeout: seconds to wait for the first joint state.
        """
        super().__init__()
        from arm_commander.cell import resolve_cell
        from arm_commander.planning.setup_assistant import RobotConfig
        from arm_commander.sim.config import SimDriverConfig
        from arm_commander.sim.driver import SimDriver

        paths = default_paths()
        robot_config = robot_config or paths["robot_config"]
        cell_obj = resolve_cell(cell, cell_arg)
        config = self._sim_config(sim_config if sim_config is not None else paths["sim_config"], SimDriverConfig)
        if real_time_factor is not None:
            config = config.replace(real_time_factor=float(real_time_factor))
        self.core_id = f"inprocess{next(self._ids)}"
        robot_cfg = robot_config if isinstance(robot_config, RobotConfig) else RobotConfig.load(robot_config)
        self.robot_config = robot_cfg
        self.move_group = MoveGroup.from_robot_config(robot_cfg, cell_obj, backend=planning_backend,
                                                      worker_options=worker_options,
                                                      planner_options=planner_options)
        robot = self.move_group.robot
        try:
            config = _driver_joints_for(config, robot_cfg, robot)
        except Exception:
            self.move_group.close()
            raise
        if initial_positions is not None:
            q0 = robot.check_configuration(initial_positions, "initial_positions")
            config = config.replace(joints=dataclasses.replace(config.joints, initial_positions=dict(
                zip(robot.joint_names, (float(v) for v in q0), strict=False))))
        with open(robot.urdf_path, "r", encoding="utf-8") as fh:
            urdf_text = fh.read()
        self.sim_config = config
        self._executions: Dict[str, _Execution] = {}
        self._status = None
        self._range: Optional[Tuple[float, float]] = None
        self._moves = itertools.count(1)
        self._stop = threading.Event()
        self._closed = False
        self._sim_error: Optional[str] = None
        urdf_dir = os.path.dirname(os.path.abspath(robot.urdf_path))
        try:
            self.driver = SimDriver(config, urdf_text, _DriverEvents(self), cell=cell_obj, urdf_dir=urdf_dir)
        except Exception:
            self.move_group.close()
            raise
        self._sim_thread = threading.Thread(target=self._run_sim, name=f"{self.core_id}-sim", daemon=True)
        self._sim_thread.start()
        if not self.wait_until_ready(ready_timeout):
            self.shutdown()
            raise RuntimeError(f"in-process core not ready within {ready_timeout} s: {self._sim_error or 'no joint state'}")

    @staticmethod
    def _sim_config(value, cls):
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            return cls.from_mapping(value, "sim_config")
        import yaml

        with open(value, "r", encoding="utf-8") as fh:
            return cls.from_mapping(yaml.safe_load(fh) or {}, str(value))

    def _run_sim(self) -> None:
        try:
            self.driver.run(self._stop.is_set)
        except Exception as exc:  # the robot is gone: every waiting move must learn it
            self._sim_error = f"simulation stopped: {type(exc).__name__}: {exc}"
            _log.exception("in-process core: the simulation thread failed")
            for ex in list(self._executions.values()):
                ex.rejection = self._sim_error
                ex.accepted.set()
                ex.finished.set()

    # ================================================================== lifecycle
    def wait_until_ready(self, timeout: float) -> bool:
        deadline = time.monotonic() + max(0.0, float(timeout))
        while time.monotonic() < deadline:
            if self.is_ready():
                return True
            self.joint_states.wait_for_sample(-1.0, min(0.1, max(0.0, deadline - time.monotonic())))
        return self.is_ready()

    def is_ready(self) -> bool:
        return (not self._closed and self._sim_thread.is_alive() and self.joint_states.latest() is not None
                and self.move_group.backend.alive)

    def shutdown(self, timeout: float = 5.0) -> None:
        if self._closed:
            return
        self._closed = True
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
        """Leave the driver's PROTECTIVE_STOP (as the teach pendant's reset would): (ok, message)."""
        from concurrent.futures import TimeoutError as FutureTimeout

        try:
            return self.driver.reset().result(timeout)
        except FutureTimeout:
            return False, f"the driver did not answer the reset within {timeout} s"

    # ================================================================== state and frames
    def _q(self) -> np.ndarray:
        s = self.joint_states.latest()
        if s is None:
            raise ValueError("no joint state received yet")
        return np.asarray(s.position, dtype=float)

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
    def add_box(self, name, size, pose, reference_frame=None) -> None:
        self.move_group.add_object(name, _shape(name, Box, tuple(size)), pose, reference_frame, self._q())

    def add_sphere(self, name, radius, pose, reference_frame=None) -> None:
        self.move_group.add_object(name, _shape(name, Sphere, radius), pose, reference_frame, self._q())

    def add_cylinder(self, name, radius, length, pose, reference_frame=None) -> None:
        self.move_group.add_object(name, _shape(name, Cylinder, radius, length), pose, reference_frame, self._q())

    def add_mesh(self, name, path, pose, scale=(1.0, 1.0, 1.0), reference_frame=None) -> None:
        self.move_group.add_object(name, _shape(name, Mesh, path, tuple(scale)), pose, reference_frame, self._q())

    def remove_object(self, name) -> None:
        self.move_group.remove_object(name)

    def clear_objects(self) -> None:
        self.move_group.clear_objects()

    def object_names(self) -> List[str]:
        return self.move_group.object_names()

    def get_object(self, name) -> SceneObjectInfo:
        return self.move_group.get_object(name, self._q())

    def attach_object(self, name, link=None, touch_links=()) -> None:
        self.move_group.attach_object(name, link, tuple(touch_links), self._q())

    def detach_object(self, name) -> None:
        self.move_group.detach_object(name, self._q())

    def attached_object_names(self) -> List[str]:
        return self.move_group.attached_object_names()

    def set_workspace_walls(self, minimum, maximum) -> None:
        self.move_group.set_workspace_walls(minimum, maximum)

    def clear_workspace_walls(self) -> None:
        self.move_group.clear_workspace_walls()

    def workspace_walls(self):
        return self.move_group.workspace_walls()

    # ================================================================== custom frames
    def add_custom_frame(self, name, pose, parent_frame=None) -> None:
        self.move_group.add_custom_frame(name, pose, parent_frame)

    def update_custom_frame(self, name, pose=None, parent_frame=None) -> None:
        self.move_group.update_custom_frame(name, pose, parent_frame)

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
        rid = self._new_id("move")
        token = CancelToken()
        state: Dict[str, Any] = {"goal": None}
        lock = threading.Lock()

        def cancel() -> None:
            token.set()
            with lock:
                goal = state["goal"]
            if goal is not None:
                self.driver.cancel_goal(goal)

        handle = MoveHandle(rid, request, cancel_fn=cancel)
        threading.Thread(target=self._run_move, args=(handle, request, token, state, lock),
                         name=f"move-{rid}", daemon=True).start()
        return handle

    def _run_move(self, handle: MoveHandle, request: MoveRequest, token: CancelToken,
                  state: Dict[str, Any], lock: threading.Lock) -> None:
        t0 = time.perf_counter()

        def finish(st, code, message, moved=False, planning_time=0.0, execution_time=0.0):
            s = self.joint_states.latest()
            handle._finish(MoveResult(st, code, message, planning_time, execution_time, moved,
                                      None if s is None else tuple(s.position)))

        try:
            if not isinstance(request, MoveRequest):
                raise MoveError(C.INVALID_INPUT, f"execute: expected a MoveRequest, got {type(request).__name__}")
            if not self.is_ready():
                raise MoveError(C.NOT_READY, f"the in-process core is not ready ({self._sim_error or 'no robot state'})")
            handle._set_phase(MovePhase.PLANNING)
            plan = self.move_group.plan_move(request, self._q(), token)
        except MoveError as exc:
            st = S.ABORTED if exc.code is C.CANCELLED else S.ERROR
            finish(st, exc.code, exc.message, planning_time=time.perf_counter() - t0)
            return
        except Exception as exc:
            err = error_from_exception(exc)
            _log.exception("move %s failed", handle.request_id)
            finish(S.ERROR, err.code, err.message, planning_time=time.perf_counter() - t0)
            return
        planning_time = plan.planning_time
        self._execute_plan(handle, request, plan, token, state, lock, planning_time, finish)

    def _execute_plan(self, handle, request: MoveRequest, plan: MovePlan, token: CancelToken, state, lock,
                      planning_time: float, finish) -> None:
        from arm_commander.sim.trajectory import JointTolerance, TrajectoryCommand, TrajectoryGoal, TrajectoryPoint

        traj = plan.trajectory
        names = traj.joint_names
        if len(traj) < 2:
            finish(S.SUCCEEDED, C.SUCCESS, "already at the target" + (f" ({plan.message})" if plan.message else ""),
                   planning_time=planning_time)
            return
        points = tuple(TrajectoryPoint(float(t), tuple(map(float, p)), tuple(map(float, v)), tuple(map(float, a)))
                       for t, p, v, a in zip(traj.times, traj.positions, traj.velocities, traj.accelerations, strict=False))
        tol = request.goal_joint_tolerance
        goal = TrajectoryGoal(TrajectoryCommand(tuple(names), points, None),
                              goal_tolerance=tuple(JointTolerance(n, position=tol) for n in names) if tol > 0 else ())
        goal_id = self._new_id("goal")
        ex = _Execution()
        self._executions[goal_id] = ex
        try:
            with lock:
                if token.is_set():
                    finish(S.ABORTED, C.CANCELLED, "cancelled before execution", planning_time=planning_time)
                    return
                state["goal"] = goal_id
                handle._set_phase(MovePhase.EXECUTING)
                self.driver.submit_goal(goal_id, goal)
            start_time = self.robot_time()
            # Wall-clock bound of the wait: generous, as the real-time factor may be below 1.
            rtf = self.sim_config.real_time_factor
            slow = 1.0 / rtf if 0 < rtf < 1 else 1.0
            budget = 30.0 + 3.0 * slow * (traj.duration + self.sim_config.tolerances.goal_time
                                          + self.sim_config.stop.settle_timeout + 2.0)
            if not ex.finished.wait(budget):
                self.driver.cancel_goal(goal_id)
                ex.finished.wait(30.0)
                finish(S.ABORTED, C.TIMEOUT, f"no result from the driver within {budget:.0f} s; goal cancelled",
                       moved=True, planning_time=planning_time)
                return
            elapsed = self.robot_time() - (ex.started_time or start_time)
            if ex.rejection is not None:
                finish(S.ERROR, C.EXECUTION_FAILED, f"the robot refused the trajectory: {ex.rejection}",
                       planning_time=planning_time)
                return
            outcome = ex.outcome
            status = getattr(outcome.status, "name", str(outcome.status))
            # As over ROS: the move ends once a joint state after the driver's result shows every
            # joint below REST_VELOCITY; otherwise that is the (error) result, never a silent success.
            rest_budget = REST_TIMEOUT * slow
            if not self.wait_until_at_rest(rest_budget, REST_VELOCITY):
                s = self.joint_states.latest()
                speed = max(abs(v) for v in s.velocity) if s is not None else float("nan")
                finish(S.ERROR, C.EXECUTION_FAILED,
                       f"the arm did not come to rest within {rest_budget:g} s after the driver's result: "
                       f"joint speed {speed:.3g} rad/s (at rest: below {REST_VELOCITY:g} rad/s) "
                       f"(driver outcome: {status}: {outcome.message})", True, planning_time, elapsed)
                return
            if status == "SUCCEEDED":
                error = self.move_group.goal_error(plan, request, self._q())
                if error:
                    finish(S.ABORTED, C.EXECUTION_FAILED, error, True, planning_time, elapsed)
                    return
                finish(S.SUCCEEDED, C.SUCCESS, plan.message, True, planning_time, elapsed)
            elif status == "PREEMPTED" and token.is_set():
                finish(S.ABORTED, C.CANCELLED, "aborted: the arm was stopped", True, planning_time, elapsed)
            else:
                finish(S.ABORTED, C.EXECUTION_FAILED, f"execution {status.lower()}: {outcome.message}", True,
                       planning_time, elapsed)
        finally:
            self._executions.pop(goal_id, None)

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
            handle._finish(MoveResult(S.ERROR, err.code, err.message))
            return handle
        io = ServoIO(robot=self.move_group.robot, joint_states=self.joint_states,
                     frame_pose=lambda frame, q: self.move_group.frame_pose(frame, None, q),
                     state_problem=self._state_problem, stream=self._stream,
                     wait_until_at_rest=lambda timeout: self.wait_until_at_rest(timeout))
        session = ServoSession(handle, request, io)
        holder["session"] = session
        session.start()
        return handle

    def _state_problem(self, q) -> str:
        validity = self.move_group.state_validity(q)
        return "" if validity.valid else validity.describe()

    def _stream(self, names, positions, velocities, t: float, start_time=None) -> None:
        from arm_commander.sim.trajectory import TrajectoryCommand, TrajectoryPoint

        if positions is None:
            self.driver.stream(TrajectoryCommand(tuple(names), (), None))
            return
        point = TrajectoryPoint(float(t), tuple(map(float, positions)), tuple(map(float, velocities)))
        self.driver.stream(TrajectoryCommand(tuple(names), (point,),
                                             None if start_time is None else float(start_time)))


def _driver_joints_for(config, robot_config, robot):
    """The driver config with the robot's joints (see the module docstring); ValueError when the
    driver config gives its own joints and they are not the planning group's."""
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
    joints = JointsConfig(names=names, initial_positions={n: float(v) for n, v in zip(names, q0, strict=False)},
                          acceleration_limits={n: float(a) for n, a in zip(names, accel, strict=False)})
    return config.replace(joints=joints)


def _shape(name: str, cls, *args):
    from arm_commander.planning.errors import InvalidInputError

    try:
        return cls(*args)
    except InvalidInputError as exc:
        raise InvalidInputError(f"object {name!r}: {exc}") from None
