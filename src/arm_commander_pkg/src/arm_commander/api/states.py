"""States of the GeneralCommander and the outcome record of one command.

The lifecycle (report section 5.1): INIT until the commander has a robot state, then READY.
A move makes it BUSY; the command ends in SUCCEEDED, ABORTED (as the published arm_commander: the
input was bad, it could not be planned, it was cancelled or preempted, the driver or the robot's
safety stopped it) or ERROR (the system failed: no robot state or driver, an internal error). `reset_state()`
returns from a final state to READY. Only one command is active at a time.
"""
from __future__ import annotations

import copy
import dataclasses
import enum
import time
from dataclasses import dataclass, field
from typing import Any, List, Optional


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

    @property
    def message(self) -> str:
        """Not here (a deliberate difference): the published arm_commander wrote the last outcome's
        message onto the shared enum member (``state.message``), which every commander of the
        process overwrote. Raises AttributeError naming ours: ``get_latest_outcome().message``."""
        raise AttributeError(f"GeneralCommanderStates.{self.name}.message: the published arm_commander kept the "
                             "last outcome's message on the shared enum member; here each command has its own "
                             "record: read commander.get_latest_outcome().message (or the CommandOutcome a move "
                             "returns)")


FINAL_STATES = frozenset({GeneralCommanderStates.SUCCEEDED, GeneralCommanderStates.ABORTED,
                          GeneralCommanderStates.ERROR})


class CommanderErrorCode(enum.IntEnum):
    """Why a command ended; SUCCESS for a completed one.

    The values are those of MoveIt's ``moveit_msgs/MoveItErrorCodes`` (SUCCESS = 1, FAILURE =
    99999, negative values for failures), so a program ported from the published arm_commander
    that compares codes with MoveItErrorCodes keeps working. Our names come first; MoveIt's
    names of the same value are aliases (``CommanderErrorCode.NO_IK_SOLUTION is UNREACHABLE``),
    and MoveIt's other codes are members too, so every MoveIt value converts.

    Codes of ours without a MoveIt counterpart lie outside MoveIt's range, at -1001 and below:
    UNKNOWN_NAME (-1001), CARTESIAN_INCOMPLETE (-1002), NOT_READY (-1003).
    """

    SUCCESS = 1
    INVALID_INPUT = -16        # NaN, wrong lengths, malformed targets (MoveIt: INVALID_GOAL_CONSTRAINTS)
    UNKNOWN_NAME = -1001       # named pose, frame, object or link not known
    UNREACHABLE = -31          # no IK solution / out of the workspace (MoveIt: NO_IK_SOLUTION)
    COLLISION = -12            # target or path in collision (MoveIt: GOAL_IN_COLLISION)
    PLANNING_FAILED = -1       # planner found no path in time
    CONSTRAINT_VIOLATED = -13  # (MoveIt: GOAL_VIOLATES_PATH_CONSTRAINTS)
    CARTESIAN_INCOMPLETE = -1002  # linear path only partly achievable
    CANCELLED = -7             # abort_move() or a cancelled goal (MoveIt: PREEMPTED)
    EXECUTION_FAILED = -4      # the driver aborted: tolerances, protective stop (MoveIt: CONTROL_FAILED)
    NOT_READY = -1003          # a command while another is active, no robot state, no driver
    TIMEOUT = -6               # (MoveIt: TIMED_OUT)
    INTERNAL = 99999           # (MoveIt: FAILURE)
    # MoveIt's names of the same values (aliases).
    INVALID_GOAL_CONSTRAINTS = -16
    NO_IK_SOLUTION = -31
    GOAL_IN_COLLISION = -12
    GOAL_VIOLATES_PATH_CONSTRAINTS = -13
    PREEMPTED = -7
    CONTROL_FAILED = -4
    TIMED_OUT = -6
    FAILURE = 99999
    # MoveIt's remaining codes (we do not produce them; here so that every MoveIt value converts).
    INVALID_MOTION_PLAN = -2
    MOTION_PLAN_INVALIDATED_BY_ENVIRONMENT_CHANGE = -3
    UNABLE_TO_AQUIRE_SENSOR_DATA = -5
    START_STATE_IN_COLLISION = -10
    START_STATE_VIOLATES_PATH_CONSTRAINTS = -11
    GOAL_CONSTRAINTS_VIOLATED = -14
    INVALID_GROUP_NAME = -15
    INVALID_ROBOT_STATE = -17
    INVALID_LINK_NAME = -18
    INVALID_OBJECT_NAME = -19
    FRAME_TRANSFORM_FAILURE = -21
    COLLISION_CHECKING_UNAVAILABLE = -22
    ROBOT_STATE_STALE = -23
    SENSOR_INFO_STALE = -24
    COMMUNICATION_FAILURE = -25
    START_STATE_INVALID = -26
    GOAL_STATE_INVALID = -27
    UNRECOGNIZED_GOAL_TYPE = -28
    CRASH = -29
    ABORT = -30

    @property
    def val(self) -> int:
        """The value, as the ``val`` field of the MoveItErrorCodes message the published
        ``get_error_code()`` returned (``commander.get_error_code().val == MoveItErrorCodes.SUCCESS``)."""
        return int(self)

    @property
    def failure_state(self) -> "GeneralCommanderStates":
        """The final state of a command that ended with this (failure) code.

        As the published arm_commander: a move that cannot be planned, whose input is bad, or
        that was cancelled or stopped ends ABORTED. ERROR is kept for failures of the system
        rather than of the command (NOT_READY: no robot state, no driver, busy; INTERNAL: an
        unexpected exception), where the published one ended ERROR for the unexpected goal
        statuses (rejected, lost). SUCCESS gives SUCCEEDED.
        """
        if self is CommanderErrorCode.SUCCESS:
            return GeneralCommanderStates.SUCCEEDED
        if self in (CommanderErrorCode.NOT_READY, CommanderErrorCode.INTERNAL):
            return GeneralCommanderStates.ERROR
        return GeneralCommanderStates.ABORTED


#: Codes of ours outside MoveIt's range (documented in the CommanderErrorCode docstring).
EXTRA_ERROR_CODES = frozenset({CommanderErrorCode.UNKNOWN_NAME, CommanderErrorCode.CARTESIAN_INCOMPLETE,
                               CommanderErrorCode.NOT_READY})


@dataclass
class CommandOutcome:
    """The record of one command: what was asked, how it ended, with which message.

    Each command gets its own record, so a later command never overwrites the outcome an
    earlier caller is looking at.

    Where the published arm_commander's move returned its target pose, the outcome carries it
    (computed when the command was issued, None components filled in from the pose then):
    ``target`` (a PoseStamped in the reference frame; for displacements and multi-waypoint moves
    in the planning frame), and, so that code written for the published return value works
    unchanged, ``pose`` and ``header`` (as a PoseStamped's) and ``position`` / ``orientation``
    (as a Pose's). ``waypoints``: the waypoint Poses of a multi-waypoint move in the planning
    frame, the start pose first (the published return value). Named and joint moves have no
    target (the published ones returned None): reading ``pose`` then raises AttributeError
    saying so. Unlike the published return value, the outcome is never None: read ``state``.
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
    target: Any = None                      # PoseStamped (api.poses) or None
    waypoints: Optional[List[Any]] = None   # Poses, start first (multi-waypoint moves)

    @property
    def done(self) -> bool:
        return self.state.is_final

    def _target(self) -> Any:
        if self.target is None:
            raise AttributeError(f"command #{self.command_id} {self.description!r} has no target pose (the "
                                 "published move_to_named_pose / move_to_joint_pose returned None)")
        return self.target

    @property
    def pose(self) -> Any:
        """The target Pose (as ``PoseStamped.pose`` of the published return value)."""
        return self._target().pose

    @property
    def header(self) -> Any:
        """The target's Header (its ``frame_id`` is the target's frame)."""
        return self._target().header

    @property
    def position(self) -> Any:
        """The target position (as ``Pose.position``)."""
        return self._target().pose.position

    @property
    def orientation(self) -> Any:
        """The target orientation quaternion (as ``Pose.orientation``)."""
        return self._target().pose.orientation

    def copy(self) -> "CommandOutcome":
        """A snapshot of this record (callers get snapshots, so nobody mutates the commander's)."""
        return dataclasses.replace(self, target=copy.deepcopy(self.target), waypoints=copy.deepcopy(self.waypoints))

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
