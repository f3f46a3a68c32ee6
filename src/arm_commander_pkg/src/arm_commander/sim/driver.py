"""`SimDriver`: the fixed-step simulation loop of the UR10 driver, without ROS.

The loop owns simulated time. Each step it runs the requests queued by other threads
(goals, cancels, streamed commands, stop / e-stop / reset, camera captures), drives the joint
motors towards the reference, steps the physics by exactly one `physics_dt`, measures the
joints, checks for contacts (protective stop) and tolerances, and emits what is due to a
`DriverListener`: joint states every 1/joint_state_rate s, the clock, range readings,
goal feedback and results, and the safety status.

Every public method except `step`, `run` and `run_for` is thread-safe and never blocks: it
queues the request for the next step. `reset()`, `capture()`, `add_box()` and `remove_body()`
return a Future.

Simulated-only bodies (`add_box` / `remove_body`): objects in the PyBullet world that the
planner does not know (an unexpected obstacle for the range finder, or to collide with). They
are named; contacts with them cause a protective stop naming them like the cell's bodies.

Sensors: the range finder and the camera are attached to robot links (`range_finder.frame`,
`camera.frame`). An empty frame disables the sensor; so does a robot without the *default*
frame (a robot without the camera-carrying end effector), with a log message. A non-default frame the robot
lacks is a ConfigError naming it.

    driver = SimDriver(config, urdf_text, listener, cell=load_cell_description("config/my_cell.yaml"))
    driver.submit_goal("g1", TrajectoryGoal(trajectory))
    driver.run_for(3.0)          # or driver.run(should_stop) paced by the real-time factor
"""
from __future__ import annotations

import math
import os
import queue
import re
import tempfile
import threading
import traceback
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Callable, Dict, Hashable, Optional, Set, Tuple

import numpy as np

from arm_commander.sim import plugins
from arm_commander.sim.camera import Camera, PinholeModel
from arm_commander.sim.config import CameraConfig, ConfigError, RangeFinderConfig, SimDriverConfig
from arm_commander.sim.contacts import ContactMonitor, describe_contacts
from arm_commander.sim.interpolation import State
from arm_commander.sim.joint_limits import JointLimits, limits_from_urdf
from arm_commander.sim.motion import GoalSpec, GoalStatus, MotionController, Outcome
from arm_commander.sim.pacing import Pacer
from arm_commander.sim.range_finder import RangeFinder
from arm_commander.sim.safety import SafetyMode, SafetyState
from arm_commander.sim.tolerances import resolve_tolerances
from arm_commander.sim.trajectory import ErrorCode, TrajectoryCommand, TrajectoryGoal, TrajectoryRejected
from arm_commander.sim.validation import validate_trajectory
from arm_commander.sim.world import JointMeasurement, SimWorld


@dataclass(frozen=True)
class Feedback:
    """Desired, measured and error state of the joints during a goal (sim time `time`)."""

    time: float
    time_from_start: float
    joint_names: Tuple[str, ...]
    desired: State
    actual_position: np.ndarray
    actual_velocity: np.ndarray


@dataclass(frozen=True)
class DriverStatus:
    """What the status topic reports."""

    mode: SafetyMode
    message: str
    moving: bool


@dataclass(frozen=True)
class CapturedImage:
    """One rendered frame: RGB (height, width, 3) uint8 at sim time `time`."""

    time: float
    rgb: np.ndarray
    model: PinholeModel
    frame: str


class DriverListener:
    """Receives the driver's output, from the simulation thread. Override what you need;
    handlers must return quickly (they run inside the physics loop)."""

    def on_goal_accepted(self, goal_id: Hashable) -> None: ...
    def on_goal_rejected(self, goal_id: Hashable, code: ErrorCode, message: str) -> None: ...
    def on_goal_finished(self, outcome: Outcome) -> None: ...
    def on_goal_feedback(self, goal_id: Hashable, feedback: Feedback) -> None: ...
    def on_joint_state(self, time: float, names: Tuple[str, ...], measurement: JointMeasurement) -> None: ...
    def on_clock(self, time: float) -> None: ...
    def on_range(self, time: float, distance: float) -> None: ...
    def on_status(self, time: float, status: DriverStatus) -> None: ...
    def on_command_status(self, time: float, accepted: bool, message: str) -> None: ...
    def on_log(self, level: str, message: str) -> None: ...


class SimDriver:
    """The simulated robot controller (see the module docstring)."""

    def __init__(self, config: SimDriverConfig, urdf_text: str, listener: Optional[DriverListener] = None,
                 cell=None, package_resolver: Optional[Callable[[str], str]] = None,
                 add_bodies: Optional[Callable[[SimWorld], None]] = None, urdf_dir: Optional[str] = None):
        """Build the world: robot from `urdf_text`, the cell from `cell` (an
        arm_commander.cell.CellDescription, or None for the robot alone; its sim plug-ins and
        those of `config.sim_plugins` are loaded and run), then `add_bodies(world)`
        (extra named bodies, e.g. for tests). `urdf_dir`: directory that relative mesh paths of
        the URDF are relative to. Raises ConfigError / RobotDescriptionError naming the problem,
        including an initial configuration outside the limits or in contact."""
        self.config = config
        self.listener = listener or DriverListener()
        # Simulated-only bodies: name -> PyBullet id (sim thread), and the names taken or being
        # added/removed (any thread, under the lock) so that names are checked when called.
        self._sim_bodies: Dict[str, int] = {}
        self._body_names_lock = threading.Lock()
        self._reserved_body_names: Set[str] = set()
        self._removing: Set[str] = set()
        names = config.joints.names
        self.limits: JointLimits = limits_from_urdf(urdf_text, names, config.joints.acceleration_limits)
        q0 = np.array([config.joints.initial_positions[n] for n in names])
        for j, n in enumerate(names):
            if not self.limits.lower[j] <= q0[j] <= self.limits.upper[j]:
                raise ConfigError(f"joints.initial_positions.{n}: {q0[j]} rad is outside the joint's limits "
                                  f"[{self.limits.lower[j]}, {self.limits.upper[j]}]")
        self.world = SimWorld(urdf_text, names, config.physics_dt, config.gravity, gui=config.gui,
                              package_resolver=package_resolver,
                              self_collision=config.safety.check_self_collision, urdf_dir=urdf_dir)
        try:
            self._build_world(cell, add_bodies, q0)
        except Exception:
            self.world.close()
            raise
        self.motion = MotionController(self.limits, config.tolerances, config.stop, q0)
        self.safety = SafetyState()
        self.pacer = Pacer(config.real_time_factor)
        self.time = 0.0
        self.steps = 0
        self._requests: "queue.SimpleQueue[Callable[[], None]]" = queue.SimpleQueue()
        self._joint_state_steps = config.steps_per(config.joint_state_rate)
        self._clock_steps = config.steps_per(config.clock_rate)
        self._feedback_steps = config.steps_per(config.feedback_rate)
        self._range_steps = max(1, int(round(config.physics_rate / config.range_finder.rate)))
        self._status_steps = max(1, int(round(config.physics_rate / config.status_rate)))
        self._last_status: Optional[DriverStatus] = None
        self._goal_start = 0.0
        self.measurement = self.world.measure()

    def _build_world(self, cell, add_bodies, q0) -> None:
        config, world = self.config, self.world
        self.cell_bodies = None
        if cell is not None:
            from arm_commander.sim.cell_bodies import build_cell  # the cell's bodies are another module's business
            mesh_dir = config.texture_dir or os.path.join(tempfile.gettempdir(), "arm_commander_cell_meshes")
            bodies = self.cell_bodies = build_cell(world.client_id, cell, mesh_dir,
                                                   use_true_pose=config.use_true_cell_pose)
            for name, body_id in bodies.bodies.items():
                world.add_body_name(body_id, name)
        specs = (tuple(cell.sim_plugins) if cell is not None else ()) + tuple(config.sim_plugins)
        self.plugins = plugins.load_plugins(specs, cell)
        plugins.after_world_built(self.plugins, world, self.cell_bodies)
        if add_bodies is not None:
            add_bodies(world)
        world.reset_joints(q0)
        world.command(q0, np.zeros(len(q0)), config.control.position_gain, config.control.velocity_gain)
        safety = config.safety
        self.contacts = ContactMonitor(world, safety.contact_distance, safety.allowed_contacts,
                                       safety.check_self_collision, safety.reset_depth_margin)
        world.client.performCollisionDetection()
        touching = self.contacts.current_contacts()
        if touching:
            raise ConfigError(f"joints.initial_positions: the arm starts in contact: {describe_contacts(touching)}")
        rf = config.range_finder
        self.range_finder: Optional[RangeFinder] = None
        if self._sensor_frame("range_finder", rf.frame, RangeFinderConfig.frame):
            self.range_finder = RangeFinder(world, rf.frame, rf.min_range, rf.max_range)
        cam = config.camera
        self.camera: Optional[Camera] = None
        if self._sensor_frame("camera", cam.frame, CameraConfig.frame):
            self.camera = Camera(world, cam.frame, PinholeModel(cam.width, cam.height, cam.vertical_fov_deg,
                                                                cam.near, cam.far),
                                 plugins.image_hooks(self.plugins))
        with self._body_names_lock:
            self._reserved_body_names.update(world.body_names.values())

    def _sensor_frame(self, sensor: str, frame: str, default: str) -> bool:
        """Whether the sensor is enabled (see the module docstring)."""
        if not frame:
            return False
        if frame in self.world.link_index:
            return True
        if frame == default:
            self.listener.on_log("info", f"{sensor} disabled: the robot has no link {frame!r} "
                                         f"(set {sensor}.frame to one of its links to enable it)")
            return False
        raise ConfigError(f"{sensor}.frame: the robot has no link {frame!r} (links: "
                          f"{', '.join(sorted(self.world.link_index))}; \"\" disables the {sensor})")

    # ------------------------------------------------------------------ thread-safe requests

    def submit_goal(self, goal_id: Hashable, goal: TrajectoryGoal) -> None:
        """Validate and start a trajectory goal at the next step; the listener hears
        on_goal_accepted or on_goal_rejected, later on_goal_finished."""
        self._requests.put(lambda: self._start_goal(goal_id, goal))

    def cancel_goal(self, goal_id: Hashable) -> None:
        """Brake goal `goal_id` to rest and report it PREEMPTED (ignored if it is not active)."""
        self._requests.put(lambda: self.motion.cancel(goal_id, self.time, self.measurement.position,
                                                      self.measurement.velocity))

    def stream(self, command: TrajectoryCommand) -> None:
        """Replace the motion in progress by `command` (the streaming command input); an empty
        command brakes to rest. The listener hears on_command_status."""
        self._requests.put(lambda: self._start_stream(command))

    def request_stop(self, reason: str = "stopped by the stop service") -> None:
        """Brake hard, abort the goal, refuse motion until reset (PROTECTIVE_STOP)."""
        self._requests.put(lambda: self._safety_stop(SafetyMode.PROTECTIVE_STOP, reason))

    def set_estop(self, engaged: bool) -> None:
        """E-stop input: True brakes hard and latches ESTOP; False allows a reset."""
        self._requests.put(lambda: self._apply_estop(bool(engaged)))

    def reset(self) -> "Future[Tuple[bool, str]]":
        """Leave PROTECTIVE_STOP / ESTOP (not while the e-stop is engaged): (success, message)."""
        future: Future = Future()
        self._requests.put(lambda: self._reset(future))
        return future

    def capture(self) -> "Future[CapturedImage]":
        """Render one camera frame at the next step (the Future fails if there is no camera)."""
        future: Future = Future()
        if self.camera is None:
            future.set_exception(RuntimeError(f"no camera: camera.frame {self.config.camera.frame!r} "
                                              "is empty or not a link of the robot"))
            return future

        def render():
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(CapturedImage(self.time, self.camera.render(), self.camera.model,
                                                    self.camera.frame))
                except Exception as exc:
                    future.set_exception(exc)
        self._requests.put(render)
        return future

    def add_box(self, name: str, size, pose, rgba=(0.9, 0.3, 0.1, 1.0)) -> "Future[int]":
        """Add a static box of `size` (x, y, z; m) at `pose` (4x4 world transform of its centre)
        to the simulated world only, at the next step; the Future gives its PyBullet id.

        Raises ValueError naming the value for a bad or taken name, size, pose or colour. The
        arm touching the box causes a protective stop naming `name`."""
        name = _check_body_name(name)
        size = _check_vector("size", size, 3, positive=True)
        rgba = _check_vector("rgba", rgba, 4)
        if not all(0.0 <= c <= 1.0 for c in rgba):
            raise ValueError(f"add_box {name!r}: rgba {list(rgba)} must be in [0, 1]")
        position, quaternion = _check_pose(pose, name)
        with self._body_names_lock:
            if name in self._reserved_body_names:
                raise ValueError(f"add_box: a body named {name!r} already exists")
            self._reserved_body_names.add(name)
        future: Future = Future()

        def make():
            if not future.set_running_or_notify_cancel():
                with self._body_names_lock:
                    self._reserved_body_names.discard(name)
                return
            try:
                c = self.world.client
                half = [s / 2.0 for s in size]
                shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
                visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba))
                body = c.createMultiBody(0.0, shape, visual, list(position), list(quaternion))
                self.world.add_body_name(body, name)
                self._sim_bodies[name] = body
            except Exception as exc:
                with self._body_names_lock:
                    self._reserved_body_names.discard(name)
                future.set_exception(exc)
                return
            self.listener.on_log("info", f"simulated-only box {name!r} added (size {list(size)} m)")
            future.set_result(body)
        self._requests.put(make)
        return future

    def remove_body(self, name: str) -> "Future[None]":
        """Remove a body added by `add_box`, at the next step. Raises ValueError naming `name`
        if no such simulated-only body exists (or it is already being removed); the cell's
        bodies cannot be removed."""
        name = _check_body_name(name)
        with self._body_names_lock:
            if name not in self._reserved_body_names or name in self._removing:
                raise ValueError(f"remove_body: no simulated-only body named {name!r} "
                                 f"(added: {sorted(self._reserved_body_names - self._cell_body_names())})")
            if name in self._cell_body_names():
                raise ValueError(f"remove_body: {name!r} is a body of the cell, not a simulated-only body")
            self._removing.add(name)
        future: Future = Future()

        def remove():
            try:
                body = self._sim_bodies.pop(name, None)
                if body is None:  # still being added: queued before us, so this cannot happen
                    raise ValueError(f"remove_body: no simulated-only body named {name!r}")
                self.world.client.removeBody(body)
                self.world.body_names.pop(body, None)
            except Exception as exc:
                with self._body_names_lock:
                    self._removing.discard(name)
                if future.set_running_or_notify_cancel():
                    future.set_exception(exc)
                return
            with self._body_names_lock:
                self._removing.discard(name)
                self._reserved_body_names.discard(name)
            self.listener.on_log("info", f"simulated-only body {name!r} removed")
            if future.set_running_or_notify_cancel():
                future.set_result(None)
        self._requests.put(remove)
        return future

    def sim_body_names(self) -> Tuple[str, ...]:
        """Names of the simulated-only bodies added (or being added) and not removed."""
        with self._body_names_lock:
            return tuple(sorted(self._reserved_body_names - self._cell_body_names()))

    def _cell_body_names(self) -> Set[str]:
        return set() if self.cell_bodies is None else set(self.cell_bodies.bodies)

    @property
    def status(self) -> DriverStatus:
        """Safety mode, its reason and whether the arm is moving (read from any thread)."""
        s = self.safety
        return DriverStatus(s.mode, s.message, self.motion.moving)

    # ------------------------------------------------------------------ the loop

    def step(self) -> None:
        """Run queued requests, then advance the simulation by one physics step."""
        self._run_requests()
        cfg = self.config
        t0 = self.time
        q_cmd, _, _ = self.motion.desired(t0)
        _, v_cmd, _ = self.motion.desired(t0 + cfg.physics_dt)
        self.world.command(q_cmd, v_cmd, cfg.control.position_gain, cfg.control.velocity_gain)
        self.world.step()
        self.steps += 1
        self.time = self.steps * cfg.physics_dt  # no drift from summing dt
        m = self.measurement = self.world.measure()
        contacts = self.contacts.check()
        if contacts and self.safety.mode is SafetyMode.NORMAL:
            self._safety_stop(SafetyMode.PROTECTIVE_STOP, "contact: " + describe_contacts(contacts))
        for outcome in self.motion.update(self.time, m.position, m.velocity):
            self._emit_outcome(outcome)
        self._publish_due(m)

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Step until should_stop() is true, paced by the real-time factor."""
        self.pacer.anchor(self.time)
        while not should_stop():
            self.step()
            self.pacer.wait_until(self.time)

    def run_for(self, duration: float) -> None:
        """Step (unpaced) for `duration` seconds of sim time; for tests and tools."""
        end_step = self.steps + int(round(duration / self.config.physics_dt))
        while self.steps < end_step:
            self.step()

    def close(self) -> None:
        """Release the PyBullet client."""
        self.world.close()

    # ------------------------------------------------------------------ sim-thread handlers

    def _run_requests(self) -> None:
        while True:
            try:
                request = self._requests.get_nowait()
            except queue.Empty:
                return
            try:
                request()
            except Exception:  # a bad request must not stop the physics
                self.listener.on_log("error", "driver request failed:\n" + traceback.format_exc())

    def _start_goal(self, goal_id: Hashable, goal: TrajectoryGoal) -> None:
        try:
            if not self.safety.accepts_motion:
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL, "goal refused: " + self.safety.refusal())
            tol = self.config.tolerances
            names = self.limits.names
            valid = validate_trajectory(goal.trajectory, self.limits, self.time)
            path = resolve_tolerances(goal.path_tolerance, names, tol.path_position, tol.path_velocity,
                                      "path_tolerance")
            final = resolve_tolerances(goal.goal_tolerance, names, tol.goal_position, tol.goal_velocity,
                                       "goal_tolerance")
            gtt = goal.goal_time_tolerance
            if not math.isfinite(gtt) or gtt < 0:
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL, f"goal_time_tolerance {gtt} s must be >= 0")
            reference = self.motion.plan(self.time, valid, self.measurement.position)
        except TrajectoryRejected as exc:
            self.listener.on_goal_rejected(goal_id, exc.code, exc.message)
            return
        except Exception as exc:
            self.listener.on_goal_rejected(goal_id, ErrorCode.INVALID_GOAL, f"internal error: {exc!r}")
            self.listener.on_log("error", "goal validation failed:\n" + traceback.format_exc())
            return
        self.listener.on_goal_accepted(goal_id)
        spec = GoalSpec(goal_id, path, final, gtt if gtt > 0 else tol.goal_time)
        self._goal_start = valid.start_time
        for outcome in self.motion.start(self.time, reference, spec, f"preempted by a new goal ({goal_id})"):
            self._emit_outcome(outcome)
        self._publish_status(force=True)

    def _start_stream(self, command: TrajectoryCommand) -> None:
        topic = self.config.topics.command
        if not self.safety.accepts_motion:
            self._command_status(False, f"command rejected: {self.safety.refusal()}")
            return
        if not command.points:
            self.motion.stop(self.time, self.measurement.position, self.measurement.velocity,
                             self.config.stop.cancel_deceleration_scale, GoalStatus.PREEMPTED,
                             ErrorCode.SUCCESSFUL, f"stopped by an empty command on {topic}")
            self._command_status(True, "empty command: stopping")
            self._publish_status(force=True)
            return
        try:
            valid = validate_trajectory(command, self.limits, self.time)
            reference = self.motion.plan(self.time, valid, self.measurement.position)
        except TrajectoryRejected as exc:
            self._command_status(False, f"command rejected ({exc.code.name}): {exc.message}")
            return
        for outcome in self.motion.start(self.time, reference, None, f"preempted by a command on {topic}"):
            self._emit_outcome(outcome)
        self._command_status(True, f"command accepted: {len(valid.times)} point(s) until "
                                   f"t = {valid.end_time:.3f} s")
        self._publish_status(force=True)

    def _safety_stop(self, mode: SafetyMode, reason: str) -> None:
        changed = self.safety.protective_stop(reason) if mode is SafetyMode.PROTECTIVE_STOP \
            else self.safety.set_estop(True, reason)
        m = self.measurement
        self.motion.stop(self.time, m.position, m.velocity, self.config.stop.hard_deceleration_scale,
                         GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED, f"{mode.name}: {reason}")
        if changed:
            self.listener.on_log("warn", f"{mode.name}: {reason}")
        self._publish_status(force=True)

    def _apply_estop(self, engaged: bool) -> None:
        if engaged:
            if not self.safety.estop_engaged:
                self._safety_stop(SafetyMode.ESTOP, "e-stop engaged")
        elif self.safety.estop_engaged:
            self.safety.set_estop(False)
            self.listener.on_log("info", "e-stop released; call the reset service to resume")
            self._publish_status(force=True)

    def _reset(self, future: Future) -> None:
        if not future.set_running_or_notify_cancel():
            return
        ok, message = self.safety.reset()
        if ok and not self.motion.moving:
            touching = self.contacts.tolerate_current()
            # Hold where the arm is, not where it was pushed towards.
            for outcome in self.motion.hold(self.measurement.position):
                self._emit_outcome(outcome)
            if touching:
                message += (f"; still touching ({describe_contacts(touching)}): tolerated while the arm "
                            "moves away")
        elif ok:
            self.contacts.tolerate_current()
        if ok:
            self.listener.on_log("info", message)
        future.set_result((ok, message))
        self._publish_status(force=True)

    # ------------------------------------------------------------------ output

    def _emit_outcome(self, outcome: Outcome) -> None:
        self.listener.on_goal_finished(outcome)
        self._publish_status(force=True)

    def _command_status(self, accepted: bool, message: str) -> None:
        self.listener.on_command_status(self.time, accepted, message)
        self.listener.on_log("info" if accepted else "error", message)

    def _publish_status(self, force: bool = False) -> None:
        """Status on change, when forced, and every 1/status_rate s."""
        status = self.status
        if force or status != self._last_status or self.steps % self._status_steps == 0:
            self._last_status = status
            self.listener.on_status(self.time, status)

    def _publish_due(self, m: JointMeasurement) -> None:
        steps, listener = self.steps, self.listener
        if steps % self._clock_steps == 0:
            listener.on_clock(self.time)
        if steps % self._joint_state_steps == 0:
            listener.on_joint_state(self.time, self.limits.names, m)
        if self.range_finder is not None and steps % self._range_steps == 0:
            listener.on_range(self.time, self.range_finder.measure())
        goal = self.motion.active_goal_id
        if goal is not None and steps % self._feedback_steps == 0:
            listener.on_goal_feedback(goal, Feedback(self.time, self.time - self._goal_start, self.limits.names,
                                                     self.motion.desired(self.time), m.position, m.velocity))
        self._publish_status()


# ---------------------------------------------------------------------- argument checks

_BODY_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-/]*$")


def _check_body_name(name) -> str:
    if not isinstance(name, str) or not _BODY_NAME.match(name):
        raise ValueError(f"body name {name!r}: expected a non-empty string of letters, digits, '_', '-', '.', '/'")
    return name


def _check_vector(what: str, value, n: int, positive: bool = False) -> Tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} {value!r}: expected {n} numbers") from None
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{what} {value!r}: expected {n} finite numbers")
    if positive and not all(v > 0 for v in out):
        raise ValueError(f"{what} {value!r}: every value must be > 0")
    return out


def _check_pose(pose, name: str) -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
    """(position, quaternion xyzw) of a 4x4 homogeneous transform."""
    try:
        T = np.asarray(pose, dtype=float)
    except (TypeError, ValueError):
        T = None
    if T is None or T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"pose of {name!r}: expected a 4x4 homogeneous transform, got {pose!r}")
    R = T[:3, :3]
    if not np.allclose(T[3], (0, 0, 0, 1)) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) \
            or np.linalg.det(R) <= 0:
        raise ValueError(f"pose of {name!r}: not a rigid transform (rotation not orthonormal or last row "
                         f"not 0 0 0 1): {T.tolist()}")
    # Quaternion (x, y, z, w) from the rotation matrix (Shepperd's method).
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0, R[1, 0] - R[0, 1])
    q = np.array([x, y, z, w])
    q /= np.linalg.norm(q)
    return tuple(float(v) for v in T[:3, 3]), tuple(float(v) for v in q)
