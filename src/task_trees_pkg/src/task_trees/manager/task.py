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
import logging
import threading
import time
from typing import Any, Callable, Mapping, Optional

from task_trees.manager.progress import NO_PROGRESS, TaskProgress

_log = logging.getLogger("task_trees.task")
WAIT_POLL = 0.5   # s: how often a wait without a timeout checks that its manager still runs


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
    `parameters` is copied (a dict of JSON-like values). Attributes for clients: `id`, `name`,
    `parameters`, `state`, `result` (final text), `feedback` (progress text), `running_behaviour`,
    `progress` (a `TaskProgress`: how much of its work is done, set by its behaviours),
    `submit_time` (wall clock, s) and `completion_time`. `state` and `result` may also be
    assigned (the published task_trees idioms, e.g. `SetBlackboardVariable('task.state', ...)`):
    an assignment goes through the lifecycle rules of `set_state()`.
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
        self._progress = NO_PROGRESS
        self._last_error = ""
        self._cancel_requested = False
        self.submit_time: Optional[float] = None
        self.completion_time: Optional[float] = None
        self._submitted_monotonic: Optional[float] = None
        self._completed_monotonic: Optional[float] = None
        self._listeners: list[Callable[["Task"], None]] = []
        self._owner_alive: Optional[Callable[[], bool]] = None

    # -- client API ------------------------------------------------------------------------
    def get_state(self) -> TaskStates:
        """The current state."""
        with self._cond:
            return self._state

    @property
    def state(self) -> TaskStates:
        return self.get_state()

    @state.setter
    def state(self, new_state: TaskStates) -> None:
        self.set_state(new_state)

    @property
    def result(self) -> str:
        """The final text: why it failed/was invalid/cancelled, or a success note. Assignable
        (a tree that reports its own result, as published task_trees trees do)."""
        with self._cond:
            return self._result

    @result.setter
    def result(self, text: Any) -> None:
        with self._cond:
            self._result = "" if text is None else str(text)

    def set_state(self, new_state: TaskStates) -> bool:
        """Change the state as a tree or an application asks (`task.state = X`, published
        `update_state(X)`), through the lifecycle rules; True if the state changed.

        A completion state completes the task (the first completion wins); WORKING starts a
        SUBMITTED task; CANCELLED requests a cancel (see `cancel()`). Anything else (going back to
        STANDBY or SUBMITTED, leaving a completion state) is refused with a logged warning: the
        published BasicTask overwrote any state, ours keeps every completion final.
        """
        if not isinstance(new_state, TaskStates):
            raise TypeError(f"task {self.id}: state must be a TaskStates member, got {new_state!r}")
        current = self.get_state()
        if new_state is current:
            return False
        if new_state is TaskStates.CANCELLED:
            return self.request_cancel() is not current or self.cancel_requested
        if new_state.is_complete:
            done = self.complete(new_state, self.result)
        elif new_state is TaskStates.WORKING:
            done = self.start_working()
        else:
            done = False
        if not done:
            _log.warning("task %s: state %s -> %s refused (completion states are final; WORKING only "
                         "from SUBMITTED; SUBMITTED only through a manager's submit_task)",
                         self.id, current.name, new_state.name)
        return done

    def update_state(self, new_state: TaskStates) -> bool:
        """The published name of `set_state()`."""
        return self.set_state(new_state)

    @property
    def feedback(self) -> str:
        with self._cond:
            return self._feedback

    @property
    def running_behaviour(self) -> str:
        with self._cond:
            return self._running_behaviour

    @property
    def progress(self) -> TaskProgress:
        """How much of its work is done (NO_PROGRESS until a behaviour reports some)."""
        with self._cond:
            return self._progress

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
        state = self.request_cancel()
        if wait:
            self._wait_for(lambda: self._state.is_complete, timeout)
            return self.get_state()
        return state

    def request_cancel(self) -> TaskStates:
        """The non-blocking part of `cancel()` (what managers and servers call, whatever a subclass
        makes of `cancel()`); returns the state after the request."""
        completed_now = False
        with self._cond:
            if self._state in (TaskStates.STANDBY, TaskStates.SUBMITTED):
                completed_now = self._complete_locked(TaskStates.CANCELLED, "cancelled before it started")
            elif self._state is TaskStates.WORKING:
                self._cancel_requested = True
                self._cond.notify_all()
        if completed_now:
            self._notify()
        return self.get_state()

    def wait_for_completion(self, timeout: Optional[float] = None) -> bool:
        """Block until the task is complete or `timeout` seconds pass. True if complete.

        Without a timeout it blocks until completion as the published task_trees did, but never
        forever on a dead manager: it checks every 0.5 s that the manager holding the task still
        runs, and returns False (with a warning) once it does not; a task never submitted returns
        False at once (a warning: nothing would ever complete it)."""
        return self._wait_for(lambda: self._state.is_complete, timeout)

    def _wait_for(self, predicate: Callable[[], bool], timeout: Optional[float]) -> bool:
        """Wait under the lock for `predicate` (see wait_for_completion for timeout=None)."""
        if timeout is not None:
            if not isinstance(timeout, (int, float)) or isinstance(timeout, bool) or not timeout >= 0:
                raise ValueError(f"task {self.id}: timeout must be None or a non-negative number of seconds, "
                                 f"got {timeout!r}")
            with self._cond:
                return self._cond.wait_for(predicate, timeout=timeout)
        while True:
            with self._cond:
                if self._cond.wait_for(predicate, timeout=WAIT_POLL):
                    return True
                alive, state = self._owner_alive, self._state
            if alive is None or not alive():
                why = "was never submitted" if alive is None else "is held by a manager that no longer runs"
                _log.warning("task %s (%s) %s: wait without timeout ends", self.id, state.name, why)
                with self._cond:
                    return predicate()

    # -- manager / tree API ----------------------------------------------------------------
    def mark_submitted(self, owner_alive: Optional[Callable[[], bool]] = None) -> None:
        """STANDBY -> SUBMITTED (by a manager accepting the task). Raises if not STANDBY.
        `owner_alive` tells a wait without timeout whether the manager still runs."""
        with self._cond:
            if self._state is not TaskStates.STANDBY:
                raise RuntimeError(f"task {self.id} cannot be submitted: it is {self._state.name} "
                                   f"(a task is submitted once; create a new one)")
            self._state = TaskStates.SUBMITTED
            self._owner_alive = owner_alive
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

    def set_progress(self, progress: Any, total: int = 0, unit: str = "", text: str = "") -> TaskProgress:
        """Set how far the task is: a `TaskProgress`, or ``set_progress(done, total, unit, text)``
        (validated: ValueError naming the bad count). Returns the progress set."""
        if not isinstance(progress, TaskProgress):
            progress = TaskProgress(progress, total, unit, text)
        with self._cond:
            self._progress = progress
        return progress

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
