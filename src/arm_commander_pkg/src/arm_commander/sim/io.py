"""Digital and analog I/O of the simulated UR controller, without ROS.

Pins as ur_robot_driver numbers them in ur_msgs/SetIO and IOStates: digital outputs 0-7
standard, 8-15 configurable, 16-17 tool; analog outputs 0-1 (a fraction 0 .. 1); tool voltage
0, 12 or 24 V. `set_io` answers like the driver's service: False for a function it does not
support (flags) or a pin / value the controller refuses. Digital inputs are sim-only settable
(`set_digital_input`) so a test can play the part of the cell's sensors.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

FUN_SET_DIGITAL_OUT = 1
FUN_SET_FLAG = 2
FUN_SET_ANALOG_OUT = 3
FUN_SET_TOOL_VOLTAGE = 4

DIGITAL_PINS = 18   # 0-7 standard, 8-15 configurable, 16-17 tool
ANALOG_PINS = 2
TOOL_VOLTAGES = (0, 12, 24)


@dataclass(frozen=True)
class IOSnapshot:
    """What io_states reports."""

    digital_in: Tuple[bool, ...]
    digital_out: Tuple[bool, ...]
    analog_in: Tuple[float, ...]
    analog_out: Tuple[float, ...]
    tool_voltage: int


class IOState:
    """The pins. Not thread-safe (the driver's state lock guards it)."""

    def __init__(self):
        self.digital_in = [False] * DIGITAL_PINS
        self.digital_out = [False] * DIGITAL_PINS
        self.analog_in = [0.0] * ANALOG_PINS
        self.analog_out = [0.0] * ANALOG_PINS
        self.tool_voltage = 0

    def snapshot(self) -> IOSnapshot:
        """A copy for publishing."""
        return IOSnapshot(tuple(self.digital_in), tuple(self.digital_out), tuple(self.analog_in),
                          tuple(self.analog_out), self.tool_voltage)

    def set_io(self, fun: int, pin: int, state: float) -> Tuple[bool, str]:
        """ur_msgs/SetIO semantics; (success, message naming the refusal)."""
        if fun == FUN_SET_DIGITAL_OUT:
            if not 0 <= pin < DIGITAL_PINS:
                return False, f"digital output pin {pin} does not exist (0-7 standard, 8-15 configurable, 16-17 tool)"
            if state not in (0.0, 1.0):
                return False, f"digital output state {state!r}: expected 0 (STATE_OFF) or 1 (STATE_ON)"
            self.digital_out[pin] = state == 1.0
            return True, f"digital output {pin} {'on' if state == 1.0 else 'off'}"
        if fun == FUN_SET_ANALOG_OUT:
            if not 0 <= pin < ANALOG_PINS:
                return False, f"analog output pin {pin} does not exist (0-1)"
            if not (math.isfinite(state) and 0.0 <= state <= 1.0):
                return False, f"analog output value {state!r} is outside [0, 1]"
            self.analog_out[pin] = float(state)
            return True, f"analog output {pin} = {state:g}"
        if fun == FUN_SET_TOOL_VOLTAGE:
            if state not in TOOL_VOLTAGES:
                return False, f"tool voltage {state!r}: expected 0, 12 or 24"
            self.tool_voltage = int(state)
            return True, f"tool voltage {int(state)} V"
        return False, f"Cannot execute function {fun}. This is not (yet) supported."

    def set_digital_input(self, pin: int, state: bool) -> Tuple[bool, str]:
        """Sim-only: what the cell's sensors put on a digital input."""
        if not 0 <= pin < DIGITAL_PINS:
            return False, f"digital input pin {pin} does not exist (0-{DIGITAL_PINS - 1})"
        self.digital_in[pin] = bool(state)
        return True, f"digital input {pin} {'on' if state else 'off'}"
