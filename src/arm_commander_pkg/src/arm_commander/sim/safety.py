"""Safety mode of the simulated controller: NORMAL, PROTECTIVE_STOP, ESTOP.

Rules (like a UR controller's safety system):

- A contact, or a call of the stop service, latches PROTECTIVE_STOP (unless in ESTOP).
- The e-stop input True latches ESTOP, whatever the mode. Releasing it (False) does not leave
  ESTOP by itself.
- `reset()` returns to NORMAL, except while the e-stop input is still engaged.
- Only NORMAL accepts motion commands; the refusal message says why and what to do.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Tuple


class SafetyMode(enum.IntEnum):
    """Values of arm_commander_pkg/RobotStatus.mode."""

    NORMAL = 0
    PROTECTIVE_STOP = 1
    ESTOP = 2


@dataclass(frozen=True)
class SafetyStatus:
    """A snapshot of the safety state for the status topic."""

    mode: SafetyMode
    message: str
    estop_engaged: bool


class SafetyState:
    """The latch. Not thread-safe: the driver changes it from its simulation thread only."""

    def __init__(self):
        self.mode = SafetyMode.NORMAL
        self.message = "normal operation"
        self.estop_engaged = False

    @property
    def accepts_motion(self) -> bool:
        """True in NORMAL mode only."""
        return self.mode is SafetyMode.NORMAL

    def status(self) -> SafetyStatus:
        """Current mode, why it was entered, and the e-stop input."""
        return SafetyStatus(self.mode, self.message, self.estop_engaged)

    def refusal(self) -> str:
        """Why a motion command is refused now (empty in NORMAL)."""
        if self.mode is SafetyMode.NORMAL:
            return ""
        hint = ("release the e-stop (publish False) and call the reset service" if self.estop_engaged
                else "call the reset service")
        return f"robot is in {self.mode.name} ({self.message}); {hint} first"

    def protective_stop(self, reason: str) -> bool:
        """Latch PROTECTIVE_STOP for `reason`; True if the mode changed (not in ESTOP / already)."""
        if self.mode is not SafetyMode.NORMAL:
            return False
        self.mode = SafetyMode.PROTECTIVE_STOP
        self.message = reason
        return True

    def set_estop(self, engaged: bool, reason: str = "e-stop pressed") -> bool:
        """Apply the e-stop input; True if the mode changed (entering ESTOP)."""
        self.estop_engaged = bool(engaged)
        if engaged and self.mode is not SafetyMode.ESTOP:
            self.mode = SafetyMode.ESTOP
            self.message = reason
            return True
        return False

    def reset(self) -> Tuple[bool, str]:
        """Try to return to NORMAL; (success, message)."""
        if self.estop_engaged:
            return False, "cannot reset: the e-stop is still engaged (publish False on the e-stop topic first)"
        if self.mode is SafetyMode.NORMAL:
            return True, "already in NORMAL mode"
        previous = self.mode.name
        self.mode = SafetyMode.NORMAL
        self.message = "normal operation"
        return True, f"reset from {previous} to NORMAL"
