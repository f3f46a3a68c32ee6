"""Named end-effector commands over the driver's I/O (shared by the in-process core and the
commander node): switch a state by its ur_msgs/SetIO calls, read states and sensors back from
the driver's I/O, attach the held object in the planning scene and detach it on release.

Rules:

* An unknown command or state, an ``attach_object`` that is not a world object of the scene, or
  attaching with a state that detaches raise ``ValueError`` naming the value before anything is
  switched.
* The calls of a state are made in order. When the driver refuses one (or does not answer), the
  calls made before it are undone (their outputs set back to what the I/O showed before), so
  nothing stays half switched, and the answer is (False, the driver's reason).
* A switched state counts once the driver's I/O shows its outputs (bounded by
  ``confirm_timeout``): on a real UR the io_states topic lags the service call.
* Once switched, a detaching state detaches what was attached through its command (it stays in
  the world where it is), then ``attach_object`` is attached to ``link``.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Mapping, Optional, Protocol, Sequence, Tuple

from arm_commander.api.end_effector import EndEffectorState
from arm_commander.planning.end_effector_config import (
    FUN_SET_ANALOG_OUT,
    FUN_SET_DIGITAL_OUT,
    FUN_SET_FLAG,
    EndEffectorCommand,
    IoCall,
)
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.checks import short_repr

__all__ = ["IoReading", "EndEffectorScene", "EndEffectorController", "ANALOG_TOLERANCE"]

#: An analog output within this of the configured fraction shows the state.
ANALOG_TOLERANCE = 0.01


@dataclass(frozen=True)
class IoReading:
    """The driver's I/O at ``stamp`` (robot time); ``flags`` None where the driver reports none."""

    digital_in: Tuple[bool, ...]
    digital_out: Tuple[bool, ...]
    analog_out: Tuple[float, ...]
    flags: Optional[Tuple[bool, ...]] = None
    stamp: float = 0.0

    def shows(self, call: IoCall) -> Optional[bool]:
        """Whether the output of ``call`` has its value (None: this reading does not show it)."""
        values: Optional[Sequence] = {FUN_SET_DIGITAL_OUT: self.digital_out, FUN_SET_FLAG: self.flags,
                                      FUN_SET_ANALOG_OUT: self.analog_out}.get(call.fun)
        if values is None or call.pin >= len(values):
            return None
        if call.fun == FUN_SET_ANALOG_OUT:
            return abs(float(values[call.pin]) - call.state) <= ANALOG_TOLERANCE
        return bool(values[call.pin]) == (call.state == 1.0)

    def undo(self, call: IoCall) -> Optional[IoCall]:
        """The call that sets ``call``'s output back to its value in this reading (None: unknown)."""
        values: Optional[Sequence] = {FUN_SET_DIGITAL_OUT: self.digital_out, FUN_SET_FLAG: self.flags,
                                      FUN_SET_ANALOG_OUT: self.analog_out}.get(call.fun)
        if values is None or call.pin >= len(values):
            return None
        value = float(values[call.pin]) if call.fun == FUN_SET_ANALOG_OUT else float(bool(values[call.pin]))
        return IoCall(call.fun, call.pin, value)


class EndEffectorScene(Protocol):
    """The planning-scene calls the controller needs (a CommanderCore has them)."""

    def attach_object(self, name: str, link: Optional[str] = None, touch_links: Sequence[str] = ()) -> None: ...
    def detach_object(self, name: str) -> None: ...
    def object_names(self) -> List[str]: ...
    def attached_object_names(self) -> List[str]: ...


SetIo = Callable[[int, int, float], Tuple[bool, str]]


class EndEffectorController:
    """The commands of one robot config over a driver's ``set_io(fun, pin, state) -> (ok, why)``
    and ``read_io() -> IoReading or None`` (None before the first reading). Thread-safe: one
    switch at a time."""

    def __init__(self, commands: Mapping[str, EndEffectorCommand], set_io: SetIo,
                 read_io: Callable[[], Optional[IoReading]], scene: EndEffectorScene, *,
                 confirm_timeout: float = 2.0, driver: str = "the driver") -> None:
        self.commands = dict(commands)
        self.set_io = set_io
        self.read_io = read_io
        self.scene = scene
        self.confirm_timeout = float(confirm_timeout)
        self.driver = driver
        self._lock = threading.Lock()
        self._attached: Dict[str, List[str]] = {name: [] for name in self.commands}

    # ------------------------------------------------------------------ queries
    def list(self) -> Dict[str, List[str]]:
        """Command name -> its state names (config order)."""
        return {name: list(c.states) for name, c in self.commands.items()}

    def command(self, name: str) -> EndEffectorCommand:
        """The command ``name`` (UnknownNameError naming it and the known ones)."""
        if not isinstance(name, str) or name not in self.commands:
            raise UnknownNameError("end-effector command", name, tuple(self.commands))
        return self.commands[name]

    def calls(self, command: str, state: str) -> Tuple[IoCall, ...]:
        """The SetIO calls of ``state`` (UnknownNameError for an unknown command or state)."""
        c = self.command(command)
        if not isinstance(state, str) or state not in c.states:
            raise UnknownNameError(f"end-effector command {command!r} state", state, tuple(c.states))
        return c.states[state]

    def state(self, command: str) -> EndEffectorState:
        """What the I/O shows for ``command`` now (state None without a reading or a match)."""
        c = self.command(command)
        reading = self.read_io()
        attached = set(self.scene.attached_object_names())
        with self._lock:
            mine = tuple(n for n in self._attached[command] if n in attached)
        if reading is None:
            return EndEffectorState(command, None, {}, 0.0, mine)
        sensors = {name: pin < len(reading.digital_in) and bool(reading.digital_in[pin])
                   for name, pin in c.sensors.items()}
        return EndEffectorState(command, _matching_state(c, reading), sensors, reading.stamp, mine)

    # ------------------------------------------------------------------ switching
    def switch(self, command: str, state: str, attach_object: Optional[str] = None,
               link: Optional[str] = None, touch_links: Sequence[str] = ()) -> Tuple[bool, str]:
        """Switch ``command`` to ``state`` (see the module docstring): (ok, what happened or why not)."""
        calls = self.calls(command, state)
        detaching = state in self.commands[command].detach
        with self._lock:
            if attach_object is not None:
                self._check_attachable(command, state, attach_object, detaching)
            before = self._first_reading()
            if before is None:
                return False, (f"{command} {state}: no I/O reading from {self.driver} within "
                               f"{self.confirm_timeout:g} s; nothing switched")
            ok, message = self._apply(command, state, calls, before)
            if not ok:
                return False, message
            notes = self._detach(command) if detaching else []
            if attach_object is not None and attach_object not in self._attached[command]:
                try:
                    self.scene.attach_object(attach_object, link, tuple(touch_links))
                except ValueError as exc:
                    return False, f"{message}, but attaching {attach_object!r} failed: {exc}"
                self._attached[command].append(attach_object)
                notes.append(f"attached {attach_object!r}")
        return True, message + "".join(f"; {n}" for n in notes)

    def _check_attachable(self, command: str, state: str, name: str, detaching: bool) -> None:
        if not isinstance(name, str) or not name:
            raise InvalidInputError(f"attach_object: expected an object name, got {short_repr(name)}")
        if detaching:
            raise InvalidInputError(f"attach_object {name!r} with {command} {state!r}, a state that detaches")
        if name in self._attached[command] and name in self.scene.attached_object_names():
            return   # attached through this command already: switching again keeps it
        world = [n for n in self.scene.object_names() if n not in set(self.scene.attached_object_names())]
        if name not in world:
            raise UnknownNameError("world object to attach", name, tuple(world))

    def _first_reading(self) -> Optional[IoReading]:
        deadline = time.monotonic() + self.confirm_timeout
        reading = self.read_io()
        while reading is None and time.monotonic() < deadline:
            time.sleep(0.02)
            reading = self.read_io()
        return reading

    def _apply(self, command: str, state: str, calls: Sequence[IoCall], before: IoReading) -> Tuple[bool, str]:
        """Make the calls; on a refusal undo the earlier ones; then wait for the I/O to show them."""
        for i, call in enumerate(calls):
            ok, why = self._call(call)
            if not ok:
                return False, (f"{command} {state}: {self.driver} refused {call.describe()}: {why}; "
                               + self._undo(calls[:i], before))
        missing = self._wait_shown(calls)
        if not missing:
            return True, f"{command} {state} ({', '.join(c.describe() for c in calls)})"
        return False, (f"{command} {state}: {self.driver} accepted the calls but its I/O does not show "
                       f"{', '.join(missing)} within {self.confirm_timeout:g} s")

    def _wait_shown(self, calls: Sequence[IoCall]) -> List[str]:
        """Wait (at most confirm_timeout) until the I/O shows every call; those it does not show."""
        deadline = time.monotonic() + self.confirm_timeout
        while True:
            reading = self.read_io()
            shown = [reading.shows(c) if reading is not None else False for c in calls]
            if all(s is not False for s in shown) or time.monotonic() >= deadline:
                return [c.describe() for c, s in zip(calls, shown, strict=True) if s is False]
            time.sleep(0.01)

    def _call(self, call: IoCall) -> Tuple[bool, str]:
        try:
            return self.set_io(call.fun, call.pin, call.state)
        except Exception as exc:  # a driver that is gone or hangs is a refusal, named
            return False, f"{type(exc).__name__}: {exc}"

    def _undo(self, done: Sequence[IoCall], before: IoReading) -> str:
        """Set the outputs of ``done`` back to ``before``'s; returns once the I/O shows it (bounded:
        the caller's state query right after must not see the half-switched outputs: the I/O lags
        the service call), saying what was undone and what was not."""
        if not done:
            return "nothing switched"
        restored, failed, undone = [], [], []
        for call in reversed(done):
            undo = before.undo(call)
            if undo is not None and self._call(undo)[0]:
                restored.append(undo.describe())
                undone.append(undo)
            else:
                failed.append(call.describe())
        text = f"undone: {', '.join(restored)}" if restored else ""
        unseen = self._wait_shown(undone) if undone else []
        if unseen:
            text += f" (the I/O does not show {', '.join(unseen)} within {self.confirm_timeout:g} s)"
        return text + (f"{'; ' if text else ''}could NOT undo {', '.join(failed)}" if failed else "")

    def _detach(self, command: str) -> List[str]:
        attached = set(self.scene.attached_object_names())
        notes = []
        for name in self._attached[command]:
            if name in attached:
                try:
                    self.scene.detach_object(name)
                    notes.append(f"detached {name!r}")
                except ValueError as exc:   # removed meanwhile: nothing left to detach
                    notes.append(f"{name!r} not detached: {exc}")
        self._attached[command] = []
        return notes


def _matching_state(command: EndEffectorCommand, reading: IoReading) -> Optional[str]:
    """The first state whose readable outputs all show its values (None if none does)."""
    for name, calls in command.states.items():
        shown = [reading.shows(c) for c in calls]
        if any(s is not None for s in shown) and all(s is not False for s in shown):
            return name
    return None
