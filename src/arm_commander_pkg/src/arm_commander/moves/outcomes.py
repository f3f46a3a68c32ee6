"""The one result-code table of moves (ROS-free): planner, cartesian-path, driver and exception
outcomes -> :class:`~arm_commander.api.states.CommanderErrorCode` and the final
:class:`~arm_commander.api.states.GeneralCommanderStates`.

Both cores (in-process and the commander node, hence the ROS core) end their moves through this
table, and the node's services answer with :func:`error_code_of`, so a client sees one code for
one cause whichever core runs the move.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

from arm_commander.api.poses import TargetError
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.moves.execution import ExecutionStatus, StaleStateError
from arm_commander.planning.cartesian import CartesianStatus
from arm_commander.planning.errors import (
    CollisionError,
    InvalidInputError,
    JointLimitError,
    PlanningFailedError,
    UnknownNameError,
    UnreachableError,
)
from arm_commander.planning.planner import PlanStatus

__all__ = ["plan_code", "cartesian_code", "error_code_of", "failure_state", "ExecutionOutcome",
           "EXECUTION_OUTCOMES", "REST_CHECKED", "DRIVER_ERROR_NAMES", "driver_error_text"]

S, C = GeneralCommanderStates, CommanderErrorCode


# ------------------------------------------------------------------------------ planning
def plan_code(status: PlanStatus, reason: str) -> CommanderErrorCode:
    """The code of a failed MotionPlanner.plan (its status and reason text)."""
    if status in (PlanStatus.INVALID_GOAL, PlanStatus.INVALID_START):
        if "collision" in reason:
            return C.COLLISION
        if "path constraint" in reason:
            return C.CONSTRAINT_VIOLATED
        return C.UNREACHABLE
    if status is PlanStatus.UNREACHABLE:
        return C.UNREACHABLE
    if status is PlanStatus.CANCELLED:
        return C.CANCELLED
    return C.PLANNING_FAILED


_CARTESIAN_CODES: Dict[CartesianStatus, CommanderErrorCode] = {
    CartesianStatus.COLLISION: C.COLLISION, CartesianStatus.CONSTRAINT: C.CONSTRAINT_VIOLATED,
    CartesianStatus.UNREACHABLE: C.UNREACHABLE, CartesianStatus.JOINT_LIMIT: C.UNREACHABLE,
    CartesianStatus.CANCELLED: C.CANCELLED}


def cartesian_code(status: CartesianStatus) -> CommanderErrorCode:
    """The code of a cartesian path that stopped short (CARTESIAN_INCOMPLETE by default)."""
    return _CARTESIAN_CODES.get(status, C.CARTESIAN_INCOMPLETE)


def failure_state(code: CommanderErrorCode) -> GeneralCommanderStates:
    """The final state of a move that ended before execution (``CommanderErrorCode.failure_state``:
    ABORTED for bad input, planning failures and cancels, as the published arm_commander; ERROR
    for NOT_READY and INTERNAL)."""
    return C(code).failure_state


def error_code_of(exc: BaseException) -> CommanderErrorCode:
    """The code of an exception raised by the move group, the planning library or a target check."""
    from arm_commander.moves.resolve import MoveError

    if isinstance(exc, MoveError):
        return exc.code
    if isinstance(exc, StaleStateError):
        return C.NOT_READY
    if isinstance(exc, UnknownNameError):
        return C.UNKNOWN_NAME
    if isinstance(exc, (UnreachableError, JointLimitError)):
        return C.UNREACHABLE
    if isinstance(exc, CollisionError):
        return C.COLLISION
    if isinstance(exc, PlanningFailedError):
        return C.PLANNING_FAILED
    if isinstance(exc, (TargetError, InvalidInputError, ValueError, TypeError, KeyError)):
        return C.INVALID_INPUT
    if isinstance(exc, TimeoutError):
        return C.TIMEOUT
    return C.INTERNAL


# ------------------------------------------------------------------------------ execution
@dataclass(frozen=True)
class ExecutionOutcome:
    """How a move ends for one ExecutionStatus: its state and code, whether the arm moved, and
    the result message (``{message}``: the executor's text)."""

    state: GeneralCommanderStates
    code: CommanderErrorCode
    moved: bool
    text: str


EXECUTION_OUTCOMES: Dict[ExecutionStatus, ExecutionOutcome] = {
    ExecutionStatus.SUCCEEDED: ExecutionOutcome(S.SUCCEEDED, C.SUCCESS, True, "{message}"),
    ExecutionStatus.CANCELLED: ExecutionOutcome(S.ABORTED, C.CANCELLED, True, "aborted: the arm was stopped"),
    ExecutionStatus.REJECTED: ExecutionOutcome(S.ERROR, C.EXECUTION_FAILED, False,
                                               "the robot refused the trajectory: {message}"),
    ExecutionStatus.ABORTED: ExecutionOutcome(S.ABORTED, C.EXECUTION_FAILED, True, "execution aborted: {message}"),
    ExecutionStatus.TIMEOUT: ExecutionOutcome(S.ABORTED, C.TIMEOUT, True, "{message}"),
    ExecutionStatus.UNAVAILABLE: ExecutionOutcome(S.ERROR, C.NOT_READY, False, "{message}"),
    ExecutionStatus.ROBOT_STOPPED: ExecutionOutcome(S.ABORTED, C.EXECUTION_FAILED, False,
                                                    "execution aborted: {message}"),
    # Not rest-checked: no joint state will come from a dead driver; the result goes out at once.
    ExecutionStatus.DRIVER_LOST: ExecutionOutcome(S.ERROR, C.EXECUTION_FAILED, True, "execution aborted: {message}"),
}

#: control_msgs/FollowJointTrajectoryResult error codes (the real driver's and the sim's).
DRIVER_ERROR_NAMES: Dict[int, str] = {0: "SUCCESSFUL", -1: "INVALID_GOAL", -2: "INVALID_JOINTS",
                                      -3: "OLD_HEADER_TIMESTAMP", -4: "PATH_TOLERANCE_VIOLATED",
                                      -5: "GOAL_TOLERANCE_VIOLATED"}


def driver_error_text(code: int, text: str) -> str:
    """The driver's result as one text: ``"PATH_TOLERANCE_VIOLATED (-4): <its error_string>"``
    (just ``text`` for SUCCESSFUL)."""
    if not code:
        return text
    name = DRIVER_ERROR_NAMES.get(int(code), "unknown error code")
    return f"{name} ({int(code)}): {text}" if text else f"{name} ({int(code)})"

#: After these the move ends only once a joint state shows the arm at rest (it may have moved).
REST_CHECKED = frozenset({ExecutionStatus.SUCCEEDED, ExecutionStatus.CANCELLED, ExecutionStatus.ABORTED,
                          ExecutionStatus.TIMEOUT})

#: A move that executed but did not end at rest (or missed its goal tolerances).
NOT_AT_REST = ExecutionOutcome(S.ERROR, C.EXECUTION_FAILED, True, "{message}")
GOAL_MISSED = ExecutionOutcome(S.ABORTED, C.EXECUTION_FAILED, True, "{message}")
