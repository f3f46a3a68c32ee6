"""The ROS half of the input-validation kernel: the ONE wrapper of every actionlib goal callback
and the ONE wrapper of every service callback of our nodes (the commander node, the sim
driver node, the task server). It lives under ``validation/ros/`` so that every ROS edge
(``arm_commander/ros/``, ``arm_commander/sim/ros/``, ``task_trees/ros/``) may import it;
:mod:`arm_commander.ros.action_util` re-exports it.

* :func:`guarded_goal`: a goal whose strings are too long (:data:`MAX_STRING_LENGTH`) is
  rejected before the callback runs; any exception the callback raises becomes a rejection
  (goal PENDING or RECALLING) or an abort (ACTIVE or PREEMPTING) with the reason (cut to
  :data:`~arm_commander.validation.checks.TEXT_LIMIT` characters), logged once with its
  traceback. A goal never stays PENDING or RECALLING because its callback failed (actionlib
  itself only logs the exception and leaves the goal PENDING). :func:`fail_goal` does the same
  for a goal's own thread; :func:`guarded_cancel` logs a failing cancel callback.
* :func:`guarded_service`: too-long strings in the request and any exception become the
  service's own error reply (``success``/``ok`` false, the reason in
  ``message``/``answer``/``error_string``) where the service type has such fields; only a
  service without any of them answers with a ROS service error (the exception re-raised).
  :func:`arm_commander.ros.errors.service_handler` (the commander's services) builds on it.
"""
from __future__ import annotations

import functools
import traceback
from typing import Any, Callable, Optional

import actionlib
import genpy
import rospy
from actionlib_msgs.msg import GoalStatus

from arm_commander.validation.checks import short_text

__all__ = ["MAX_STRING_LENGTH", "guarded_goal", "guarded_service", "guarded_cancel", "fail_goal",
           "end_goal_with_error", "error_response", "string_problem"]

#: Longest string field of a goal or service request (4096: a file path's PATH_MAX; names are
#: further limited to 256 characters by ``check_name``).
MAX_STRING_LENGTH = 4096
#: Longest list of sub-messages searched for strings (longer lists are refused by their own bound;
#: a goal callback runs under actionlib's server lock, so the scan must stay short).
_MAX_SCANNED = 1000

_SUCCESS_FIELDS = ("success", "ok")
_TEXT_FIELDS = ("message", "answer", "error_string")



def string_problem(msg: Any, limit: int = MAX_STRING_LENGTH, path: str = "") -> str:
    """Why ``msg`` (a ROS message) is refused: the first string field (or string in a list)
    longer than ``limit`` characters, named by its field path; "" when there is none.

    Lists of numbers are not visited (their own bounds apply); lists of messages are, up to
    1,000 entries."""
    for field in getattr(msg, "__slots__", ()):
        value = getattr(msg, field, None)
        where = f"{path}.{field}" if path else field
        if isinstance(value, str):
            if len(value) > limit:
                return f"{where}: a string of {len(value)} characters, more than the maximum of {limit}"
        elif isinstance(value, (list, tuple)) and value and not isinstance(value[0], (int, float, bool)):
            for i, item in enumerate(value[:_MAX_SCANNED]):
                if isinstance(item, str):
                    if len(item) > limit:
                        return (f"{where}[{i}]: a string of {len(item)} characters, more than the "
                                f"maximum of {limit}")
                elif hasattr(item, "__slots__"):
                    why = string_problem(item, limit, f"{where}[{i}]")
                    if why:
                        return why
        elif hasattr(value, "__slots__") and not isinstance(value, genpy.TVal):
            why = string_problem(value, limit, where)
            if why:
                return why
    return ""


# ---------------------------------------------------------------------------- goal callbacks

ResultOf = Callable[[str], Any]  # reason -> the action's result message


def end_goal_with_error(handle: actionlib.ServerGoalHandle, reason: str, result_of: Optional[ResultOf]) -> str:
    """End ``handle`` with ``reason``: rejected if it is PENDING or RECALLING, aborted if it is
    ACTIVE or PREEMPTING (nothing if it has ended already). Returns the status it ended in ("" if none)."""
    reason = short_text(reason)
    try:
        result = result_of(reason) if result_of is not None else None
    except Exception as exc:  # noqa: BLE001 - a broken result factory must not keep the goal open
        rospy.logerr(f"result message for {reason!r} failed: {exc!r}; sending the default result")
        result = None
    status = handle.get_goal_status().status
    if status in (GoalStatus.PENDING, GoalStatus.RECALLING):
        handle.set_rejected(result, reason)
        return "REJECTED"
    if status in (GoalStatus.ACTIVE, GoalStatus.PREEMPTING):
        handle.set_aborted(result, reason)
        return "ABORTED"
    return ""


def fail_goal(handle: actionlib.ServerGoalHandle, what: str, exc: BaseException, result_of: Optional[ResultOf],
              where: str = "goal thread") -> None:
    """End ``handle`` because of the unexpected ``exc`` (rejected or aborted, see
    :func:`end_goal_with_error`), logging it once with its traceback; never raises."""
    reason = f"{what}: {where} failed: {type(exc).__name__}: {short_text(exc, 600)}"
    try:
        goal_id = handle.get_goal_id().id
    except Exception:  # noqa: BLE001
        goal_id = "?"
    rospy.logerr(f"{reason} (goal {goal_id})\n{''.join(traceback.format_exception(type(exc), exc, exc.__traceback__))}")
    try:
        end_goal_with_error(handle, reason, result_of)
    except Exception:  # noqa: BLE001 - logged; actionlib must not see it
        rospy.logerr(f"{what}: could not end goal {goal_id}:\n{traceback.format_exc()}")


def guarded_cancel(what: str) -> Callable:
    """Decorator of a cancel callback ``fn([self,] handle)``: an exception is logged once with its
    traceback, never raised into actionlib (the goal's own thread still ends it)."""
    def decorate(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def callback(*args: Any) -> Any:
            try:
                return fn(*args)
            except Exception:  # noqa: BLE001
                rospy.logerr(f"{what}: cancel callback failed:\n{traceback.format_exc()}")
                return None
        return callback
    return decorate


def guarded_goal(what: str, result_of: Optional[ResultOf] = None, *,
                 result_attr: Optional[str] = None, string_limit: int = MAX_STRING_LENGTH) -> Callable:
    """Decorator of a goal callback ``fn([self,] handle)`` (see the module docstring).

    ``result_of(reason)`` makes the result message of a failed goal (e.g. state ERROR with the
    reason); ``result_attr`` names a method of ``self`` to use instead (for results needing the
    server's state). ``what`` names the action in the log and the reason."""
    def decorate(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def callback(*args: Any) -> Any:  # (handle) or (self, handle)
            # (handle), (self, handle) or (self, handle, extra...): the goal handle is the argument with a goal id
            handle = next((a for a in args if hasattr(a, "get_goal_id")), args[-1])
            make = getattr(args[0], result_attr) if result_attr and args[0] is not handle else result_of
            try:
                why = string_problem(handle.get_goal(), string_limit)
                if why:
                    rospy.logwarn(f"{what}: goal {handle.get_goal_id().id} rejected: {why}")
                    end_goal_with_error(handle, f"{what}: {why}", make)
                    return None
                return fn(*args)
            except Exception as exc:  # noqa: BLE001 - every goal gets an answer, never an exception in actionlib
                fail_goal(handle, what, exc, make, "goal callback")
                return None
        return callback
    return decorate


# ---------------------------------------------------------------------------- service callbacks

def error_response(response_cls: Any, reason: str, **extra: Any) -> Any:
    """``response_cls`` with success/ok false and ``reason`` in its text field(s) (plus
    ``extra`` fields it has), or None when the response has neither a success nor a text field."""
    fields = set(response_cls.__slots__)
    values = {k: v for k, v in extra.items() if k in fields}
    flags = [f for f in _SUCCESS_FIELDS if f in fields]
    texts = [f for f in _TEXT_FIELDS if f in fields]
    if not flags and not texts:
        return None
    for f in flags:
        values[f] = False
    for f in texts:
        values[f] = short_text(reason)
    return response_cls(**values)


def guarded_service(response_cls: Any, what: str, *, string_limit: int = MAX_STRING_LENGTH) -> Callable:
    """Decorator of a service callback ``fn([self,] request) -> response`` (see the module
    docstring). Unexpected exceptions are logged once with their traceback."""
    def decorate(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def handler(*args: Any) -> Any:  # (request) or (self, request)
            why = string_problem(args[-1], string_limit)
            if why:
                response = error_response(response_cls, f"{what}: {why}")
                if response is not None:
                    return response
                raise rospy.ServiceException(f"{what}: {why}")
            try:
                return fn(*args)
            except Exception as exc:  # noqa: BLE001 - an answer, not an exception in rospy
                reason = f"{what} failed: {type(exc).__name__}: {short_text(exc, 600)}"
                rospy.logerr(f"{reason}\n{traceback.format_exc()}")
                response = error_response(response_cls, reason)
                if response is None:
                    raise rospy.ServiceException(short_text(reason)) from None
                return response
        return handler
    return decorate

