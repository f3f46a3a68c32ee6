"""The task manager: accepts tasks from clients and ticks the application's tree in its own thread.

A client submits a `Task`; the manager puts it on its blackboard (`/<name>/task`) where the task
branches of the tree skeleton (`task_trees.manager.tree_skeleton`) pick it up. The manager owns no robot
logic: applications register task subtrees by name, priority branches, an initialisation branch
and an idle-timeout hook, then call `start()`.

Guarantees:

* one task at a time: `submit_task` raises `TaskRefused` while another task is SUBMITTED or
  WORKING, while the global guard is latched, or before `start()` / after `shutdown()`;
* every task ends in a completion state: SUCCEEDED, FAILED (a behaviour failed, or anything in
  the tick raised; the tree keeps ticking), INVALID, CANCELLED, ABORTED (preempted by a higher
  priority branch, or shutdown) or GUARD_ABORTED (the e-stop);
* the tick thread never blocks: it waits between ticks on an Event with a timeout and
  `shutdown()` stops it;
* it ticks every `tick_period`, and at once when woken (`wake()`): when a task is submitted and
  when a command of its `arm_commander` or of a behaviour's commander ends
  (``add_command_end_listener``), so the tree reacts to a finished move without waiting out the
  period (the next move starts sooner);
* two managers in one process share nothing: each has its own blackboard namespace and clients.
"""
from __future__ import annotations

import threading
import time
import traceback
from typing import Any, Callable, Optional

import py_trees
from py_trees.common import Access, Status

from task_trees.behaviours.conditions import ConditionForm
from task_trees.behaviours.task import GlobalGuard, GlobalGuardBranch, Validator
from task_trees.manager import blackboard_keys as keys
from task_trees.manager.task import ACTIVE_STATES, Task, TaskStates
from task_trees.manager.tree_skeleton import Skeleton, SubtreeSource, TaskRegistration, build_skeleton

MANAGER_KEY = "manager"   # holds the id of the manager owning the namespace, to refuse a duplicate


class TaskRefused(RuntimeError):
    """submit_task() did not accept the task; the message says why."""


class TaskManager:
    """Lifecycle management of tasks over a behaviour tree ticking at `tick_rate_hz` in a thread.

    `estop` is a callable that returns True while the emergency stop is asserted (it is also
    tripped by a truthy `/<name>/estop` blackboard value or by `trip_guard()`); once tripped the
    guard latches until `reset_guard()`. `arm_commander`, if given, gets `abort_move(wait=False)`
    on each trip. `scene` is put on the blackboard for behaviours resolving logical names.
    `namespace` overrides the blackboard namespace `/<name>` ('/' is the published task_trees
    layout, where the task is the root key `task`; only one manager per process can have it).
    """

    def __init__(self, name: str, *, tick_rate_hz: float = 10.0, arm_commander: Any = None, scene: Any = None,
                 estop: Optional[Callable[[], Any]] = None, namespace: Optional[str] = None) -> None:
        self.name = name
        self.namespace = keys.namespace_for(name) if namespace is None else keys.check_namespace(namespace)
        if not (isinstance(tick_rate_hz, (int, float)) and 0 < tick_rate_hz <= 1000):
            raise ValueError(f"task manager {name!r}: tick_rate_hz must be in (0, 1000], got {tick_rate_hz!r}")
        self.tick_period = 1.0 / float(tick_rate_hz)
        self.arm_commander = arm_commander
        self.scene = scene
        self.guard = GlobalGuard("e-stop", estop)
        self._lock = threading.Lock()
        self._tick_cond = threading.Condition(threading.Lock())
        self._registrations: dict[str, TaskRegistration] = {}
        self._priority_sources: list[tuple[str, SubtreeSource]] = []
        self._init_source: Optional[SubtreeSource] = None
        self._idle_timeout: Optional[tuple[float, SubtreeSource]] = None
        self._pending: Optional[Task] = None
        self._current: Optional[Task] = None
        self._started_monotonic: Optional[float] = None
        self._stop = threading.Event()
        self._wake = threading.Event()   # set by wake() and shutdown(): the tick thread ticks at once
        self._woken_by: list = []        # the commanders whose command ends wake it (start())
        self._shutdown_done = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._client: Optional[py_trees.blackboard.Client] = None
        self._closed = False
        self.skeleton: Optional[Skeleton] = None
        self.tree: Optional[py_trees.trees.BehaviourTree] = None
        self.tick_count = 0
        self.tick_errors: list[str] = []
        self._before_tick: list[Callable[[], None]] = []
        self._after_tick_hooks: list[Callable[[], None]] = []

    # -- building ------------------------------------------------------------------------------
    def register_task(self, task_name: str, subtree: SubtreeSource, validator: Optional[Validator] = None,
                      guard_condition: ConditionForm = True, *,
                      guard_trip_state: Optional[TaskStates] = None) -> None:
        """Register the subtree (a behaviour or a zero-argument builder) run for tasks named
        `task_name`, with an optional parameter validator (see ValidateTaskParameters) and an
        optional extra guard condition checked on every tick of the subtree. A false guard
        condition stops the subtree and FAILS the task, or ends it in `guard_trip_state`
        (e.g. GUARD_ABORTED) if one is given."""
        self._check_not_started("register_task")
        if not isinstance(task_name, str) or not task_name:
            raise ValueError(f"task manager {self.name!r}: task name must be a non-empty string, got {task_name!r}")
        if task_name in self._registrations:
            raise ValueError(f"task manager {self.name!r}: task {task_name!r} is already registered")
        if validator is not None and not callable(validator):
            raise TypeError(f"task manager {self.name!r}: validator of {task_name!r} must be callable, "
                            f"got {validator!r}")
        if guard_trip_state is not None and not (isinstance(guard_trip_state, TaskStates)
                                                  and guard_trip_state.is_complete):
            raise ValueError(f"task manager {self.name!r}: guard_trip_state of {task_name!r} must be a "
                             f"completion state, got {guard_trip_state!r}")
        self._registrations[task_name] = TaskRegistration(task_name, subtree, validator, guard_condition,
                                                          guard_trip_state)

    def add_priority_branch(self, name: str, subtree: SubtreeSource) -> None:
        """Add a branch that preempts task work while it runs (FAILURE when inactive, RUNNING when
        active). Branches added first have the higher priority."""
        self._check_not_started("add_priority_branch")
        self._priority_sources.append((name, subtree))

    def set_init_branch(self, subtree: SubtreeSource) -> None:
        """The subtree run once at start, before any task (e.g. move to the initial pose)."""
        self._check_not_started("set_init_branch")
        self._init_source = subtree

    def set_idle_timeout(self, timeout: float, subtree: SubtreeSource) -> None:
        """The subtree run once each time no task has been active for `timeout` seconds."""
        self._check_not_started("set_idle_timeout")
        if not (isinstance(timeout, (int, float)) and timeout > 0):
            raise ValueError(f"task manager {self.name!r}: idle timeout must be > 0 s, got {timeout!r}")
        self._idle_timeout = (float(timeout), subtree)

    def add_tick_hooks(self, *, before: Optional[Callable[[], None]] = None,
                       after: Optional[Callable[[], None]] = None) -> None:
        """Functions called in the tick thread just before each tick and after it (after the
        task bookkeeping). They must not block; an exception is recorded in `tick_errors`."""
        self._check_not_started("add_tick_hooks")
        for hook in (before, after):
            if hook is not None and not callable(hook):
                raise TypeError(f"task manager {self.name!r}: tick hook must be callable, got {hook!r}")
        if before is not None:
            self._before_tick.append(before)
        if after is not None:
            self._after_tick_hooks.append(after)

    @property
    def running(self) -> bool:
        """True while the tick thread runs (after start(), before shutdown())."""
        thread = self._thread
        return thread is not None and thread.is_alive() and not self._closed and not self._stop.is_set()

    def _holds_tasks(self) -> bool:
        """True while this manager may still complete its tasks: running, or in a shutdown that
        has yet to end them (a task's wait without timeout must not return before that)."""
        return self.running or (self._closed and not self._shutdown_done.is_set())

    def build(self) -> Skeleton:
        """Build the tree (done by start(); callable before it to draw or tabulate the tree)."""
        if self.skeleton is None:
            idle = None
            if self._idle_timeout is not None:
                idle = (self._idle_timeout[0], self._idle_timeout[1], self._idle_since)
            guard_branch = GlobalGuardBranch("global_guards", self.guard, arm_commander=self.arm_commander,
                                             namespace=self.namespace)
            self.skeleton = build_skeleton(registrations=list(self._registrations.values()),
                                           guard_branch=guard_branch, init=self._init_source,
                                           priority_branches=self._priority_sources, idle_timeout=idle,
                                           root_name=f"{self.name}_root")
            self.tree = py_trees.trees.BehaviourTree(self.skeleton.root)
        return self.skeleton

    def start(self) -> None:
        """Build and set up the tree, publish the blackboard keys and start the tick thread."""
        self._check_not_started("start")
        if py_trees.blackboard.Blackboard.exists(keys.absolute(self.namespace, MANAGER_KEY)):
            raise RuntimeError(f"another task manager named {self.name!r} is running in this process "
                               f"(blackboard namespace {self.namespace!r} is taken)")
        self.build()
        assert self.tree is not None
        self._client = py_trees.blackboard.Client(name=f"task_manager_{self.name}", namespace=self.namespace)
        for key in (MANAGER_KEY, keys.TASK, keys.SCENE, keys.ESTOP):
            self._client.register_key(key=key, access=Access.WRITE)
        self._client.set(MANAGER_KEY, id(self))
        self._client.set(keys.TASK, None)
        self._client.set(keys.SCENE, self.scene)
        self._client.set(keys.ESTOP, False)
        for node in self.tree.root.iterate():
            node.setup(blackboard_namespace=self.namespace, task_manager=self)
        self._started_monotonic = time.monotonic()
        self._woken_by = self._commanders_of(self.tree.root)
        for commander in self._woken_by:
            commander.add_command_end_listener(self._on_command_end)
        self._thread = threading.Thread(target=self._run, name=f"task_manager_{self.name}", daemon=True)
        self._thread.start()

    def _check_not_started(self, what: str) -> None:
        if self._thread is not None or self._closed:
            raise RuntimeError(f"task manager {self.name!r}: {what}() must come before start()")
        if self.skeleton is not None and what != "start":
            raise RuntimeError(f"task manager {self.name!r}: {what}() must come before build() "
                               f"(the tree is built already; it would be ignored)")

    # -- client API ------------------------------------------------------------------------------
    def submit_task(self, task: Task) -> Task:
        """Accept `task` (state SUBMITTED) or raise TaskRefused saying why."""
        if not isinstance(task, Task):
            raise TypeError(f"task manager {self.name!r}: submit_task expects a Task, got {task!r}")
        with self._lock:
            if self._thread is None or self._closed:
                raise TaskRefused(f"task manager {self.name!r} is not running "
                                  f"({'shut down' if self._closed else 'call start() first'})")
            if self.guard.tripped:
                raise TaskRefused(f"task manager {self.name!r}: global guard tripped ({self.guard.reason}); "
                                  f"call reset_guard() first")
            current = self._current
            if current is not None and current.get_state() in ACTIVE_STATES:
                raise TaskRefused(f"task manager {self.name!r}: task {current.id} is {current.get_state().name}; "
                                  f"wait for it or cancel it before submitting {task.name}")
            try:
                task.mark_submitted(owner_alive=self._holds_tasks)
            except RuntimeError as exc:
                raise TaskRefused(str(exc)) from None
            self._current = task
            self._pending = task
        self.wake()
        return task

    def wake(self) -> None:
        """Tick at once instead of at the next period (from any thread; never blocks): what changed
        (a command ended, a sensor answered) is seen by the tree without waiting out the period."""
        self._wake.set()

    def _on_command_end(self, _command_id: int) -> None:
        self.wake()

    def _commanders_of(self, root: py_trees.behaviour.Behaviour) -> list:
        """The commanders whose command ends wake the tick thread: the manager's and those of the
        tree's behaviours (a tree may command several arms), each once."""
        found: list = []
        for commander in [self.arm_commander] + [getattr(n, "arm_commander", None) for n in root.iterate()]:
            if callable(getattr(commander, "add_command_end_listener", None)) and \
                    not any(commander is c for c in found):
                found.append(commander)
        return found

    @property
    def current_task(self) -> Optional[Task]:
        """The task last submitted (active or complete), or None."""
        with self._lock:
            return self._current

    def trip_guard(self, reason: str = "tripped by the application") -> None:
        """Trip the global guard from code (e.g. an e-stop message); it latches."""
        self.guard.trip(reason)

    def reset_guard(self) -> bool:
        """Unlatch the global guard; False if a source (callable or blackboard flag) still asserts it."""
        flag = self._client.get(keys.ESTOP) if self._client is not None else False
        return self.guard.reset(flag)

    @property
    def guard_tripped(self) -> bool:
        return self.guard.tripped

    def set_estop_flag(self, value: bool) -> None:
        """Write the blackboard e-stop flag (what a ROS e-stop listener node does)."""
        if self._client is None:
            raise RuntimeError(f"task manager {self.name!r} is not started")
        self._client.set(keys.ESTOP, bool(value))

    def set_scene(self, scene: Any) -> None:
        """Replace the task scene model on the blackboard (e.g. after a calibration moved a fixture)."""
        self.scene = scene
        if self._client is not None:
            self._client.set(keys.SCENE, scene)

    def wait_for_ticks(self, count: int, timeout: float) -> bool:
        """Block until `count` more ticks have run, or `timeout` s. True if they did."""
        with self._tick_cond:
            target = self.tick_count + count
            return self._tick_cond.wait_for(lambda: self.tick_count >= target, timeout=timeout)

    def shutdown(self, timeout: float = 5.0) -> bool:
        """Stop the tick thread (waiting at most `timeout` s), stop the tree (aborting a running
        command), end an active task as ABORTED and release the blackboard namespace.
        False if the tick thread did not stop in time."""
        with self._lock:
            if self._closed:
                return True
            self._closed = True
        self._stop.set()
        self._wake.set()
        for commander in self._woken_by:
            commander.remove_command_end_listener(self._on_command_end)
        stopped = True
        if self._thread is not None:
            self._thread.join(timeout)
            stopped = not self._thread.is_alive()
        if stopped and self.tree is not None:
            try:
                self.tree.root.stop(Status.INVALID)
                self.tree.shutdown()
            except Exception as exc:  # noqa: BLE001
                self.tick_errors.append(f"shutdown: {type(exc).__name__}: {exc}")
        for task in (self._current, self._pending):
            if task is not None:
                task.complete_if(ACTIVE_STATES, TaskStates.ABORTED, f"task manager {self.name!r} shut down")
        if self._client is not None and stopped:
            for key in (keys.TASK, keys.SCENE, keys.ESTOP, MANAGER_KEY):
                self._client.unset(key)
            self._client.unregister(clear=False)
            self._client = None
        self._shutdown_done.set()
        return stopped

    # -- ticking ---------------------------------------------------------------------------------
    def _run(self) -> None:
        next_tick = time.monotonic()
        while not self._stop.is_set():
            self._tick_once()
            next_tick += self.tick_period
            delay = next_tick - time.monotonic()
            if delay < 0:   # overran: do not try to catch up with a burst of ticks
                next_tick = time.monotonic()
                delay = 0.0
            if self._wake.wait(delay):   # woken: tick now, and count the period from this tick
                self._wake.clear()
                next_tick = time.monotonic()

    def _tick_once(self) -> None:
        assert self.tree is not None and self._client is not None
        self._run_hooks(self._before_tick, "before tick")
        try:
            self._pick_up_pending()
            self.tree.tick()
        except Exception as exc:  # noqa: BLE001 - the tree keeps ticking after any fault
            self._handle_tick_exception(exc)
        try:
            self._after_tick()
        except Exception as exc:  # noqa: BLE001
            self.tick_errors.append(f"after tick: {type(exc).__name__}: {exc}")
        self._run_hooks(self._after_tick_hooks, "after-tick hook")
        with self._tick_cond:
            self.tick_count += 1
            self._tick_cond.notify_all()

    def _run_hooks(self, hooks: list, what: str) -> None:
        for hook in hooks:
            try:
                hook()
            except Exception as exc:  # noqa: BLE001 - a hook's fault must not stop the ticking
                self.tick_errors.append(f"{what}: {type(exc).__name__}: {exc}")
                del self.tick_errors[:-20]

    def _pick_up_pending(self) -> None:
        with self._lock:
            task, self._pending = self._pending, None
        if task is not None:
            assert self._client is not None  # set up by build() before the first tick
            self._client.set(keys.TASK, task)

    def _handle_tick_exception(self, exc: Exception) -> None:
        text = f"{type(exc).__name__}: {exc}"
        self.tick_errors.append(text + "\n" + traceback.format_exc(limit=6))
        del self.tick_errors[:-20]
        try:
            # The generator chain was broken mid-tick: stop everything so the next tick starts
            # from a clean tree; running commander behaviours abort their commands.
            assert self.tree is not None  # ticking: built
            self.tree.root.stop(Status.INVALID)
        except Exception as stop_exc:  # noqa: BLE001
            self.tick_errors.append(f"stopping the tree after an exception: {type(stop_exc).__name__}: {stop_exc}")
        task = self._tree_task()
        if task is not None:
            task.complete_if(ACTIVE_STATES, TaskStates.FAILED, f"exception while ticking: {text}")

    def _after_tick(self) -> None:
        task = self._tree_task()
        if task is None or task.get_state() not in ACTIVE_STATES:
            return
        if self.guard.tripped:
            # The guard branch preempted the trunk in this tick, so the task's branch has stopped.
            task.complete_if(ACTIVE_STATES, TaskStates.GUARD_ABORTED,
                             f"aborted by the global guard: {self.guard.reason}")
            return
        skeleton = self.skeleton
        assert skeleton is not None
        if task.get_state() is TaskStates.WORKING and skeleton.do_work.status != Status.RUNNING:
            winner = skeleton.root.current_child
            by = f"branch '{winner.name}'" if winner is not None else "the tree"
            task.complete_if(frozenset({TaskStates.WORKING}), TaskStates.ABORTED, f"preempted by {by}")
            return
        assert self.tree is not None  # ticking: built
        tip = self.tree.root.tip()
        if tip is not None:
            task.set_feedback(tip.feedback_message, tip.name)

    def _tree_task(self) -> Optional[Task]:
        try:
            return self._client.get(keys.TASK) if self._client is not None else None
        except KeyError:
            return None

    def _idle_since(self) -> Optional[float]:
        """The monotonic time since which no task has been active; None while one is."""
        with self._lock:
            task, pending = self._current, self._pending
        if pending is not None:
            return None
        if task is None:
            return self._started_monotonic
        if task.get_state() in ACTIVE_STATES:
            return None
        return task.completed_monotonic or self._started_monotonic

    def __repr__(self) -> str:
        return f"<TaskManager {self.name} current={self._current!r}>"
