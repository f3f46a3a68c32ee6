"""Errors across the commander node's services: exception -> (error code, message) in the node,
(error code, message) -> the same exception class in the ROS core.

The error codes are :class:`~arm_commander.api.states.CommanderErrorCode` (the move action's
result codes) from the one table in :mod:`arm_commander.moves.outcomes`, so a client sees one
code table for moves and services. The core re-raises the class the in-process
core would raise (UnknownNameError, InvalidInputError, UnreachableError, ...), all ValueErrors
for bad input, with the node's message, which names the offending value.
"""
from __future__ import annotations

import functools
import traceback
from typing import Any, Callable

import rospy

from arm_commander.api.states import CommanderErrorCode
from arm_commander.moves.outcomes import error_code_of
from arm_commander.planning.errors import (
    CollisionError,
    InvalidInputError,
    PlanningFailedError,
    UnknownNameError,
    UnreachableError,
)
from arm_commander.ros.action_util import guarded_service
from arm_commander.validation.checks import short_text

__all__ = ["error_code_of", "raise_for", "service_handler", "CommanderNodeError", "RemoteUnknownNameError",
           "RemoteCollisionError"]

Code = CommanderErrorCode


class RemoteUnknownNameError(UnknownNameError):
    """UnknownNameError re-raised by the ROS core with the node's message."""

    def __init__(self, message: str):  # noqa: D107 (the parent's constructor formats a message)
        Exception.__init__(self, message)
        self.kind, self.name, self.known = "name", None, ()


class RemoteCollisionError(CollisionError):
    def __init__(self, message: str):
        Exception.__init__(self, message)
        self.contacts = ()


class CommanderNodeError(RuntimeError):
    """The commander node failed internally or could not be reached (not a bad-input error)."""


# The exception a client raises for each error code of a node reply (the inverse of error_code_of).
_ERROR_OF_CODE = {
    Code.UNKNOWN_NAME: RemoteUnknownNameError,
    Code.INVALID_INPUT: InvalidInputError,
    Code.UNREACHABLE: UnreachableError,
    Code.COLLISION: RemoteCollisionError,
    Code.PLANNING_FAILED: PlanningFailedError,
    Code.TIMEOUT: TimeoutError,
    Code.NOT_READY: ValueError,
}


def raise_for(code: int, message: str) -> None:
    """Raise the exception class of ``code`` with ``message`` (nothing for SUCCESS)."""
    try:
        code = Code(int(code))
    except ValueError:
        raise CommanderNodeError(f"unknown error code {code}: {message}") from None
    if code is Code.SUCCESS:
        return
    error = _ERROR_OF_CODE.get(code)
    if error is None:
        raise CommanderNodeError(f"{code.name}: {message}")
    raise error(message)


def service_handler(response_cls, what: str) -> Callable:
    """Decorator of a service callback ``fn([self,] request) -> dict of response fields``.

    The dict gets ``success=True, error_code=SUCCESS`` (1) unless it says otherwise; an exception becomes
    ``success=False`` with its error code and message (unexpected ones are logged with the
    traceback). Response classes without success/error_code fields get the dict as is.
    """
    fields = set(response_cls.__slots__)

    def decorate(fn: Callable[[Any], dict]) -> Callable[[Any], Any]:
        @functools.wraps(fn)
        def handler(*args):  # (request) or (self, request)
            try:
                values = fn(*args) or {}
                if "success" in fields:
                    values.setdefault("success", True)
                if "error_code" in fields:
                    values.setdefault("error_code", int(Code.SUCCESS))
                if "message" in fields:
                    values.setdefault("message", "")
                return response_cls(**values)
            except Exception as exc:  # every failure is an answer, never an exception in rospy
                code = error_code_of(exc)
                if code is Code.INTERNAL:
                    rospy.logerr(f"commander: {what} failed: {exc}\n{traceback.format_exc()}")
                values = {}
                if "success" in fields:
                    values["success"] = False
                if "error_code" in fields:
                    values["error_code"] = int(code)
                if "message" in fields:
                    values["message"] = short_text(f"{what}: {exc}" if code is Code.INTERNAL else str(exc))
                return response_cls(**values)
        # The shared wrapper: string bounds of the request, and an answer even if the above fails.
        return guarded_service(response_cls, f"commander: {what}")(handler)
    return decorate
