"""Named end-effector commands of a robot config (``end_effector_commands``), ROS-free.

An end-effector (a suction cup, a gripper) is switched through the robot driver's I/O, as on a
real UR: each *state* of a *command* is a list of ur_msgs/SetIO calls made in order, and each
*sensor* is a digital input read back from the driver's io_states::

    end_effector_commands:
      suction:                                   # command name
        states:                                  # state -> SetIO calls, in order
          "on":  [{fun: 1, pin: 0, state: 1.0}]
          "off": [{fun: 1, pin: 0, state: 0.0}]  # "off" / "open" / "release" detach by default
          "blow": {io: [{fun: 1, pin: 1, state: 1.0}], detach: true}   # long form
        sensors:                                 # name -> digital input pin (True when on)
          held: {digital_in: 0}

``fun`` as ur_msgs/SetIO: 1 digital output (pins 0-7 standard, 8-15 configurable, 16-17 tool;
state 0 or 1), 2 flag (pins 0-31; state 0 or 1; ur_robot_driver does not implement flags and
refuses them), 3 analog output (pins 0-1; state a fraction 0 .. 1). Tool voltage (fun 4) is a
setting of the cell, not an end-effector state, and is not accepted here.

A state ``detach: true`` detaches, once switched, what was attached through its command (the
long form; the short form detaches for the state names of :data:`DETACHING_STATES`).
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict, Mapping, Tuple, Type

from arm_commander.validation.checks import short_repr
from arm_commander.validation.config_loader import ConfigError, from_mapping, key_path, spec

__all__ = ["IoCall", "EndEffectorCommand", "parse_end_effector_commands", "commands_as_dict",
           "FUN_SET_DIGITAL_OUT", "FUN_SET_FLAG", "FUN_SET_ANALOG_OUT", "DETACHING_STATES"]

FUN_SET_DIGITAL_OUT = 1
FUN_SET_FLAG = 2
FUN_SET_ANALOG_OUT = 3
#: fun -> (what it sets, number of pins, what the pins are).
_FUNCTIONS = {FUN_SET_DIGITAL_OUT: ("digital output", 18, "0-7 standard, 8-15 configurable, 16-17 tool"),
              FUN_SET_FLAG: ("flag", 32, "0-31"),
              FUN_SET_ANALOG_OUT: ("analog output", 2, "0-1")}
DIGITAL_INPUTS = 18   # 0-7 standard, 8-15 configurable, 16-17 tool
#: States that detach what their command attached unless their long form says ``detach: false``.
DETACHING_STATES = ("off", "open", "release")


@dataclasses.dataclass(frozen=True)
class IoCall:
    """One ur_msgs/SetIO request (fun, pin, state)."""

    fun: int
    pin: int
    state: float

    def check(self) -> None:
        if self.fun not in _FUNCTIONS:
            known = ", ".join(f"{f} ({w[0]})" for f, w in _FUNCTIONS.items())
            raise ValueError(f"fun {short_repr(self.fun)} is not a SetIO function this config may use (known: {known})")
        what, pins, names = _FUNCTIONS[self.fun]
        if not 0 <= self.pin < pins:
            raise ValueError(f"{what} pin {short_repr(self.pin)} does not exist ({names})")
        if self.fun == FUN_SET_ANALOG_OUT:
            if not 0.0 <= self.state <= 1.0:
                raise ValueError(f"analog output state {short_repr(self.state)} is outside [0, 1]")
        elif self.state not in (0.0, 1.0):
            raise ValueError(f"{what} state {short_repr(self.state)}: expected 0 (off) or 1 (on)")

    def describe(self) -> str:
        what = _FUNCTIONS[self.fun][0]
        return f"{what} {self.pin} = {self.state:g}"


@dataclasses.dataclass(frozen=True)
class _LongState:
    io: Tuple[IoCall, ...] = spec(non_empty=True)
    detach: bool = False


@dataclasses.dataclass(frozen=True)
class _Sensor:
    digital_in: int = spec(non_negative=True, maximum=DIGITAL_INPUTS - 1)


@dataclasses.dataclass(frozen=True)
class _Command:
    states: Dict[str, Any] = spec(non_empty=True)
    sensors: Dict[str, _Sensor] = spec(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class EndEffectorCommand:
    """A validated command: ``states`` (name -> SetIO calls in order), ``detach`` (the states
    that detach what the command attached) and ``sensors`` (name -> digital input pin)."""

    name: str
    states: Mapping[str, Tuple[IoCall, ...]]
    detach: Tuple[str, ...]
    sensors: Mapping[str, int]

    def as_dict(self) -> Dict[str, Any]:
        """The long form (what :func:`parse_end_effector_commands` reads back unchanged)."""
        states = {s: {"io": [dataclasses.asdict(c) for c in calls], "detach": s in self.detach}
                  for s, calls in self.states.items()}
        return {"states": states, "sensors": {n: {"digital_in": pin} for n, pin in self.sensors.items()}}


def _state(value: Any, name: str, source: str, where: str, error: Type[Exception]) -> Tuple[Tuple[IoCall, ...], bool]:
    """(calls, detach) of the short form (a list of calls) or the long form ({io, detach})."""
    if isinstance(value, (list, tuple)):
        if not value:
            raise error(f"{source}: {where}: must not be empty (at least one SetIO call)")
        calls = tuple(from_mapping(IoCall, item, source=source, path=key_path(where, i), error=error)
                      for i, item in enumerate(value))
        return calls, name in DETACHING_STATES
    doc = from_mapping(_LongState, value, source=source, path=where, error=error)
    return doc.io, doc.detach


def _conflicts(calls: Tuple[IoCall, ...]) -> str:
    """A pin set twice to different values within one state ("" if none)."""
    seen: Dict[Tuple[int, int], float] = {}
    for c in calls:
        previous = seen.setdefault((c.fun, c.pin), c.state)
        if previous != c.state:
            return f"{c.describe()} contradicts {_FUNCTIONS[c.fun][0]} {c.pin} = {previous:g} earlier in the same state"
    return ""


def _no_yaml_booleans(body: Any, where: str, source: str, error: Type[Exception]) -> None:
    """YAML 1.1 reads unquoted on/off/yes/no as booleans: say so instead of naming a state True."""
    states = body.get("states") if isinstance(body, Mapping) else None
    for key in states if isinstance(states, Mapping) else ():
        if isinstance(key, bool):
            raise error(f"{source}: {key_path(where, 'states')}: state {key!r} is a YAML boolean "
                        '(unquoted on/off/yes/no): quote the state name, e.g. "on"')


def parse_end_effector_commands(data: Any, source: str = "<dict>", path: str = "end_effector_commands",
                                error: Type[Exception] = ConfigError) -> Dict[str, EndEffectorCommand]:
    """The validated commands of an ``end_effector_commands`` mapping (None/missing: none);
    ``error`` (a ConfigError) names ``source``, the key path and the bad value."""
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise error(f"{source}: {path}: expected a mapping of command names, got {short_repr(data)}")
    out: Dict[str, EndEffectorCommand] = {}
    for name, body in data.items():
        where = key_path(path, str(name))
        if not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name):
            raise error(f"{source}: {where}: a command name is a word without spaces, got {short_repr(name)}")
        _no_yaml_booleans(body, where, source, error)
        doc = from_mapping(_Command, body, source=source, path=where, error=error)
        states: Dict[str, Tuple[IoCall, ...]] = {}
        detach = []
        for state, value in doc.states.items():
            state_where = key_path(key_path(where, "states"), state)
            if not state.strip():
                raise error(f"{source}: {state_where}: a state name must not be empty")
            calls, detaches = _state(value, state, source, state_where, error)
            problem = _conflicts(calls)
            if problem:
                raise error(f"{source}: {state_where}: {problem}")
            states[state] = calls
            if detaches:
                detach.append(state)
        out[name] = EndEffectorCommand(name, states, tuple(detach),
                                       {n: s.digital_in for n, s in doc.sensors.items()})
    return out


def commands_as_dict(commands: Mapping[str, EndEffectorCommand]) -> Dict[str, Any]:
    """The ``end_effector_commands`` document of ``commands`` (long form)."""
    return {name: command.as_dict() for name, command in commands.items()}
