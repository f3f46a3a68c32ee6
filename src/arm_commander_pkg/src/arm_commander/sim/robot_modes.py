"""Robot mode, safety mode and program state of the simulated UR controller, without ROS.

The numbers are those of ur_dashboard_msgs/RobotMode and SafetyMode, so the ROS edge copies
them into messages unchanged. The rules imitate a UR controller driven by ur_robot_driver:

- At start the arm is powered, its brakes released (RUNNING) and the External Control program
  plays (``start_program_running``), so a default launch "just works".
- ``power_on``: POWER_OFF -> IDLE; ``brake_release``: IDLE -> RUNNING; ``power_off``: -> POWER_OFF
  (the program stops).
- ``play`` starts (or resumes) the program; only in RUNNING with safety NORMAL.
  ``pause`` keeps the program but freezes its motion (speed scaling 0); ``stop`` ends it.
- A protective stop (a contact, or the sim-only trigger) latches safety PROTECTIVE_STOP and
  halts the program; ``unlock_protective_stop`` clears the latch (the real controller refuses
  for 5 s after the stop: ``unlock_delay``), and the program must be played again.
- The e-stop input latches ROBOT_EMERGENCY_STOP and cuts the arm's power (POWER_OFF); releasing
  it returns the safety mode to NORMAL, then the arm needs ``power_on`` and ``brake_release``.

Every transition returns (success, answer) with the dashboard server's answer text.
Not thread-safe: the driver guards it with its state lock.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Tuple


class RobotMode(enum.IntEnum):
    """ur_dashboard_msgs/RobotMode.mode values (those the sim uses)."""

    POWER_OFF = 3
    POWER_ON = 4
    IDLE = 5
    RUNNING = 7


class URSafetyMode(enum.IntEnum):
    """ur_dashboard_msgs/SafetyMode.mode values (those the sim uses)."""

    NORMAL = 1
    PROTECTIVE_STOP = 3
    ROBOT_EMERGENCY_STOP = 7


class ProgramState(enum.Enum):
    """State of the External Control program (ur_dashboard_msgs/ProgramState names)."""

    STOPPED = "STOPPED"
    PLAYING = "PLAYING"
    PAUSED = "PAUSED"


@dataclass(frozen=True)
class ModeSnapshot:
    """What the mode topics report."""

    robot_mode: RobotMode
    safety_mode: URSafetyMode
    program: ProgramState
    message: str

    @property
    def program_running(self) -> bool:
        """robot_program_running: the program plays or is paused (it is connected)."""
        return self.program is not ProgramState.STOPPED


class RobotModes:
    """The mode machine (see the module docstring)."""

    def __init__(self, program_running: bool = True, unlock_delay: float = 0.0):
        self.robot_mode = RobotMode.RUNNING
        self.safety_mode = URSafetyMode.NORMAL
        self.program = ProgramState.PLAYING if program_running else ProgramState.STOPPED
        self.message = "normal operation"
        self.estop_engaged = False
        self.unlock_delay = float(unlock_delay)
        self._stopped_at = -math.inf

    # ---------------------------------------------------------------- queries

    def snapshot(self) -> ModeSnapshot:
        """The current modes."""
        return ModeSnapshot(self.robot_mode, self.safety_mode, self.program, self.message)

    @property
    def program_running(self) -> bool:
        """What ur_hardware_interface/robot_program_running reports."""
        return self.program is not ProgramState.STOPPED

    @property
    def moving_allowed(self) -> bool:
        """Powered, brakes released, safety NORMAL and the program playing."""
        return (self.robot_mode is RobotMode.RUNNING and self.safety_mode is URSafetyMode.NORMAL
                and self.program is ProgramState.PLAYING)

    def refusal(self) -> str:
        """Why the arm does not move now (empty when it may)."""
        if self.safety_mode is not URSafetyMode.NORMAL:
            estop = self.estop_engaged or self.safety_mode is URSafetyMode.ROBOT_EMERGENCY_STOP
            hint = "release the e-stop, then power_on and brake_release (or the sim's reset)" if estop \
                else "unlock_protective_stop, then play (or the sim's reset)"
            return f"safety mode {self.safety_mode.name} ({self.message}); {hint}"
        if self.robot_mode is not RobotMode.RUNNING:
            return f"robot mode {self.robot_mode.name}; power_on and brake_release first"
        if self.program is not ProgramState.PLAYING:
            return f"the robot program is {self.program.name}; play it first"
        return ""

    # ---------------------------------------------------------------- dashboard

    def power_on(self) -> Tuple[bool, str]:
        """POWER_OFF -> IDLE (not during an e-stop)."""
        if self.safety_mode is not URSafetyMode.NORMAL:
            return False, f"Failed to execute: power on (safety mode {self.safety_mode.name})"
        if self.robot_mode is RobotMode.POWER_OFF:
            self.robot_mode = RobotMode.IDLE
        return True, "Powering on"

    def power_off(self) -> Tuple[bool, str]:
        """-> POWER_OFF; the program stops."""
        self.robot_mode = RobotMode.POWER_OFF
        self.program = ProgramState.STOPPED
        return True, "Powering off"

    def brake_release(self) -> Tuple[bool, str]:
        """IDLE -> RUNNING."""
        if self.safety_mode is not URSafetyMode.NORMAL or self.robot_mode is RobotMode.POWER_OFF:
            return False, f"Failed to execute: brake release (robot mode {self.robot_mode.name}, " \
                          f"safety mode {self.safety_mode.name})"
        self.robot_mode = RobotMode.RUNNING
        return True, "Brake releasing"

    def play(self) -> Tuple[bool, str]:
        """Start or resume the program (RUNNING and NORMAL only)."""
        if self.robot_mode is not RobotMode.RUNNING or self.safety_mode is not URSafetyMode.NORMAL:
            return False, "Failed to execute: play"
        self.program = ProgramState.PLAYING
        return True, "Starting program"

    def pause(self) -> Tuple[bool, str]:
        """Freeze the playing program."""
        if self.program is not ProgramState.PLAYING:
            return False, "Failed to execute: pause"
        self.program = ProgramState.PAUSED
        return True, "Pausing program"

    def stop(self) -> Tuple[bool, str]:
        """End the program."""
        if self.program is ProgramState.STOPPED:
            return False, "Failed to execute: stop"
        self.program = ProgramState.STOPPED
        return True, "Stopped"

    def unlock_protective_stop(self, now: float) -> Tuple[bool, str]:
        """Clear a protective stop (at least `unlock_delay` s after it); the program stays stopped."""
        if self.safety_mode is not URSafetyMode.PROTECTIVE_STOP:
            return True, "Protective stop releasing"  # the controller accepts it in any mode
        if now < self._stopped_at + self.unlock_delay:
            return False, (f"Cannot unlock protective stop until {self.unlock_delay:g}s after occurrence. "
                           "Always inspect cause of protective stop before unlocking")
        self.safety_mode = URSafetyMode.NORMAL
        self.message = "normal operation"
        return True, "Protective stop releasing"

    def close_safety_popup(self) -> Tuple[bool, str]:
        """Nothing to close in the sim; answers like the controller."""
        return True, "closing safety popup"

    def close_popup(self) -> Tuple[bool, str]:
        """Nothing to close in the sim; answers like the controller."""
        return True, "closing popup"

    # ---------------------------------------------------------------- safety inputs

    def protective_stop(self, reason: str, now: float) -> bool:
        """Latch PROTECTIVE_STOP (halts the program); True if the mode changed."""
        if self.safety_mode is not URSafetyMode.NORMAL:
            return False
        self.safety_mode = URSafetyMode.PROTECTIVE_STOP
        self.message = reason
        self.program = ProgramState.STOPPED
        self._stopped_at = now
        return True

    def set_estop(self, engaged: bool, reason: str = "e-stop pressed") -> bool:
        """The e-stop input; True if the safety mode changed."""
        engaged = bool(engaged)
        was = self.estop_engaged
        self.estop_engaged = engaged
        if engaged and not was:
            self.safety_mode = URSafetyMode.ROBOT_EMERGENCY_STOP
            self.robot_mode = RobotMode.POWER_OFF
            self.program = ProgramState.STOPPED
            self.message = reason
            return True
        if not engaged and was and self.safety_mode is URSafetyMode.ROBOT_EMERGENCY_STOP:
            self.safety_mode = URSafetyMode.NORMAL
            self.message = "e-stop released"
            return True
        return False

    def recover(self, now: float) -> Tuple[bool, str]:
        """Everything back to RUNNING + PLAYING (the sim's legacy reset): unlock, power on,
        release the brakes, play. Fails while the e-stop is engaged."""
        if self.estop_engaged:
            return False, "cannot reset: the e-stop is still engaged (release it first)"
        before = self.snapshot()
        if self.safety_mode is URSafetyMode.PROTECTIVE_STOP:
            self.safety_mode = URSafetyMode.NORMAL
        self.message = "normal operation"
        self.robot_mode = RobotMode.RUNNING
        self.program = ProgramState.PLAYING
        if before.safety_mode is URSafetyMode.NORMAL and before.robot_mode is RobotMode.RUNNING:
            return True, "already in NORMAL mode" if before.program is ProgramState.PLAYING else "program playing"
        return True, f"reset from {before.safety_mode.name} / {before.robot_mode.name} to NORMAL / RUNNING"
