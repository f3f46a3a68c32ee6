"""`BasicTask`: a task with the published task_trees interface, on our `Task` lifecycle.

A program written for the published `task_trees.task_trees_manager.BasicTask` runs unchanged:
`BasicTask(param)` keeps `param` (positional, as published: NOT the task name), `get_param()`,
`update_state()`, assignable `state` / `result`, `cancel(wait=True) -> bool`,
`wait_for_completion(until_states=None)` (returns the state, blocks without a timeout),
`wait_for_working()`, `get_time_since_submit()`, `get_commander_feedback()`.

Deliberate differences (each logged when it matters):

* `name` is the class name as a string (published: the class object itself);
* a cancelled task ends CANCELLED, a final state (published: CANCELLED was transient and the task
  ended ABORTED with result 'TASK_CANCELLED_BY_CLIENT'); `COMPLETION_STATES` includes CANCELLED;
* completion states are final: a later assignment is refused with a warning (published: overwritten);
* waits without a timeout end when the manager holding the task stops (published: forever).
"""
from __future__ import annotations

import logging
import time
from typing import Any, Iterable, Mapping, Optional

from task_trees.manager.task import COMPLETION_STATES, Task, TaskStates

_log = logging.getLogger("task_trees.published")
_warned: set = set()


def warn_once(key: str, message: str, *args: Any) -> None:
    """Log a published-vs-ours difference once per process (they repeat on every call otherwise)."""
    if key not in _warned:
        _warned.add(key)
        _log.warning(message, *args)


class BasicTask(Task):
    """The published task base class: subclass it, pass the task's parameter (any value) as
    `param`. Its name (what `_add_task_branch(branch, TaskClass)` matches) is the class name.

    `name=` (keyword only) and `parameters=` (a dict, as for `Task`) are ours; `param` is also
    copied into `parameters['param']` for views and validators when it is not None.
    """

    def __init__(self, param: Any = None, *, name: Optional[str] = None,
                 parameters: Optional[Mapping[str, Any]] = None) -> None:
        if type(self) is BasicTask and name is None and isinstance(param, str):
            # Our Task('x') names a task 'x'; the published BasicTask('x') carries the param 'x'.
            _log.warning("BasicTask(%r): %r is the task's param (the published meaning), its name is "
                         "'BasicTask'; to name a task use Task(%r) or BasicTask(name=%r)",
                         param, param, param, param)
        if parameters is not None and not isinstance(parameters, Mapping):
            raise TypeError(f"BasicTask: parameters must be a mapping, got {type(parameters).__name__}")
        merged = dict(parameters or {})
        if param is not None:
            merged.setdefault("param", param)
        super().__init__(name, merged)
        self.param = param

    # -- the published client API ----------------------------------------------------------------
    def get_param(self) -> Any:
        """The param given at construction."""
        return self.param

    @property
    def commander_feedback(self) -> Optional[str]:
        """The latest failure message recorded for this task, else its progress text (published:
        the commander's final feedback); None if there is neither."""
        return self.last_error or self.feedback or None

    def get_commander_feedback(self) -> Optional[str]:
        return self.commander_feedback

    def get_time_since_submit(self) -> float:
        """Seconds since submission, or -1 if not submitted."""
        if self.submitted_monotonic is None:
            return -1.0
        return time.monotonic() - self.submitted_monotonic

    def cancel(self, wait: bool = True, timeout: Optional[float] = None) -> bool:  # type: ignore[override]
        # The published signature and return (bool), not Task.cancel's state: published programs
        # test `if task.cancel(): ...`. Our own code calls request_cancel().
        """Cancel the task; True if it was SUBMITTED or WORKING (published). With `wait` (the
        published default) block until it is complete (bounded by `timeout` s if given)."""
        state = self.get_state()
        if state is TaskStates.STANDBY:
            _log.error("%s.cancel(): this task has not been submitted", type(self).__name__)
            return False
        active = state.is_active
        warn_once("cancel", "BasicTask.cancel(): a cancelled task ends CANCELLED here (the published "
                  "task_trees ended it ABORTED with result 'TASK_CANCELLED_BY_CLIENT')")
        self.request_cancel()
        if wait:
            self._wait_for(lambda: self._state.is_complete, timeout)
        return active

    def wait_for_completion(self, until_states: Optional[Iterable[TaskStates]] = None, *,  # type: ignore[override]
                            timeout: Optional[float] = None) -> TaskStates:
        # Published: the first parameter is the states to wait for and it returns the state.
        """Block until the state is one of `until_states` (default: the completion states) and
        return the state. Without `timeout` it blocks as published, except that it returns when
        the manager holding the task stops (see Task.wait_for_completion)."""
        if isinstance(until_states, (int, float)) and not isinstance(until_states, bool):
            raise TypeError(f"{type(self).__name__}.wait_for_completion: the first parameter is the list of "
                            f"states to wait for (published); pass a timeout as timeout={until_states!r}")
        wanted = frozenset(COMPLETION_STATES if until_states is None else until_states)
        for state in wanted:
            if not isinstance(state, TaskStates):
                raise TypeError(f"{type(self).__name__}.wait_for_completion: {state!r} is not a TaskStates member")
        # A completed task never changes again: stop waiting on any completion state too.
        self._wait_for(lambda: self._state in wanted or self._state.is_complete, timeout)
        return self.get_state()

    def wait_for_working(self, *, timeout: Optional[float] = None) -> TaskStates:
        """Block until the task is WORKING or complete (published: WORKING or GUARD_ABORTED)."""
        self._wait_for(lambda: self._state is TaskStates.WORKING or self._state.is_complete, timeout)
        return self.get_state()
