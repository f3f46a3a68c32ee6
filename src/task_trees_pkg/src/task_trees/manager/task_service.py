"""The ROS-free half of the task server: goal parsing, factory loading and task monitoring.

The actionlib server (`task_trees.ros.task_server`) is a thin adapter over `TaskService`:

* `parse_goal(name, parameters_json, known)` turns an action goal into a `Task`, or raises
  `GoalRejected` naming the offending value (empty or unknown task name, malformed JSON, JSON
  that is not an object);
* `TaskService.submit()` submits the task to the application's `TaskManager` (one task at a
  time; a refusal is a `GoalRejected` with the manager's reason);
* a monitor thread of `TaskService` polls the active task at `monitor_rate_hz` (never inside a
  tree tick or a ROS callback) and calls `on_update(task, status)` whenever the state, the
  feedback text, the running behaviour or the progress (`TaskProgress`) changes, and
  `on_done(task, status)` once when the task is complete and the arm has stopped: the commander
  has left BUSY and its core reports every joint below 1e-3 rad/s (bounded by `stop_timeout`):
  a CANCELLED result therefore means the arm has stopped.

`load_factory('package.module:function')` imports the application's factory; the generic node
calls it as `factory(arm_commander, **factory_args)` to get an (unstarted) TaskManager.
"""
from __future__ import annotations

import importlib
import json
import threading
import time
from dataclasses import asdict, dataclass
from typing import Any, Callable, Iterable, Optional

from arm_commander.validation.bounded_json import parse_json
from arm_commander.validation.checks import short_repr
from task_trees.manager.progress import NO_PROGRESS, TaskProgress
from task_trees.manager.task import Task, TaskStates
from task_trees.manager.task_manager import TaskManager, TaskRefused

INVALID = "INVALID"   # the goal itself is bad: empty or unknown task name, malformed parameters
REFUSED = "REFUSED"   # a good goal the manager cannot take now: another task active, guard tripped


REST_THRESHOLD = 1e-3   # rad/s: every joint slower than this counts as stopped
SILENT_ROBOT_S = 1.0    # wall s without a joint state after which the arm is not waited for


class GoalRejected(ValueError):
    """A goal that is not turned into a task; the message says why, naming the value.

    `kind` is INVALID (the goal is bad) or REFUSED (the manager cannot take it now)."""

    def __init__(self, message: str, kind: str = INVALID) -> None:
        super().__init__(message)
        self.kind = kind


class FactoryError(ValueError):
    """A task-manager factory spec that cannot be imported or called."""


#: Longest task name accepted (characters); parameters JSON bounds: see `parse_parameters`.
MAX_TASK_NAME = 256


def parse_parameters(parameters_json: str, task_name: str = "") -> dict:
    """The parameters object of a goal. Empty text means no parameters ({}).

    Raises GoalRejected for malformed JSON (with line/column and the text near the error), for
    JSON that is not an object, and for text beyond the bounds of
    `arm_commander.validation.bounded_json` (at most MAX_JSON_BYTES = 64 KiB, nested at most
    MAX_JSON_DEPTH = 32 levels, integers of at most MAX_JSON_INT_DIGITS = 100 digits, no NaN or
    Infinity), the message naming the bound."""
    where = f"task {short_repr(task_name)}: " if task_name else ""
    if parameters_json is None or not parameters_json.strip():
        return {}
    try:
        value = parse_json(parameters_json, "parameters_json")
    except ValueError as exc:
        raise GoalRejected(f"{where}{exc}") from None
    if not isinstance(value, dict):
        raise GoalRejected(f"{where}parameters_json must be a JSON object ({{...}}), got "
                           f"{type(value).__name__} {short_repr(parameters_json)}")
    return value


def parse_goal(name: str, parameters_json: str, known: Iterable[str]) -> Task:
    """A new Task for an action goal, or GoalRejected naming the problem."""
    known = sorted(known)
    if not isinstance(name, str) or not name.strip():
        raise GoalRejected(f"empty task name (known tasks: {', '.join(known) or 'none'})")
    if len(name) > MAX_TASK_NAME:
        raise GoalRejected(f"task name of {len(name)} characters, more than the maximum of {MAX_TASK_NAME}: "
                           f"{short_repr(name)}")
    if name not in known:
        raise GoalRejected(f"unknown task {short_repr(name)} (known tasks: {', '.join(known) or 'none'})")
    return Task(name, parse_parameters(parameters_json, name))


def load_factory(spec: str) -> Callable[..., Any]:
    """The callable named by 'package.module:function' (FactoryError naming the spec if not)."""
    if not isinstance(spec, str) or spec.count(":") != 1:
        raise FactoryError(f"factory {spec!r}: expected 'package.module:function'")
    module_name, function_name = spec.split(":")
    if not module_name or not function_name:
        raise FactoryError(f"factory {spec!r}: expected 'package.module:function'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise FactoryError(f"factory {spec!r}: cannot import {module_name!r}: {exc}") from exc
    function = getattr(module, function_name, None)
    if not callable(function):
        raise FactoryError(f"factory {spec!r}: module {module_name!r} has no callable {function_name!r}")
    return function


def build_manager(spec: str, arm_commander: Any, factory_args: Optional[dict] = None) -> TaskManager:
    """Call the factory named by `spec` with the commander and `factory_args`; check the result."""
    factory = load_factory(spec)
    args = dict(factory_args or {})
    try:
        manager = factory(arm_commander, **args)
    except TypeError as exc:
        raise FactoryError(f"factory {spec!r} called with arm_commander and {sorted(args)}: {exc}") from exc
    if not isinstance(manager, TaskManager):
        raise FactoryError(f"factory {spec!r} returned {type(manager).__name__}, expected a TaskManager")
    return manager


@dataclass(frozen=True)
class TaskStatus:
    """What the status topic and the action feedback say about a task."""

    task_id: str
    name: str
    state: str
    result: str
    message: str
    running_behaviour: str
    stamp: float
    progress: TaskProgress = NO_PROGRESS

    def as_dict(self) -> dict:
        """The fields as plain values (progress as a dict)."""
        return asdict(self)

    def as_json(self) -> str:
        return json.dumps(self.as_dict(), sort_keys=True)

    def progress_key(self) -> tuple:
        """What changing counts as news (the stamp excluded): a new progress is news too."""
        return (self.state, self.message, self.running_behaviour, self.result, self.progress)


def task_status(task: Task, clock: Callable[[], float] = time.time) -> TaskStatus:
    """A snapshot of the task for feedback and the status topic. `clock` gives the stamp (s)."""
    state = task.get_state()
    return TaskStatus(task_id=task.id, name=task.name, state=state.name, result=task.result,
                      message=task.last_error if state is TaskStates.FAILED and not task.feedback else task.feedback,
                      running_behaviour=task.running_behaviour if state is TaskStates.WORKING else "",
                      stamp=float(clock()), progress=task.progress)


Callback = Callable[[Task, TaskStatus], None]


class TaskService:
    """One task at a time on a started TaskManager, with a monitor thread reporting progress.

    `on_update(task, status)` and `on_done(task, status)` run in the monitor thread, never in the
    tick thread; they must not block for long. `stop_timeout` bounds the wait, after a task is
    complete, for the commander to finish braking (a commander with `get_commander_state`).
    """

    def __init__(self, manager: TaskManager, *, on_update: Optional[Callback] = None,
                 on_done: Optional[Callback] = None, monitor_rate_hz: float = 20.0, stop_timeout: float = 5.0,
                 clock: Callable[[], float] = time.time) -> None:
        if not (isinstance(monitor_rate_hz, (int, float)) and 0 < monitor_rate_hz <= 1000):
            raise ValueError(f"monitor_rate_hz must be in (0, 1000], got {monitor_rate_hz!r}")
        if not (isinstance(stop_timeout, (int, float)) and stop_timeout >= 0):
            raise ValueError(f"stop_timeout must be >= 0 s, got {stop_timeout!r}")
        self.manager = manager
        self.on_update = on_update
        self.on_done = on_done
        self.period = 1.0 / float(monitor_rate_hz)
        self.stop_timeout = float(stop_timeout)
        self.clock = clock
        self._lock = threading.Lock()
        self._active: Optional[Task] = None
        self._last_key: Optional[tuple] = None
        self._done_since: Optional[float] = None
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.callback_errors: list[str] = []

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is not None:
            raise RuntimeError("TaskService already started")
        self._thread = threading.Thread(target=self._run, name=f"task_service_{self.manager.name}", daemon=True)
        self._thread.start()

    def shutdown(self, timeout: float = 5.0) -> bool:
        """Stop the monitor thread (bounded). Does not shut the manager down."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True

    # -- client side -------------------------------------------------------------------------
    def known_tasks(self) -> list[str]:
        """Names of the tasks the manager's tree has branches for (the manager must be built)."""
        skeleton = self.manager.skeleton if self.manager.skeleton is not None else self.manager.build()
        return sorted(skeleton.task_branches)

    @property
    def active_task(self) -> Optional[Task]:
        """The task being monitored (until its completion has been reported), or None."""
        with self._lock:
            return self._active

    def submit(self, name: str, parameters_json: str) -> Task:
        """Parse and submit a goal; GoalRejected (naming the reason) if it is not accepted.

        Non-blocking: the task is SUBMITTED when this returns."""
        task = parse_goal(name, parameters_json, self.known_tasks())
        with self._lock:
            if self._active is not None:
                raise GoalRejected(f"task {self._active.id} is {self._active.get_state().name}; "
                                   f"cancel it or wait for it before submitting {name!r}", REFUSED)
            try:
                self.manager.submit_task(task)
            except TaskRefused as exc:
                raise GoalRejected(str(exc), REFUSED) from None
            self._active = task
            self._last_key = None
            self._done_since = None
        self._wake.set()
        return task

    def cancel(self, task: Task) -> TaskStates:
        """Request the cancellation of `task` without waiting; the monitor reports the outcome."""
        state = task.request_cancel()
        self._wake.set()
        return state

    # -- the monitor -------------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(self.period)
            self._wake.clear()
            try:
                self.poll()
            except Exception as exc:  # noqa: BLE001 - the monitor must outlive a faulty callback
                self.callback_errors.append(f"{type(exc).__name__}: {exc}")
                del self.callback_errors[:-20]

    def poll(self) -> None:
        """One monitor step (the thread calls it; exposed for deterministic tests)."""
        with self._lock:
            task = self._active
        if task is None:
            return
        status = task_status(task, self.clock)
        key = status.progress_key()
        if key != self._last_key:
            self._last_key = key
            if self.on_update is not None:
                self.on_update(task, status)
        if not task.is_complete():
            return
        if self._done_since is None:
            self._done_since = time.monotonic()
        if self._arm_moving() and time.monotonic() - self._done_since < self.stop_timeout:
            return   # still braking after an abort: report once the arm has stopped (bounded)
        with self._lock:
            if self._active is not task:
                return
            self._active = None
        if self.on_done is not None:
            self.on_done(task, task_status(task, self.clock))

    def _arm_moving(self) -> bool:
        """True while the commander is BUSY or its core reports joint speeds above 1e-3 rad/s."""
        commander = self.manager.arm_commander
        if commander is None or not hasattr(commander, "get_commander_state"):
            return False
        try:
            if getattr(commander.get_commander_state(), "name", "") == "BUSY":
                return True
            core = getattr(commander, "core", None)
            age = getattr(core, "joint_state_age", None)
            seconds = age() if age is not None else None
            if seconds is not None and seconds > SILENT_ROBOT_S:
                return False  # no joint states (the driver died): nothing will show it stopping
            at_rest = getattr(core, "arm_at_rest", None)
            return at_rest is not None and not at_rest(REST_THRESHOLD)
        except Exception:  # noqa: BLE001 - a broken commander must not hold the result back
            return False
