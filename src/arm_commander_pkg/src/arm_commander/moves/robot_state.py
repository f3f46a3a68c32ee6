"""The robot's state as a UR driver reports it (ROS-free): robot mode, safety mode, whether the
robot program runs, the speed scaling; and why a move cannot run in it.

Both cores feed a :class:`RobotStateMonitor`: the commander node from the driver's topics
(``ur_hardware_interface/robot_mode``, ``safety_mode``, ``robot_program_running``,
``speed_scaling_factor``; :mod:`arm_commander.ros.robot_state`), the in-process core from its
SimDriver. The executors ask :meth:`RobotStateMonitor.blocking_reason` before sending a
trajectory and while it runs (a protective stop turns the move ABORTED with the reason), and
stretch their time budget by the speed scaling (slider 0.5: twice the time).

Mode numbers are ur_dashboard_msgs' (RobotMode.msg, SafetyMode.msg). A value the driver has
no interface for (None, no topic expected) does not block; a value whose topic is expected
(:meth:`RobotStateMonitor.expect`) but never arrived blocks with "no robot state on <topic>".
A non-finite speed scaling is refused (the previous value stays).
"""
from __future__ import annotations

import dataclasses
import logging
import math
import threading
import time
from typing import Callable, Dict, List, Optional, Tuple

__all__ = ["RobotState", "RobotStateMonitor", "ROBOT_MODES", "SAFETY_MODES", "MIN_SCALING", "reset_sequence",
           "DashboardCall", "ControllerRestore"]

_log = logging.getLogger(__name__)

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

    @property
    def safety_stopped(self) -> bool:
        """True in any safety stop (protective, safeguard, emergency, fault...)."""
        return self.safety_mode is not None and self.safety_mode not in _MOVING_SAFETY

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


_FIELDS = ("robot_mode", "safety_mode", "program_running", "speed_scaling")


class RobotStateMonitor:
    """The latest RobotState, thread-safe; updated from driver callbacks (which never block)."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._state = RobotState()
        self._listeners: List[Callable[[RobotState], None]] = []
        self._topics: Dict[str, str] = {}

    def expect(self, **topics: str) -> None:
        """The topic each field comes from (field=topic; "" = the driver has none): a field whose
        topic is given but that never arrived blocks a move with "no robot state on <topic>"."""
        unknown = set(topics) - set(_FIELDS)
        if unknown:
            raise ValueError(f"unknown robot state fields {sorted(unknown)} (known: {list(_FIELDS)})")
        with self._cond:
            self._topics.update({k: v for k, v in topics.items() if v})
            for k in [k for k, v in topics.items() if not v]:
                self._topics.pop(k, None)

    def missing_reason(self, state: Optional[RobotState] = None) -> str:
        """"no robot state on <topic>" for the expected fields never reported ("" = none missing)."""
        state = self.state if state is None else state
        with self._cond:
            topics = dict(self._topics)
        missing = [topic for field, topic in topics.items() if getattr(state, field) is None]
        return f"no robot state on {', '.join(missing)}" if missing else ""

    def reason(self, state: RobotState) -> str:
        """Why a move cannot run in ``state`` (its stop, else a missing expected value; "" = it can)."""
        return state.blocking_reason() or self.missing_reason(state)

    def update(self, **fields) -> str:
        """Replace the given fields (robot_mode, safety_mode, program_running, speed_scaling);
        a non-finite speed scaling is refused (kept the previous value, logged). What was refused
        ("" = nothing)."""
        refused = ""
        scaling = fields.get("speed_scaling")
        if scaling is not None and not math.isfinite(float(scaling)):
            del fields["speed_scaling"]
            with self._cond:
                topic = self._topics.get("speed_scaling", "the speed scaling")
                previous = self._state.speed_scaling
            refused = f"refused the non-finite speed scaling {scaling!r} on {topic} (kept {previous!r})"
            _log.warning("robot state: %s", refused)
            if not fields:
                return refused
        with self._cond:
            self._state = dataclasses.replace(self._state, **fields)
            state = self._state
            listeners = list(self._listeners)
            self._cond.notify_all()
        for fn in listeners:
            fn(state)
        return refused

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
        return self.reason(self.state)

    def wait_until_reported(self, timeout: float) -> str:
        """Wait at most ``timeout`` wall seconds for every expected field; what is still missing."""
        self.wait_for(lambda s: not self.missing_reason(s), timeout)
        return self.missing_reason()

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
#: ``restore(timeout)`` -> (ok, what was done): after ``play``, make the trajectory controller the
#: running one again (the driver's controller stopper restarts what ran at the stop, e.g. the
#: velocity controller of an interrupted servo), bounded by ``timeout`` wall seconds.
ControllerRestore = Callable[[float], Tuple[bool, str]]


def _unclearable(state: RobotState) -> str:
    """Why unlock_protective_stop and play cannot make ``state`` ready ("" = they may): any
    safety stop but a protective stop (an e-stop, a safeguard stop: the operator must release
    it), a robot not RUNNING (POWER_OFF, IDLE: power on and release the brakes first)."""
    if state.safety_mode is not None and state.safety_mode not in _MOVING_SAFETY | {PROTECTIVE_STOP}:
        return state.blocking_reason() + "; unlock_protective_stop and play cannot clear it"
    if state.robot_mode is not None and state.robot_mode != RUNNING:
        return state.blocking_reason() + "; power it on and release the brakes first"
    return ""


def _unlock(monitor: RobotStateMonitor, call: DashboardCall, deadline: float) -> Tuple[bool, str]:
    """unlock_protective_stop, retried until ``deadline`` (the real controller refuses it for 5 s
    after the stop); then wait (briefly) for the safety mode and the program state to follow."""
    while True:
        ok, text = call("unlock_protective_stop")
        if ok or time.monotonic() + 0.5 >= deadline:
            break
        time.sleep(0.5)
    if ok:
        monitor.wait_for(lambda s: s.safety_mode != PROTECTIVE_STOP, max(0.0, min(2.0, deadline - time.monotonic())))
        # The program state follows the unlock (the robot halted the program on the stop).
        monitor.wait_for(lambda s: s.program_running is not True, max(0.0, min(0.3, deadline - time.monotonic())))
    return ok, f"unlock_protective_stop: {text}"


def reset_sequence(monitor: RobotStateMonitor, call: DashboardCall, timeout: float, *,
                   can_unlock: bool = True, can_play: bool = True,
                   restore_controllers: Optional[ControllerRestore] = None) -> Tuple[bool, str]:
    """What an operator does after a protective stop, on any core: wait (bounded) for the
    expected robot state (none: fail "no robot state on <topic>"); fail at once on a stop the
    dashboard cannot clear (e-stop, safeguard stop, robot not RUNNING); ``unlock_protective_stop``
    while the safety mode is PROTECTIVE_STOP, then ``play`` if the program stopped (the real
    robot needs it), then wait (bounded) until the state shows nothing holding a move back, then
    after a ``play`` ``restore_controllers`` (back to the trajectory controller).
    (ok, what was done)."""
    deadline = time.monotonic() + timeout
    done: List[str] = []
    missing = monitor.wait_until_reported(max(0.0, deadline - time.monotonic()))
    if missing:
        return False, f"{missing} (waited {timeout:g} s); nothing sent"
    why = _unclearable(monitor.state)
    if why:
        return False, f"{why}; nothing sent"
    if monitor.state.safety_mode == PROTECTIVE_STOP and can_unlock:
        ok, text = _unlock(monitor, call, deadline)
        done.append(text)
        if not ok:
            return False, "; ".join(done)
    played = False
    if monitor.state.program_running is False and can_play:
        ok, text = call("play")
        done.append(f"play: {text}")
        if not ok:
            return False, "; ".join(done)
        played = True
    ready = monitor.wait_for(lambda s: not monitor.reason(s), max(0.0, deadline - time.monotonic()))
    if not ready:
        done.append(f"the robot is still not ready after {timeout:g} s: {monitor.blocking_reason()}")
        return False, "; ".join(done)
    if played and restore_controllers is not None:
        ok, text = restore_controllers(max(0.1, deadline - time.monotonic()))
        done.append(text)
        if not ok:
            return False, "; ".join(done)
    done.append(f"robot ready ({monitor.state.describe()})")
    return True, "; ".join(done)
