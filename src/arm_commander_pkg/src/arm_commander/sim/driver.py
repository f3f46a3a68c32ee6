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

import os
import queue
import tempfile
import threading
import traceback
from concurrent.futures import Future
from typing import Callable, Dict, Hashable, Optional, Set, Tuple

import numpy as np

from arm_commander.sim import plugins
from arm_commander.sim.camera import Camera, PinholeModel
from arm_commander.sim.config import CameraConfig, ConfigError, RangeFinderConfig, SimDriverConfig
from arm_commander.sim.contacts import ContactMonitor, describe_contacts
from arm_commander.sim.joint_limits import JointLimits, limits_from_urdf
from arm_commander.sim.listener import CapturedImage, DriverListener, DriverStatus, Feedback
from arm_commander.sim.motion import GoalSpec, GoalStatus, MotionController, Outcome
from arm_commander.sim.pacing import Pacer
from arm_commander.sim.range_finder import RangeFinder
from arm_commander.sim.safety import SafetyMode, SafetyState
from arm_commander.sim.sim_bodies import SimOnlyBodies
from arm_commander.sim.tolerances import resolve_tolerances
from arm_commander.sim.trajectory import ErrorCode, InvalidGoal, TrajectoryCommand, TrajectoryGoal, TrajectoryRejected
from arm_commander.sim.validation import validate_trajectory
from arm_commander.sim.world import JointMeasurement, SimWorld
from arm_commander.validation.checks import finite_float

# The listener's types are part of the driver's interface: importable from here too.
__all__ = ["SimDriver", "DriverListener", "DriverStatus", "Feedback", "CapturedImage"]


class SimDriver(SimOnlyBodies):
    """The simulated robot controller (see the module docstring); its simulated-only bodies are
    `SimOnlyBodies`'s (`add_box`, `remove_body`, `sim_body_names`)."""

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
        self._requests.put(lambda: self._cancel(goal_id))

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
            gtt = finite_float(goal.goal_time_tolerance, "goal_time_tolerance", error=InvalidGoal, non_negative=True)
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

    def _cancel(self, goal_id: Hashable) -> None:
        self.motion.cancel(goal_id, self.time, self.measurement.position, self.measurement.velocity)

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
