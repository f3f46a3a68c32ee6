"""The UR-controller part of `SimDriver`: modes, dashboard, speed slider, I/O, controllers.

`URController` is a mixin of `SimDriver` (like `SimOnlyBodies`): its thread-safe calls change
the state under the driver's state lock and answer at once (so a ROS service callback never
waits for the simulation thread); the consequences for the motion (braking, preempting a goal,
handing the joints to the other controller) are queued for the simulation thread.

    ok, answer = driver.dashboard("play")          # power_on, brake_release, play, pause, stop,
                                                   # unlock_protective_stop, power_off, close_popup, ...
    ok, message = driver.set_speed_slider(0.5)
    ok, message = driver.set_io(1, 3, 1.0)         # ur_msgs/SetIO fun, pin, state
    ok, message = driver.switch_controllers(["joint_group_vel_controller"],
                                            ["scaled_pos_joint_traj_controller"], 2)
    driver.velocity_command([0.1, 0, 0, 0, 0, 0])
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Sequence, Tuple

from arm_commander.sim.contacts import describe_contacts
from arm_commander.sim.controllers import ControllerInfo, ControllerManager
from arm_commander.sim.io import IOSnapshot, IOState
from arm_commander.sim.listener import DriverListener
from arm_commander.sim.lockstep import VelocityLockstep
from arm_commander.sim.motion import GoalStatus, MotionMode
from arm_commander.sim.robot_modes import ModeSnapshot, ProgramState, RobotModes
from arm_commander.sim.speed_scaling import SpeedScaling
from arm_commander.sim.trajectory import ErrorCode
from arm_commander.sim.velocity_control import VelocityCommandError, VelocityIntegrator

__all__ = ["URController", "RobotState", "DASHBOARD_COMMANDS"]

DASHBOARD_COMMANDS = ("power_on", "power_off", "brake_release", "play", "pause", "stop",
                      "unlock_protective_stop", "close_safety_popup", "close_popup")


@dataclass(frozen=True)
class RobotState:
    """Modes and speed scaling, as the mode topics and speed_scaling_factor report them."""

    modes: ModeSnapshot
    speed_slider: float
    speed_scaling: float


class URController:
    """Thread-safe UR-controller calls of `SimDriver` (see the module docstring) and their
    simulation-thread handlers. The driver sets the attributes below in its constructor."""

    _state_lock: threading.Lock
    modes: RobotModes
    speed: SpeedScaling
    io: IOState
    controllers: ControllerManager
    velocity: VelocityIntegrator
    lockstep: VelocityLockstep
    listener: DriverListener
    _requests: Any  # queue.SimpleQueue of callables run by the simulation thread
    time: float
    # The claiming controller the simulation thread steps with ("" if none): the sim thread's
    # own state, changed only by the queued hand-over (`_apply_switch`), never by `controllers`
    # (the service threads' state, which runs ahead of the hand-over until the queue is drained).
    _claiming: str

    # ---------------------------------------------------------------- queries (any thread)

    @property
    def robot_state(self) -> RobotState:
        """Modes, slider and effective speed scaling now."""
        with self._state_lock:
            return RobotState(self.modes.snapshot(), self.speed.slider, self._speed_factor())

    def io_states(self) -> IOSnapshot:
        """The I/O pins now."""
        with self._state_lock:
            return self.io.snapshot()

    def list_controllers(self) -> List[ControllerInfo]:
        """The loaded controllers and their states."""
        with self._state_lock:
            return self.controllers.list()

    def _speed_factor(self) -> float:
        """Effective speed scaling; call under the state lock."""
        return self.speed.factor(self.modes.moving_allowed)

    # ---------------------------------------------------------------- commands (any thread)

    def dashboard(self, command: str) -> Tuple[bool, str]:
        """Run a dashboard command (one of DASHBOARD_COMMANDS): (success, the controller's answer)."""
        if command not in DASHBOARD_COMMANDS:
            raise ValueError(f"unknown dashboard command {command!r} (known: {', '.join(DASHBOARD_COMMANDS)})")
        with self._state_lock:
            m = self.modes
            table: Dict[str, Callable[[], Tuple[bool, str]]] = {
                "power_on": m.power_on, "power_off": m.power_off, "brake_release": m.brake_release,
                "play": m.play, "pause": m.pause, "stop": m.stop,
                "unlock_protective_stop": lambda: m.unlock_protective_stop(self.time),
                "close_safety_popup": m.close_safety_popup, "close_popup": m.close_popup}
            was_running = m.program_running
            ok, answer = table[command]()
            self._follow_program(was_running, f"dashboard {command}")
        return ok, answer

    def set_speed_slider(self, fraction: float) -> Tuple[bool, str]:
        """The speed slider (0.01 .. 1.0); a refused value changes nothing."""
        with self._state_lock:
            return self.speed.set_slider(fraction)

    def set_io(self, fun: int, pin: int, state: float) -> Tuple[bool, str]:
        """ur_msgs/SetIO; the new state shows on the next io_states."""
        with self._state_lock:
            return self.io.set_io(int(fun), int(pin), float(state))

    def set_digital_input(self, pin: int, state: bool) -> Tuple[bool, str]:
        """Sim-only: set a digital input pin."""
        with self._state_lock:
            return self.io.set_digital_input(int(pin), bool(state))

    def switch_controllers(self, start: Sequence[str], stop: Sequence[str], strictness: int) -> Tuple[bool, str]:
        """controller_manager's switch_controller: (ok, message); nothing changes on failure."""
        with self._state_lock:
            ok, message, stopped, started = self.controllers.switch(list(start), list(stop), int(strictness))
            if ok and (stopped or started):  # queued under the lock: hand-overs in the order of the switches
                self._requests.put(lambda: self._apply_switch(stopped, started, "switch_controller"))
        return ok, message

    def velocity_command(self, velocities: Sequence[float]) -> Tuple[bool, str]:
        """A joint velocity command (rad/s, controller joint order); ignored unless the velocity
        controller runs. (accepted, message)."""
        values = list(velocities)
        with self._state_lock:
            running = self.controllers.running(self.controllers.velocity)
        if not running:
            return False, f"{self.controllers.velocity} is not running: command ignored"
        if len(values) != len(self.velocity.limits.names):
            return False, (f"Dimension of command ({len(values)}) does not match number of joints "
                           f"({len(self.velocity.limits.names)})! Not executing!")

        def apply() -> None:
            try:
                self.velocity.command(values, self.time)
            except VelocityCommandError as exc:
                self.listener.on_log("error", str(exc))
        self._requests.put(apply)
        self.lockstep.commanded()
        return True, "velocity command queued"

    def trigger_protective_stop(self, reason: str = "protective stop triggered (sim-only service)") -> None:
        """Sim-only: a protective stop as a contact would cause, at the next step."""
        self._requests.put(lambda: self._protective_stop(reason))

    # ---------------------------------------------------------------- helpers

    def _follow_program(self, was_running: bool, reason: str) -> None:
        """The controller stopper (call under the state lock): stop the claiming controllers
        when the program stops, restart them when it starts again."""
        now_running = self.modes.program_running
        stopped: List[str] = []
        started: List[str] = []
        if was_running and not now_running:
            stopped = self.controllers.program_stopped()
        elif now_running and not was_running:
            started = self.controllers.program_started()
        if stopped or started:
            self._requests.put(lambda: self._apply_switch(stopped, started, f"{reason}: the program "
                                                          f"{'stopped' if stopped else 'started'}"))

    def _program_playing(self) -> bool:
        with self._state_lock:
            return self.modes.program is ProgramState.PLAYING

    # ---------------------------------------------------------------- sim-thread handlers
    # (the driver's attributes they use: motion, measurement, contacts, config, steps)

    motion: Any
    measurement: Any
    contacts: Any
    config: Any
    motion_time: float
    _last_robot_state: Any
    _last_io: Any

    def _emit_outcome(self, outcome: Any) -> None:
        raise NotImplementedError

    def _publish_status(self, force: bool = False) -> None:
        raise NotImplementedError

    def _brake(self, status: Any, code: Any, message: str, controller_stopped: bool) -> None:
        """Hard stop ramp from the measured state; the active goal ends with this outcome."""
        m = self.measurement
        self.motion.stop(self.motion_time, m.position, m.velocity, self.config.stop.hard_deceleration_scale,
                         status, code, message, controller_stopped)

    def _protective_stop(self, reason: str) -> bool:
        """Latch a protective stop (sim thread): the program halts, the controllers stop, the arm
        brakes and the goal ends. False if already stopped."""
        with self._state_lock:
            was_running = self.modes.program_running
            changed = self.modes.protective_stop(reason, self.time)
            if changed:
                self._follow_program(was_running, "protective stop")
        if not changed:
            return False
        self._brake(GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED, f"PROTECTIVE_STOP: {reason}", True)
        self.listener.on_log("warn", f"PROTECTIVE_STOP: {reason}")
        self._publish_status(force=True)
        return True

    def _apply_estop(self, engaged: bool) -> None:
        with self._state_lock:
            was_running = self.modes.program_running
            changed = self.modes.set_estop(engaged, "e-stop engaged")
            self._follow_program(was_running, "e-stop")
        if changed and engaged:
            self._brake(GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED, "ESTOP: e-stop engaged", True)
            self.listener.on_log("warn", "ROBOT_EMERGENCY_STOP: e-stop engaged")
        elif changed:
            self.listener.on_log("info", "e-stop released; power_on and brake_release (or reset) to resume")
        self._publish_status(force=True)

    def _reset(self, future: Any) -> None:
        if not future.set_running_or_notify_cancel():
            return
        with self._state_lock:
            was_running = self.modes.program_running
            ok, message = self.modes.recover(self.time)
            self._follow_program(was_running, "reset")
        if ok:
            touching = self.contacts.tolerate_current()
            if touching:
                message += (f"; still touching ({describe_contacts(touching)}): tolerated while the arm "
                            "moves away")
            self.listener.on_log("info", message)
        future.set_result((ok, message))
        self._publish_status(force=True)

    def _apply_switch(self, stopped: Sequence[str], started: Sequence[str], reason: str) -> None:
        """Hand the joints over (sim thread): a stopped trajectory controller preempts its goal
        and brakes; a stopped velocity controller brakes; a started one takes the measured state.
        The sim thread steps with the new claiming controller from here on (`_claiming`)."""
        c, m = self.controllers, self.measurement
        if self._claiming in stopped:
            self._claiming = ""
        for name in (c.trajectory, c.velocity):
            if name in started:
                self._claiming = name
        if c.trajectory in stopped and (self.motion.moving or self.motion.active_goal_id is not None):
            self._brake(GoalStatus.PREEMPTED, ErrorCode.SUCCESSFUL,
                        f"{c.trajectory} stopped ({reason})", True)
        if c.velocity in stopped:
            for outcome in self.motion.hold(m.position, f"{c.velocity} stopped ({reason})", True):
                self._emit_outcome(outcome)
            self._brake(GoalStatus.PREEMPTED, ErrorCode.SUCCESSFUL, reason, True)
        if c.velocity in started:
            for outcome in self.motion.hold(m.position, f"{c.trajectory} stopped ({reason})", True):
                self._emit_outcome(outcome)
            self.velocity.start(m.position, m.velocity)
        if c.trajectory in started and self.motion.mode is MotionMode.HOLD:
            for outcome in self.motion.hold(m.position):
                self._emit_outcome(outcome)
        self.listener.on_log("info", f"controllers: stopped {list(stopped)}, started {list(started)} ({reason})")
        self._publish_status(force=True)

    def _publish_robot_state(self, speed_due: bool, io_due: bool) -> None:
        """Modes on change, speed scaling and I/O when due (I/O on change too)."""
        state = self.robot_state
        if state != self._last_robot_state:
            self._last_robot_state = state
            self.listener.on_robot_state(self.time, state)
        if speed_due:
            self.listener.on_speed_scaling(self.time, state.speed_scaling)
        io = self.io_states()
        if io_due or io != self._last_io:
            self._last_io = io
            self.listener.on_io_states(self.time, io)
