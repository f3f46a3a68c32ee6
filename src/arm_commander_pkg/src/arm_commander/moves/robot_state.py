"""The robot's state as a UR driver reports it (ROS-free): robot mode, safety mode, whether the
robot program runs, the speed scaling; and why a move cannot run in it.

Both cores feed a :class:`RobotStateMonitor`: the commander node from the driver's topics
(``ur_hardware_interface/robot_mode``, ``safety_mode``, ``robot_program_running``,
``speed_scaling_factor``; :mod:`arm_commander.ros.robot_state`), the in-process core from its
SimDriver. The executors ask :meth:`RobotStateMonitor.blocking_reason` before sending a
trajectory and while it runs (a protective stop turns the move ABORTED with the reason), and
stretch their time budget by the speed scaling (slider 0.5: twice the time).

Mode numbers are ur_dashboard_msgs' (RobotMode.msg, SafetyMode.msg). A value never reported
(None: the driver has no such interface, or nothing arrived yet) does not block.
"""
from __future__ import annotations

import dataclasses
import threading
import time
from typing import Callable, List, Optional, Tuple

__all__ = ["RobotState", "RobotStateMonitor", "ROBOT_MODES", "SAFETY_MODES", "MIN_SCALING", "reset_sequence",
           "DashboardCall"]

ROBOT_MODES = {-1: "NO_CONTROLLER", 0: "DISCONNECTED", 1: "CONFIRM_SAFETY", 2: "BOOTING", 3: "POWER_OFF",
               4: "POWER_ON", 5: "IDLE", 6: "BACKDRIVE", 7: "RUNNING", 8: "UPDATING_FIRMWARE"}
SAFETY_MODES = {1: "NORMAL", 2: "REDUCED", 3: "PROTECTIVE_STOP", 4: "RECOVERY", 5: "SAFEGUARD_STOP",
                6: "SYSTEM_EMERGENCY_STOP", 7: "ROBOT_EMERGENCY_STOP", 8: "VIOLATION", 9: "FAULT",
                10: "VALIDATE_JOINT_ID", 11: "UNDEFINED_SAFETY_MODE", 12: "AUTOMATIC_MODE_SAFEGUARD_STOP",
                13: "SYSTEM_THREE_POSITION_ENABLING_STOP"}
RUNNING = 7
#: Safety modes in which the arm may move, and what the others are called in messages.
_MOVING_SAFETY = {1, 2}
_STOP_WORDS = {3: "protective stop", 4: "safety recovery mode", 5: "safeguard stop", 6: "emergency stop",
               7: "emergency stop", 8: "safety violation", 9: "safety fault", 12: "safeguard stop",
               13: "three-position enabling stop"}
#: The time budget integrates max(scaling, MIN_SCALING): a paused trajectory still times out.
MIN_SCALING = 0.01


@dataclasses.dataclass(frozen=True)
class RobotState:
    """One snapshot (None = never reported)."""

    robot_mode: Optional[int] = None
    safety_mode: Optional[int] = None
    program_running: Optional[bool] = None
    speed_scaling: Optional[float] = None

    @property
    def scaling(self) -> float:
        """The effective speed scaling (1.0 when the driver reports none)."""
        return 1.0 if self.speed_scaling is None else max(0.0, min(1.0, float(self.speed_scaling)))

    def blocking_reason(self) -> str:
        """Why a trajectory cannot run now ("" when it can), e.g.
        ``"protective stop (safety mode PROTECTIVE_STOP)"``."""
        if self.safety_mode is not None and self.safety_mode not in _MOVING_SAFETY:
            name = SAFETY_MODES.get(self.safety_mode, str(self.safety_mode))
            word = _STOP_WORDS.get(self.safety_mode, "safety stop")
            hint = "; reset_robot() unlocks it" if self.safety_mode == 3 else ""
            return f"{word} (safety mode {name}){hint}"
        if self.robot_mode is not None and self.robot_mode != RUNNING:
            name = ROBOT_MODES.get(self.robot_mode, str(self.robot_mode))
            return f"the robot is not running (robot mode {name})"
        if self.program_running is False:
            return ("the robot program is not running (robot_program_running false: play the External "
                    "Control program; reset_robot() does)")
        return ""

    def describe(self) -> str:
        parts = []
        if self.robot_mode is not None:
            parts.append(f"robot mode {ROBOT_MODES.get(self.robot_mode, self.robot_mode)}")
        if self.safety_mode is not None:
            parts.append(f"safety mode {SAFETY_MODES.get(self.safety_mode, self.safety_mode)}")
        if self.program_running is not None:
            parts.append(f"program {'running' if self.program_running else 'stopped'}")
        if self.speed_scaling is not None:
            parts.append(f"speed scaling {self.speed_scaling:.2f}")
        return ", ".join(parts) or "no robot state reported"


class RobotStateMonitor:
    """The latest RobotState, thread-safe; updated from driver callbacks (which never block)."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._state = RobotState()
        self._listeners: List[Callable[[RobotState], None]] = []

    def update(self, **fields) -> None:
        """Replace the given fields (robot_mode, safety_mode, program_running, speed_scaling)."""
        with self._cond:
            self._state = dataclasses.replace(self._state, **fields)
            state = self._state
            listeners = list(self._listeners)
            self._cond.notify_all()
        for fn in listeners:
            fn(state)

    def add_listener(self, fn: Callable[[RobotState], None]) -> Callable[[], None]:
        """Call ``fn(state)`` after each update (it must return at once); returns the remover."""
        with self._cond:
            self._listeners.append(fn)

        def remove() -> None:
            with self._cond:
                if fn in self._listeners:
                    self._listeners.remove(fn)
        return remove

    @property
    def state(self) -> RobotState:
        with self._cond:
            return self._state

    def blocking_reason(self) -> str:
        return self.state.blocking_reason()

    def scaling(self) -> float:
        return self.state.scaling

    def wait_for(self, predicate: Callable[[RobotState], bool], timeout: float) -> bool:
        """Block until ``predicate(state)`` holds; False after ``timeout`` wall seconds."""
        with self._cond:
            return self._cond.wait_for(lambda: predicate(self._state), max(0.0, timeout))


PROTECTIVE_STOP = 3

#: ``call(command)`` -> (ok, answer): one dashboard command ("unlock_protective_stop", "play"),
#: bounded by the caller.
DashboardCall = Callable[[str], Tuple[bool, str]]


def reset_sequence(monitor: RobotStateMonitor, call: DashboardCall, timeout: float, *,
                   can_unlock: bool = True, can_play: bool = True) -> Tuple[bool, str]:
    """What an operator does after a protective stop, on any core: ``unlock_protective_stop``
    while the safety mode is PROTECTIVE_STOP (retried until ``timeout``: the real controller
    refuses it for 5 s after the stop), then ``play`` if the program stopped (the real robot
    needs it), then wait (bounded) until the state shows nothing holding a move back.
    (ok, what was done)."""
    deadline = time.monotonic() + timeout
    done: List[str] = []
    if monitor.state.safety_mode == PROTECTIVE_STOP and can_unlock:
        while True:
            ok, text = call("unlock_protective_stop")
            if ok or time.monotonic() + 0.5 >= deadline:
                break
            time.sleep(0.5)
        done.append(f"unlock_protective_stop: {text}")
        if not ok:
            return False, "; ".join(done)
        monitor.wait_for(lambda s: s.safety_mode != PROTECTIVE_STOP, max(0.0, min(2.0, deadline - time.monotonic())))
        # The program state follows the unlock (the robot halted the program on the stop).
        monitor.wait_for(lambda s: s.program_running is not True, max(0.0, min(0.3, deadline - time.monotonic())))
    if monitor.state.program_running is False and can_play:
        ok, text = call("play")
        done.append(f"play: {text}")
        if not ok:
            return False, "; ".join(done)
    ready = monitor.wait_for(lambda s: not s.blocking_reason(), max(0.0, deadline - time.monotonic()))
    if not ready:
        done.append(f"the robot is still not ready after {timeout:g} s: {monitor.blocking_reason()}")
        return False, "; ".join(done)
    done.append(f"robot ready ({monitor.state.describe()})")
    return True, "; ".join(done)
