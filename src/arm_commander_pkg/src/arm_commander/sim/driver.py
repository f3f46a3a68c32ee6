"""`SimDriver`: the fixed-step simulation loop of the UR10 driver, without ROS.

The loop owns simulated time. Each step it runs the requests queued by other threads
(goals, cancels, streamed commands, stop / e-stop / reset, camera captures), drives the joint
motors towards the reference, steps the physics by exactly one `physics_dt`, measures the
joints, checks for contacts (protective stop) and tolerances, and emits what is due to a
`DriverListener`: joint states every 1/joint_state_rate s, the clock, range readings,
goal feedback and results, and the safety status. `step_before_physics` and
`step_after_physics` are the two halves around the physics step;
`arm_commander.sim.multi.MultiRobotSim` runs them for several robots in one world.

Every public method except `step`, `run` and `run_for` is thread-safe and never blocks: it
queues the request for the next step. `reset()`, `capture()`, `capture_camera(name)` (a fixed
camera of the cell), `add_box()` and `remove_body()` return a Future. Plug-ins' `before_step`
hooks run each step before the physics, with the I/O under the state lock.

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

import queue
import threading
import traceback
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any, Callable, Dict, Hashable, List, Optional, Set, Tuple

import numpy as np

from arm_commander.sim.captures import CameraCaptures
from arm_commander.sim.config import ConfigError, SimDriverConfig
from arm_commander.sim.contacts import Contact, ContactMonitor, describe_contacts
from arm_commander.sim.controllers import ControllerManager
from arm_commander.sim.driver_build import HostedIn, build_world
from arm_commander.sim.io import IOState
from arm_commander.sim.joint_limits import JointLimits, limits_from_urdf
from arm_commander.sim.listener import CapturedImage, DriverListener, DriverStatus, Feedback
from arm_commander.sim.lockstep import VelocityLockstep
from arm_commander.sim.motion import GoalSpec, GoalStatus, MotionController, MotionMode, Outcome
from arm_commander.sim.pacing import ClockGate, Pacer
from arm_commander.sim.prepared import PreparedTrajectory, prepare_trajectory
from arm_commander.sim.range_finder import RangeFinder
from arm_commander.sim.robot_modes import RobotMode, RobotModes, URSafetyMode
from arm_commander.sim.safety import SafetyMode
from arm_commander.sim.sim_bodies import SimOnlyBodies
from arm_commander.sim.speed_scaling import SpeedScaling
from arm_commander.sim.tolerances import Tolerances, resolve_tolerances
from arm_commander.sim.trajectory import ErrorCode, InvalidGoal, TrajectoryCommand, TrajectoryGoal, TrajectoryRejected
from arm_commander.sim.ur_controller import RobotState, URController
from arm_commander.sim.validation import MAX_JOINT_NAMES, ValidTrajectory, in_sim_time
from arm_commander.sim.velocity_control import VelocityIntegrator
from arm_commander.sim.world import JointMeasurement, SimWorld
from arm_commander.validation.checks import finite_float, short_repr

# The listener's types are part of the driver's interface: importable from here too.
__all__ = ["SimDriver", "DriverListener", "DriverStatus", "Feedback", "CapturedImage", "PreparedGoal"]


@dataclass(frozen=True)
class PreparedGoal:
    """A trajectory goal checked and interpolated off the simulation loop (`SimDriver.prepare_goal`)."""

    trajectory: PreparedTrajectory
    path_tolerance: Tolerances
    goal_tolerance: Tolerances
    goal_time_tolerance: float


class SimDriver(SimOnlyBodies, CameraCaptures, URController):
    """The simulated robot controller (see the module docstring); its simulated-only bodies are
    `SimOnlyBodies`'s (`add_box`, `remove_body`, `sim_body_names`), its camera captures
    `CameraCaptures`'s (`capture`, `capture_camera`, `fixed_camera_specs`), its UR-controller calls
    `URController`'s (`dashboard`, `set_speed_slider`, `set_io`, `switch_controllers`,
    `velocity_command`, `trigger_protective_stop`, `robot_state`)."""

    # Set by `build_world` (sim/driver_build.py).
    contacts: ContactMonitor
    range_finder: Optional[RangeFinder]
    cell_bodies: Any
    cell_plugins: List[Any]
    plugins: List[Any]
    robot_plugin_specs: Tuple[str, ...]
    _step_hooks: List[Callable[..., None]]

    def __init__(self, config: SimDriverConfig, urdf_text: str, listener: Optional[DriverListener] = None,
                 cell=None, package_resolver: Optional[Callable[[str], str]] = None,
                 add_bodies: Optional[Callable[[SimWorld], None]] = None, urdf_dir: Optional[str] = None,
                 hosted: Optional[HostedIn] = None):
        """Build the world: robot from `urdf_text`, the cell from `cell` (an
        arm_commander.cell.CellDescription, or None for the robot alone; its sim plug-ins and
        those of `config.sim_plugins` are loaded and run), then `add_bodies(world)`
        (extra named bodies, e.g. for tests). `urdf_dir`: directory that relative mesh paths of
        the URDF are relative to. Raises ConfigError / RobotDescriptionError naming the problem,
        including an initial configuration outside the limits or in contact. `hosted`: the
        robot joins a shared world (`arm_commander.sim.multi.MultiRobotSim`; `sim/driver_build.py`)."""
        # long: one attribute per line for the driver's parts (world, motion, UR controller, rates).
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
                              self_collision=config.safety.check_self_collision, urdf_dir=urdf_dir,
                              client=None if hosted is None else hosted.client)
        try:
            build_world(self, cell, add_bodies, q0, hosted)
        except Exception:
            self.world.close()
            raise
        self.motion = MotionController(self.limits, config.tolerances, config.stop, q0)
        rc, topics = config.robot_controller, config.topics
        self._state_lock = threading.Lock()
        self.modes = RobotModes(rc.start_program_running, rc.unlock_delay)
        self.speed = SpeedScaling(rc.speed_slider)
        self.io = IOState()
        self.controllers = ControllerManager(names, topics.trajectory_controller, topics.velocity_controller)
        if not rc.start_program_running:
            self.controllers.program_stopped()
        self._claiming = self.controllers.active  # then changed by the hand-overs only (sim thread)
        self.velocity = VelocityIntegrator(self.limits, rc.velocity_command_timeout)
        self.lockstep = VelocityLockstep(rc.velocity_command_timeout / 2 or 0.05, rc.velocity_lockstep_wait)
        # Motion time: the time parameter of trajectories, advancing at the speed scaling while
        # a trajectory runs and at the sim's rate otherwise (stop ramps, holds).
        self.motion_time = 0.0
        self._rate = 1.0
        self._speed_steps = config.steps_per(rc.speed_scaling_rate)
        self._io_steps = config.steps_per(rc.io_rate)
        self._last_robot_state: Optional[RobotState] = None
        self._last_io = None
        self.pacer = Pacer(config.real_time_factor)
        self.time = 0.0
        self.steps = 0
        self._requests: "queue.SimpleQueue[Callable[[], None]]" = queue.SimpleQueue()
        self._joint_state_steps = config.steps_per(config.joint_state_rate)
        self._clock_steps = config.steps_per(config.clock_rate)
        self._clock_gate = ClockGate(config.clock_max_wall_rate)
        self._feedback_steps = config.steps_per(config.feedback_rate)
        self._range_steps = max(1, int(round(config.physics_rate / config.range_finder.rate)))
        self._status_steps = max(1, int(round(config.physics_rate / config.status_rate)))
        self._last_status: Optional[DriverStatus] = None
        self._goal_start = 0.0
        self._velocity_mode = False
        self.measurement = self.world.measure()

    # ------------------------------------------------------------------ thread-safe requests

    def prepare_goal(self, goal: TrajectoryGoal) -> PreparedGoal:
        """Every check of ``goal`` that does not depend on the time, and its interpolation, in
        the calling thread (it reads only the limits and the config): TrajectoryRejected naming
        the problem. Costs about 0.1 ms a point, so it never runs in the simulation loop."""
        trajectory = prepare_trajectory(goal.trajectory, self.limits)  # the point count first
        for what, entries in (("path_tolerance", goal.path_tolerance), ("goal_tolerance", goal.goal_tolerance)):
            if len(entries) > MAX_JOINT_NAMES:
                raise TrajectoryRejected(ErrorCode.INVALID_JOINTS, f"{what}: {len(entries)} entries, more than "
                                         f"the maximum of {MAX_JOINT_NAMES}")
        tol, names = self.config.tolerances, self.limits.names
        path = resolve_tolerances(goal.path_tolerance, names, tol.path_position, tol.path_velocity, "path_tolerance")
        final = resolve_tolerances(goal.goal_tolerance, names, tol.goal_position, tol.goal_velocity, "goal_tolerance")
        gtt = finite_float(goal.goal_time_tolerance, "goal_time_tolerance", error=InvalidGoal, non_negative=True)
        return PreparedGoal(trajectory, path, final, gtt)

    def submit_goal(self, goal_id: Hashable, goal: TrajectoryGoal) -> None:
        """Check and interpolate a trajectory goal in the calling thread (`prepare_goal`), then
        start it at the next step; the listener hears on_goal_accepted or on_goal_rejected (from
        the simulation thread), later on_goal_finished."""
        try:
            prepared = self.prepare_goal(goal)
        except TrajectoryRejected as exc:
            code, message = exc.code, exc.message
            self._requests.put(lambda: self.listener.on_goal_rejected(goal_id, code, message))
            return
        except Exception as exc:  # noqa: BLE001 - a rejection naming it, never an exception to the caller
            text, trace = f"internal error: {short_repr(exc)}", traceback.format_exc()
            self._requests.put(lambda: self._reject_internal(goal_id, text, trace))
            return
        self.submit_prepared(goal_id, prepared)

    def submit_prepared(self, goal_id: Hashable, prepared: PreparedGoal) -> None:
        """Start a goal from `prepare_goal` at the next step (the listener hears as for
        `submit_goal`)."""
        self._requests.put(lambda: self._start_goal(goal_id, prepared))

    def cancel_goal(self, goal_id: Hashable) -> None:
        """Brake goal `goal_id` to rest and report it PREEMPTED (ignored if it is not active)."""
        self._requests.put(lambda: self._cancel(goal_id))

    def abort_goal(self, goal_id: Hashable, reason: str) -> None:
        """Brake goal `goal_id` to rest with the cancel ramp and report it ABORTED with `reason`
        (the orphan watchdog: its owner is gone). Ignored if it is not the active goal."""
        self._requests.put(lambda: self._abort(goal_id, reason))

    def stream(self, command: TrajectoryCommand) -> None:
        """Replace the motion in progress by `command` (the streaming command input); an empty
        command brakes to rest. Checked and interpolated in the calling thread, like goals.
        The listener hears on_command_status."""
        prepared: Optional[PreparedTrajectory] = None
        if command.points:
            try:
                prepared = prepare_trajectory(command, self.limits)
            except TrajectoryRejected as exc:
                text = f"command rejected ({exc.code.name}): {exc.message}"
                self._requests.put(lambda: self._command_status(False, text))
                return
        self._requests.put(lambda: self._start_stream(command, prepared))

    def request_stop(self, reason: str = "stopped by the stop service") -> None:
        """Brake hard, abort the goal, refuse motion until unlocked (PROTECTIVE_STOP)."""
        self.trigger_protective_stop(reason)

    def set_estop(self, engaged: bool) -> None:
        """E-stop input: True brakes hard, latches ROBOT_EMERGENCY_STOP and powers the arm off;
        False releases it (then power_on and brake_release, or reset)."""
        self._requests.put(lambda: self._apply_estop(bool(engaged)))

    def reset(self) -> "Future[Tuple[bool, str]]":
        """Back to RUNNING with the program playing (unlock, power on, brake release, play; not
        while the e-stop is engaged): (success, message). The sim's shortcut for the dashboard."""
        future: Future = Future()
        self._requests.put(lambda: self._reset(future))
        return future

    def _cell_body_names(self) -> Set[str]:
        return set() if self.cell_bodies is None else set(self.cell_bodies.bodies)

    @property
    def status(self) -> DriverStatus:
        """Legacy status (read from any thread): NORMAL, PROTECTIVE_STOP, or ESTOP for an e-stop
        and a powered-off arm; its reason; whether the arm is moving."""
        with self._state_lock:
            m = self.modes.snapshot()
        if m.safety_mode is URSafetyMode.PROTECTIVE_STOP:
            mode = SafetyMode.PROTECTIVE_STOP
        elif m.safety_mode is URSafetyMode.ROBOT_EMERGENCY_STOP or m.robot_mode is not RobotMode.RUNNING:
            mode = SafetyMode.ESTOP
        else:
            mode = SafetyMode.NORMAL
        return DriverStatus(mode, m.message, self.motion.moving or self.velocity.moving)

    # ------------------------------------------------------------------ the loop

    def step(self) -> None:
        """Run queued requests, then advance the simulation by one physics step."""
        if not self.world.owns_client:  # stepping a shared world here would step every other robot
            raise RuntimeError("a robot of a MultiRobotSim steps with its world: call MultiRobotSim.step/run")
        self.step_before_physics()
        self.world.step()
        self.step_after_physics()

    def step_before_physics(self) -> None:
        """The first phase of `step`: queued requests, motor commands, plug-ins' step hooks (a
        shared world steps its physics once between every robot's two phases)."""
        self._run_requests()
        cfg = self.config
        dt = cfg.physics_dt
        with self._state_lock:
            factor = self._speed_factor()
        # The mode of the last hand-over run, not controllers.active: a switch landing after the
        # requests were drained must not step the new mode on the old mode's references.
        velocity_mode = self._velocity_mode = self._claiming == self.controllers.velocity
        if velocity_mode:
            q_cmd, v_cmd = self.velocity.step(self.time, dt, factor)
            rate = 1.0
        else:
            rate = factor if self.motion.mode is MotionMode.TRAJECTORY else 1.0
            tau = self.motion_time
            q_cmd, _, _ = self.motion.desired(tau)
            _, v_ref, _ = self.motion.desired(tau + dt * rate)
            v_cmd = v_ref * rate
        self._rate = rate
        self.world.command(q_cmd, v_cmd, cfg.control.position_gain, cfg.control.velocity_gain)
        if self._step_hooks:
            with self._state_lock:
                for hook in self._step_hooks:
                    hook(self.world, self.time, dt, self.io)

    def step_after_physics(self) -> List[Contact]:
        """The second phase of `step`: time, measurement, contacts (a protective stop), goal
        outcomes and the outputs due. Returns the contacts that stopped the arm in this step (none,
        or the arm was already stopped: [])."""
        dt, rate = self.config.physics_dt, self._rate
        self.steps += 1
        self.time = self.steps * dt  # no drift from summing dt
        self.motion_time += dt * rate
        m = self.measurement = self.world.measure()
        contacts = self.contacts.check()
        # Only a contact that stops the arm now is returned: a robot still in its protective stop
        # keeps seeing the contact, and must not stop again a robot that was reset meanwhile.
        if not (contacts and self._protective_stop("contact: " + describe_contacts(contacts))):
            contacts = []
        if not self._velocity_mode:
            for outcome in self.motion.update(self.motion_time, m.position, m.velocity, rate):
                self._emit_outcome(outcome)
        self._publish_due(m)
        return contacts

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Step until should_stop() is true, paced by the real-time factor. Meanwhile a velocity
        command expires in sim and wall time (`arm_commander.sim.velocity_control`)."""
        self.pacer.anchor(self.time)
        self.velocity.free_running = True
        try:
            while not should_stop():
                if self._claiming == self.controllers.velocity and self.lockstep.wait(
                        self.velocity, self.time, lambda: not self._requests.empty()):
                    self.pacer.anchor(self.time)    # the wait is not lag to catch up on
                self.step()
                self.pacer.wait_until(self.time)
        finally:
            self.velocity.free_running = False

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

    def _reject_internal(self, goal_id: Hashable, text: str, trace: str) -> None:
        self.listener.on_goal_rejected(goal_id, ErrorCode.INVALID_GOAL, text)
        self.listener.on_log("error", "goal validation failed:\n" + trace)

    def _placed(self, prepared: PreparedTrajectory) -> Tuple[ValidTrajectory, object]:
        """(the points in motion time, the reference following them): the time-dependent part of
        the checks, independent of the number of points but for vector operations."""
        valid = in_sim_time(prepared.checked, self.motion_time, self._motion_start(prepared.checked.start_time))
        return valid, self.motion.plan(self.motion_time, prepared, valid, self.measurement.position)

    def _start_goal(self, goal_id: Hashable, goal: PreparedGoal) -> None:
        try:
            with self._state_lock:
                running = self.controllers.running(self.controllers.trajectory)
                refusal = self.modes.refusal()
            if not running:
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL, "Can't accept new action goals. Controller is not "
                                         f"running. ({refusal or 'the trajectory controller is stopped'})")
            valid, reference = self._placed(goal.trajectory)
        except TrajectoryRejected as exc:
            self.listener.on_goal_rejected(goal_id, exc.code, exc.message)
            return
        except Exception as exc:
            self._reject_internal(goal_id, f"internal error: {short_repr(exc)}", traceback.format_exc())
            return
        self.listener.on_goal_accepted(goal_id)
        tol = self.config.tolerances
        gtt = goal.goal_time_tolerance
        spec = GoalSpec(goal_id, goal.path_tolerance, goal.goal_tolerance, gtt if gtt > 0 else tol.goal_time)
        self._goal_start = valid.start_time
        for outcome in self.motion.start(self.motion_time, reference, spec, f"preempted by a new goal ({goal_id})"):
            self._emit_outcome(outcome)
        self._publish_status(force=True)

    def _cancel(self, goal_id: Hashable) -> None:
        self.motion.cancel(goal_id, self.motion_time, self.measurement.position, self.measurement.velocity)

    def _motion_start(self, start_time: Optional[float]) -> Optional[float]:
        """A start (sim time) moved onto the motion-time axis (None stays None: "now")."""
        return None if start_time is None else self.motion_time + (start_time - self.time)

    def _abort(self, goal_id: Hashable, reason: str) -> None:
        motion = self.motion
        if motion.goal is None or motion.goal.goal_id != goal_id:
            return
        m = self.measurement
        motion.stop(self.motion_time, m.position, m.velocity, self.config.stop.cancel_deceleration_scale,
                    GoalStatus.ABORTED, ErrorCode.SUCCESSFUL, reason)
        self.listener.on_log("warn", f"goal {goal_id} stopped: {reason}")
        self._publish_status(force=True)

    def _start_stream(self, command: TrajectoryCommand, prepared: Optional[PreparedTrajectory]) -> None:
        topic = self.config.topics.command
        with self._state_lock:
            refusal = self.modes.refusal() if self.controllers.running(self.controllers.trajectory) \
                else "the trajectory controller is not running"
        if refusal:
            self._command_status(False, f"command rejected: {refusal}")
            return
        if prepared is None:
            self.motion.stop(self.motion_time, self.measurement.position, self.measurement.velocity,
                             self.config.stop.cancel_deceleration_scale, GoalStatus.PREEMPTED,
                             ErrorCode.SUCCESSFUL, f"stopped by an empty command on {topic}")
            self._command_status(True, "empty command: stopping")
            self._publish_status(force=True)
            return
        try:
            valid, reference = self._placed(prepared)
        except TrajectoryRejected as exc:
            self._command_status(False, f"command rejected ({exc.code.name}): {exc.message}")
            return
        for outcome in self.motion.start(self.motion_time, reference, None, f"preempted by a command on {topic}"):
            self._emit_outcome(outcome)
        self._command_status(True, f"command accepted: {len(valid.times)} point(s) until "
                                   f"t = {valid.end_time:.3f} s")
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
        joint_state_due = steps % self._joint_state_steps == 0
        if steps % self._clock_steps == 0 and self._clock_gate.admit(must=joint_state_due):
            listener.on_clock(self.time)
        if joint_state_due:
            listener.on_joint_state(self.time, self.limits.names, m)
        if self.range_finder is not None and steps % self._range_steps == 0:
            listener.on_range(self.time, self.range_finder.measure())
        goal = self.motion.active_goal_id
        if goal is not None and steps % self._feedback_steps == 0:
            q, v, a = self.motion.desired(self.motion_time)
            rate = self._rate
            listener.on_goal_feedback(goal, Feedback(self.time, self.motion_time - self._goal_start, self.limits.names,
                                                     (q, v * rate, a * rate * rate), m.position, m.velocity))
        self._publish_status()
        self._publish_robot_state(steps % self._speed_steps == 0, steps % self._io_steps == 0)
