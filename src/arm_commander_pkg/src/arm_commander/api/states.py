"""States of the GeneralCommander and the outcome record of one command.

The lifecycle (report section 5.1): INIT until the commander has a robot state, then READY.
A move makes it BUSY; the command ends in SUCCEEDED, ABORTED (cancelled, preempted, stopped by
the robot's safety) or ERROR (the command was invalid or could not be planned). `reset_state()`
returns from a final state to READY. Only one command is active at a time.
"""
from __future__ import annotations

import dataclasses
import enum
import time
from dataclasses import dataclass, field
from typing import Optional


class GeneralCommanderStates(enum.Enum):
    """Commander lifecycle states. Outcome details live in CommandOutcome, not on the enum."""

    INIT = "INIT"
    READY = "READY"
    BUSY = "BUSY"
    SUCCEEDED = "SUCCEEDED"
    ABORTED = "ABORTED"
    ERROR = "ERROR"

    @property
    def is_final(self) -> bool:
        """True for the states a command ends in."""
        return self in FINAL_STATES


FINAL_STATES = frozenset({GeneralCommanderStates.SUCCEEDED, GeneralCommanderStates.ABORTED,
                          GeneralCommanderStates.ERROR})


class CommanderErrorCode(enum.IntEnum):
    """Why a command ended; SUCCESS for a completed one. Mirrors the move action's codes."""

    SUCCESS = 0
    INVALID_INPUT = 1        # NaN, wrong lengths, unknown names, malformed targets
    UNKNOWN_NAME = 2         # named pose, frame, object or link not known
    UNREACHABLE = 3          # no IK solution / out of the workspace
    COLLISION = 4            # target or path in collision
    PLANNING_FAILED = 5      # planner found no path in time
    CONSTRAINT_VIOLATED = 6
    CARTESIAN_INCOMPLETE = 7 # linear path only partly achievable
    CANCELLED = 8            # abort_move() or a cancelled goal
    EXECUTION_FAILED = 9     # the driver aborted (tolerances, protective stop, e-stop)
    NOT_READY = 10           # a command while another is active or before reset_state()
    TIMEOUT = 11
    INTERNAL = 12


@dataclass
class CommandOutcome:
    """The record of one command: what was asked, how it ended, with which message.

    Each command gets its own record, so a later command never overwrites the outcome an
    earlier caller is looking at.
    """

    command_id: int
    description: str
    state: GeneralCommanderStates = GeneralCommanderStates.BUSY
    error_code: CommanderErrorCode = CommanderErrorCode.SUCCESS
    message: str = ""
    planning_time: float = 0.0
    execution_time: float = 0.0
    started_wall: float = field(default_factory=time.monotonic)
    ended_wall: Optional[float] = None

    @property
    def done(self) -> bool:
        return self.state.is_final

    def copy(self) -> "CommandOutcome":
        """A snapshot of this record (callers get snapshots, so nobody mutates the commander's)."""
        return dataclasses.replace(self)

    def __str__(self) -> str:
        code = self.error_code.name
        return f"command #{self.command_id} {self.description!r}: {self.state.name} [{code}] {self.message}".rstrip()


class CommanderError(Exception):
    """Base class of the errors the GeneralCommander raises (bad input raises ValueError)."""


class CommanderBusyError(CommanderError):
    """A command was issued while the commander was not READY (BUSY with another command, still
    INIT, or in a final state that `reset_state()` has not cleared). Nothing was started.

    Attributes:
        state: the commander state at the time of the call.
        active: the outcome record of the command in progress or last finished (or None).
    """

    def __init__(self, message: str, state: GeneralCommanderStates,
                 active: Optional[CommandOutcome] = None):
        super().__init__(message)
        self.state = state
        self.active = active


class CommanderTimeoutError(CommanderError):
    """A wait of the commander (ready, busy end) ran out of time."""
