"""The pick-and-place tasks and the validation of their parameters.

Task names are the class names, so a client may submit an instance or a plain
`Task(name, parameters)` (as the ROS task server does):

==============  ==============================================  ====================================
task            parameters                                      does
==============  ==============================================  ====================================
PickAllTask     count (objects to handle) and/or time_limit     pick every reachable object and drop
                (s, robot time); release_on_cancel (False)      it in the bin, until `count` objects
                                                                are handled (placed or given up) or
                                                                the time limit
PickObjectTask  object_id (a tracked object); release_on_cancel  pick that object and drop it in the bin
==============  ==============================================  ====================================

A cancel stops the arm at once; a held object stays held (nothing is dropped over the belt)
unless the task was given ``release_on_cancel: true``.

Validators run before anything moves: unknown keys, wrong types, an unknown object id, an object
(or belt) faster than the arm can follow make the task INVALID with the reason.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Optional

from pickplace.targets import TargetBook
from task_trees.manager.task import Task

__all__ = ["PickAllTask", "PickObjectTask", "TASK_NAMES", "validator_for"]

MAX_COUNT = 100000
MAX_TIME_LIMIT = 7 * 24 * 3600.0


class PickAllTask(Task):
    """Pick and place objects off the belt until `count` are handled or `time_limit` s passed."""

    def __init__(self, count: Optional[int] = None, time_limit: Optional[float] = None, *,
                 release_on_cancel: bool = False) -> None:
        parameters: dict = {"release_on_cancel": release_on_cancel}
        if count is not None:
            parameters["count"] = count
        if time_limit is not None:
            parameters["time_limit"] = time_limit
        super().__init__(parameters=parameters)


class PickObjectTask(Task):
    """Pick and place one tracked object."""

    def __init__(self, object_id: int, *, release_on_cancel: bool = False) -> None:
        super().__init__(parameters={"object_id": object_id, "release_on_cancel": release_on_cancel})


TASK_NAMES = ("PickAllTask", "PickObjectTask")


def _unknown(parameters: Mapping[str, Any], known: tuple) -> Optional[str]:
    unknown = sorted(str(k) for k in parameters if k not in known)
    return f"unknown parameter(s) {unknown} (known: {', '.join(known)})" if unknown else None


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _release(parameters: Mapping[str, Any]) -> Optional[str]:
    value = parameters.get("release_on_cancel", False)
    return None if isinstance(value, bool) else f"release_on_cancel: expected true or false, got {value!r}"


def _speed_check(book: TargetBook, max_speed: float) -> Optional[str]:
    speed = book.belt.belt_speed() if book.belt is not None else None
    if speed is not None and abs(speed) > max_speed:
        return (f"the belt moves at {abs(speed):.3f} m/s, faster than the arm can follow "
                f"({max_speed:g} m/s): nothing moved")
    return None


def validator_for(task_name: str, book: TargetBook) -> Callable[[Mapping[str, Any]], Optional[str]]:
    """The parameter validator of a task: None if valid, else the reason."""
    max_speed = book.settings.tracking.max_target_speed
    if task_name == "PickAllTask":
        def validate_all(parameters: Mapping[str, Any]) -> Optional[str]:
            problem = _unknown(parameters, ("count", "time_limit", "release_on_cancel")) or _release(parameters)
            if problem:
                return problem
            count, limit = parameters.get("count"), parameters.get("time_limit")
            if count is None and limit is None:
                return "give count (objects to handle) and/or time_limit (s): the task would never end"
            if count is not None and not (_is_int(count) and 0 < count <= MAX_COUNT):
                return f"count: expected a whole number in [1, {MAX_COUNT}], got {count!r}"
            if limit is not None and not (isinstance(limit, (int, float)) and not isinstance(limit, bool)
                                          and math.isfinite(limit) and 0 < limit <= MAX_TIME_LIMIT):
                return f"time_limit: expected seconds in (0, {MAX_TIME_LIMIT:g}], got {limit!r}"
            return _speed_check(book, max_speed)
        return validate_all
    if task_name == "PickObjectTask":
        def validate_one(parameters: Mapping[str, Any]) -> Optional[str]:
            problem = _unknown(parameters, ("object_id", "release_on_cancel")) or _release(parameters)
            if problem:
                return problem
            object_id = parameters.get("object_id")
            if not isinstance(object_id, int) or isinstance(object_id, bool):
                return f"object_id: expected the id of a tracked object (a whole number), got {object_id!r}"
            target = book.get(object_id)
            open_ids = [t.id for t in book.open_targets()]
            if target is None:
                return f"object_id: no object {object_id} is tracked (open: {open_ids or 'none'}): nothing moved"
            if target.record.handled or target.id not in open_ids:
                return (f"object_id: object {object_id} is {target.state} "
                        f"({target.record.missed or 'placed' if target.record.handled else 'taken'}): nothing moved")
            if target.speed > max_speed:
                return (f"object {object_id} moves at {target.speed:.3f} m/s, faster than the arm can follow "
                        f"({max_speed:g} m/s): nothing moved")
            return None
        return validate_one
    raise ValueError(f"no pick-and-place task named {task_name!r} (known: {', '.join(TASK_NAMES)})")
