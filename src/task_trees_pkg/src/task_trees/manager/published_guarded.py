"""`GuardedTaskTreesManager`: the published manager with a global guard and a task guard.

Polarity, exactly as published: a guard condition function returns True while all is well and
False to activate the guard (`set_global_guard_condition_fn(lambda: not estop_pressed)`). Our
TaskManager's e-stop source has the opposite sense (True = asserted); this layer inverts it.

* global guard False -> our latching global guard trips: every branch stops (a running command
  is aborted without blocking), the current task ends GUARD_ABORTED, submissions are refused;
* task guard False -> the task branches stop (priority branches go on), the current task ends
  GUARD_ABORTED, submissions are refused;
* `guard_reset=True` (default): an activated guard stays activated until `reset_guard()`,
  which refuses while a condition is still False; `guard_reset=False`: a guard deactivates by
  itself once its condition is True again.

Differences: a condition function that raises activates the guard (published: the exception
ended the tick thread); `reset_guard()` returns whether it reset (published: None).
"""
from __future__ import annotations

import logging
from typing import Any, Callable, Optional

from task_trees.manager.published_manager import TaskTreesManager
from task_trees.manager.task import Task, TaskStates

_log = logging.getLogger("task_trees.published")
GuardFn = Optional[Callable[[], Any]]


class GuardedTaskTreesManager(TaskTreesManager):
    """The published guarded manager (see the module docstring); keywords as TaskTreesManager."""

    def __init__(self, arm_commander: Any, guard_reset: bool = True, **kwargs: Any) -> None:
        self.guard_reset = bool(guard_reset)
        self.custom_global_guard_condition_fn: GuardFn = None
        self.custom_task_guard_condition_fn: GuardFn = None
        self.task_guard_activated = False
        super().__init__(arm_commander, **kwargs)
        self.task_manager.add_tick_hooks(before=self._guards_before_tick, after=self._guards_after_tick)

    # -- the guard conditions ------------------------------------------------------------------
    def set_global_guard_condition_fn(self, global_guard_condition_fn: GuardFn) -> None:
        """The function that returns False to activate the global guard (None: no condition)."""
        self.custom_global_guard_condition_fn = _check_fn(global_guard_condition_fn, "global_guard_condition_fn")

    def set_task_guard_condition_fn(self, task_guard_condition_fn: GuardFn) -> None:
        """The function that returns False to activate the task guard (None: no condition)."""
        self.custom_task_guard_condition_fn = _check_fn(task_guard_condition_fn, "task_guard_condition_fn")

    @property
    def global_guard_activated(self) -> bool:
        return self.task_manager.guard_tripped

    def is_global_guard_activated(self) -> bool:
        """True while the global guard is activated."""
        return self.task_manager.guard_tripped

    def is_task_guard_activated(self) -> bool:
        """True while the task guard is activated."""
        return self.task_guard_activated

    def reset_guard(self) -> bool:
        """Deactivate both guards; refused (warning, False) while a condition is still False."""
        for fn in (self.custom_global_guard_condition_fn, self.custom_task_guard_condition_fn):
            if fn is not None and not _holds(fn):
                _log.warning("%s.reset_guard(): a guard condition is still False; the guard stays activated",
                             type(self).__name__)
                return False
        self.task_guard_activated = False
        return self.task_manager.reset_guard()

    def submit_task(self, the_task: Task) -> bool:
        """As TaskTreesManager.submit_task; False while a guard is activated (published)."""
        if self.task_guard_activated:
            _log.error("%s.submit_task(%s) refused: the task guard is activated; call reset_guard() first",
                       type(self).__name__, getattr(the_task, "id", the_task))
            return False
        return super().submit_task(the_task)

    # -- wiring into our TaskManager -------------------------------------------------------------
    def _estop_source(self) -> Optional[Callable[[], bool]]:
        return self._global_guard_asserted

    def _global_guard_asserted(self) -> bool:
        """Our e-stop source: True (asserted) when the published condition returns False."""
        fn = self.custom_global_guard_condition_fn
        return fn is not None and not fn()   # an exception trips our guard (GlobalGuard.poll)

    def _task_guard_clear(self) -> bool:
        """The extra guard condition of every task branch: False once the task guard is activated."""
        return not self.task_guard_activated

    def _task_branch_guard(self) -> tuple:
        return self._task_guard_clear, TaskStates.GUARD_ABORTED

    def _guards_before_tick(self) -> None:
        if not self.guard_reset and self.task_manager.guard_tripped:
            self.task_manager.reset_guard()   # refused while the condition still activates it
        fn = self.custom_task_guard_condition_fn
        clear = fn is None or _holds(fn)
        if not clear:
            self.task_guard_activated = True
        elif not self.guard_reset:
            self.task_guard_activated = False

    def _guards_after_tick(self) -> None:
        if not self.task_guard_activated:
            return
        task = self.task_manager.current_task
        if task is not None:   # a WORKING task was ended by its branch's TaskGuard in the tick
            task.complete_if(frozenset({TaskStates.SUBMITTED}), TaskStates.GUARD_ABORTED,
                             "aborted by the task guard before it started")


def _check_fn(fn: GuardFn, what: str) -> GuardFn:
    if fn is not None and not callable(fn):
        raise TypeError(f"GuardedTaskTreesManager: {what} must be a function returning a bool, got {fn!r}")
    return fn


def _holds(fn: Callable[[], Any]) -> bool:
    try:
        return bool(fn())
    except Exception as exc:  # noqa: BLE001 - a failing guard condition counts as False (safe side)
        _log.error("guard condition %r raised %s: %s (counts as False)", fn, type(exc).__name__, exc)
        return False
