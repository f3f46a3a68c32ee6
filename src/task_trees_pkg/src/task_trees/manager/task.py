"""Tasks and their lifecycle (report sections 2.6 and 5.6/5.7).

A client creates a `Task` (a subclass such as `MoveNamedPoseTask`, or a `Task` with a name),
submits it to a task manager and then polls `get_state()`, blocks in `wait_for_completion()` or
calls `cancel()`. The lifecycle::

    STANDBY --submit--> SUBMITTED --picked up by its tree branch--> WORKING --> SUCCEEDED
                            |                                          |------> FAILED / ABORTED /
                            |                                          |        GUARD_ABORTED
                            |--cancel--> CANCELLED                     |--cancel, branch stopped--> CANCELLED
                            |--bad parameters / unknown task--> INVALID

Every state change of a task happens under the task's one lock, and waiters sleep on the condition
variable of that lock, so a completion is never missed and never reported twice. Completion states
are final: the first completion wins and later attempts are refused (return False).
"""
from __future__ import annotations

import enum
import itertools
import threading
import time
from typing import Any, Callable, Mapping, Optional


class TaskStates(enum.Enum):
    """States of a task. See the module docstring for the transitions."""

    STANDBY = "STANDBY"            # created, not submitted
    SUBMITTED = "SUBMITTED"        # accepted by a manager, waiting for its tree branch
    WORKING = "WORKING"            # its tree branch is running
    SUCCEEDED = "SUCCEEDED"
    FAILED = "FAILED"              # a behaviour of its branch failed or raised
    ABORTED = "ABORTED"            # stopped by the system: preempted by a priority branch, shutdown
    CANCELLED = "CANCELLED"        # stopped at the client's request
    INVALID = "INVALID"            # unknown task name or invalid parameters; nothing moved
    GUARD_ABORTED = "GUARD_ABORTED"  # stopped by a global guard (e-stop)

    @property
    def is_complete(self) -> bool:
        """True for the final states."""
        return self in COMPLETION_STATES

    @property
    def is_active(self) -> bool:
        """True while a manager holds the task (SUBMITTED or WORKING)."""
        return self in ACTIVE_STATES


COMPLETION_STATES = frozenset({TaskStates.SUCCEEDED, TaskStates.FAILED, TaskStates.ABORTED,
                               TaskStates.CANCELLED, TaskStates.INVALID, TaskStates.GUARD_ABORTED})
ACTIVE_STATES = frozenset({TaskStates.SUBMITTED, TaskStates.WORKING})

_task_ids = itertools.count(1)


class Task:
    """A unit of work for a task manager: a name (the task class), parameters and a lifecycle.

    `name` defaults to the class name, so `class CalibrateTask(Task)` needs no arguments.
    `parameters` is copied (a dict of JSON-like values). Read-only attributes for clients:
    `id`, `name`, `parameters`, `state`, `result` (final text), `feedback` (progress text),
    `running_behaviour`, `submit_time` (wall clock, s) and `completion_time`.
    """

    def __init__(self, name: Optional[str] = None, parameters: Optional[Mapping[str, Any]] = None) -> None:
        if name is None:
            name = type(self).__name__
        if not isinstance(name, str) or not name:
            raise ValueError(f"task name must be a non-empty string, got {name!r}")
        if parameters is not None and not isinstance(parameters, Mapping):
            raise TypeError(f"task {name}: parameters must be a mapping, got {type(parameters).__name__}")
        self.name: str = name
        self.parameters: dict[str, Any] = dict(parameters or {})
        self.id: str = f"{name}-{next(_task_ids)}"
        self._cond = threading.Condition(threading.Lock())
        self._state = TaskStates.STANDBY
        self._result = ""
        self._feedback = ""
        self._running_behaviour = ""
        self._last_error = ""
        self._cancel_requested = False
        self.submit_time: Optional[float] = None
        self.completion_time: Optional[float] = None
        self._submitted_monotonic: Optional[float] = None
        self._completed_monotonic: Optional[float] = None
        self._listeners: list[Callable[["Task"], None]] = []

    # -- client API ------------------------------------------------------------------------
    def get_state(self) -> TaskStates:
        """The current state."""
        with self._cond:
            return self._state

    @property
    def state(self) -> TaskStates:
        return self.get_state()

    @property
    def result(self) -> str:
        """The final text: why it failed/was invalid/cancelled, or a success note."""
        with self._cond:
            return self._result

    @property
    def feedback(self) -> str:
        with self._cond:
            return self._feedback

    @property
    def running_behaviour(self) -> str:
        with self._cond:
            return self._running_behaviour

    @property
    def last_error(self) -> str:
        """The latest failure message a behaviour recorded while working on this task."""
        with self._cond:
            return self._last_error

    @property
    def cancel_requested(self) -> bool:
        with self._cond:
            return self._cancel_requested

    def is_complete(self) -> bool:
        return self.get_state().is_complete

    def cancel(self, wait: bool = False, timeout: float = 10.0) -> TaskStates:
        """Cancel the task, in any state; returns the state after the call.

        A task not yet picked up by its tree branch (STANDBY or SUBMITTED) becomes CANCELLED at
        once. A WORKING task is marked for cancellation; its tree branch is interrupted on the next
        tick (which aborts the running command) and the task becomes CANCELLED once the branch has
        stopped. With `wait=True` the call blocks until completion or `timeout` seconds. A task that
        is already complete keeps its state.
        """
        completed_now = False
        with self._cond:
            if self._state in (TaskStates.STANDBY, TaskStates.SUBMITTED):
                completed_now = self._complete_locked(TaskStates.CANCELLED, "cancelled before it started")
            elif self._state is TaskStates.WORKING:
                self._cancel_requested = True
                self._cond.notify_all()
        if completed_now:
            self._notify()
        if wait:
            self.wait_for_completion(timeout)
        return self.get_state()

    def wait_for_completion(self, timeout: float) -> bool:
        """Block until the task is complete or `timeout` seconds pass. True if complete."""
        if timeout is None or timeout < 0:
            raise ValueError(f"wait_for_completion: timeout must be a non-negative number of seconds, got {timeout!r}")
        with self._cond:
            return self._cond.wait_for(lambda: self._state.is_complete, timeout=timeout)

    # -- manager / tree API ----------------------------------------------------------------
    def mark_submitted(self) -> None:
        """STANDBY -> SUBMITTED (by a manager accepting the task). Raises if not STANDBY."""
        with self._cond:
            if self._state is not TaskStates.STANDBY:
                raise RuntimeError(f"task {self.id} cannot be submitted: it is {self._state.name} "
                                   f"(a task is submitted once; create a new one)")
            self._state = TaskStates.SUBMITTED
            self.submit_time = time.time()
            self._submitted_monotonic = time.monotonic()
            self._cond.notify_all()
        self._notify()

    def start_working(self) -> bool:
        """SUBMITTED -> WORKING (by its tree branch). False if it is no longer SUBMITTED."""
        with self._cond:
            if self._state is not TaskStates.SUBMITTED:
                return False
            self._state = TaskStates.WORKING
            self._cond.notify_all()
        self._notify()
        return True

    def complete(self, state: TaskStates, result: str = "") -> bool:
        """Move an incomplete task to a completion state. False if it was already complete."""
        if not state.is_complete:
            raise ValueError(f"task {self.id}: {state.name} is not a completion state")
        with self._cond:
            done = self._complete_locked(state, result)
        if done:
            self._notify()
        return done

    def complete_if(self, allowed_from: frozenset, state: TaskStates, result: str = "") -> bool:
        """Like complete(), only if the current state is in `allowed_from` (checked under the lock)."""
        with self._cond:
            if self._state not in allowed_from:
                return False
            done = self._complete_locked(state, result)
        if done:
            self._notify()
        return done

    def set_feedback(self, feedback: Optional[str] = None, running_behaviour: Optional[str] = None) -> None:
        """Progress text and the name of the behaviour that is running."""
        with self._cond:
            if feedback is not None:
                self._feedback = feedback
            if running_behaviour is not None:
                self._running_behaviour = running_behaviour

    def record_error(self, message: str) -> None:
        """Remember a behaviour's failure message; the failure handler reports the latest one."""
        with self._cond:
            self._last_error = message

    def add_listener(self, listener: Callable[["Task"], None]) -> None:
        """Call `listener(task)` after each state change (from the thread that changed it)."""
        with self._cond:
            self._listeners.append(listener)

    @property
    def submitted_monotonic(self) -> Optional[float]:
        return self._submitted_monotonic

    @property
    def completed_monotonic(self) -> Optional[float]:
        return self._completed_monotonic

    # -- internals -------------------------------------------------------------------------
    def _complete_locked(self, state: TaskStates, result: str) -> bool:
        if self._state.is_complete:
            return False
        self._state = state
        self._result = result
        self.completion_time = time.time()
        self._completed_monotonic = time.monotonic()
        self._cond.notify_all()
        return True

    def _notify(self) -> None:
        with self._cond:
            listeners = list(self._listeners)
        for listener in listeners:
            listener(self)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.id} {self.get_state().name} {self.parameters}>"
