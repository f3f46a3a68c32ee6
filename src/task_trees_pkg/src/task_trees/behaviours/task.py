"""Behaviours of the task lifecycle: the nodes of the tree skeleton that read and change the task.

They find the current task at the `task` key of the manager's blackboard namespace (given at
construction or by `setup(blackboard_namespace=...)`). State changes go through the Task's own
methods, which take the task's lock, so a client's `cancel()` and the tree never race.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Iterator, Mapping, Optional, Union

import py_trees
from py_trees.common import Access, Status

from task_trees.behaviours.conditions import Condition, ConditionForm, as_condition
from task_trees.behaviours.flow import failed_leaf
from task_trees.manager import blackboard_keys as keys
from task_trees.manager.task import Task, TaskStates

Validator = Callable[[Mapping[str, Any]], Any]


class TaskAccess:
    """Read access to the current task at `<namespace>/task` through a py_trees blackboard Client.

    The namespace comes from the constructor or, if none was given, from
    `setup(blackboard_namespace=...)`; the Client is created on first use.
    """

    def __init__(self, owner: str, namespace: Optional[str] = None) -> None:
        self.owner = owner
        self.namespace = namespace
        self._fixed = namespace is not None
        self._client: Optional[py_trees.blackboard.Client] = None

    def setup(self, **kwargs: Any) -> None:
        namespace = kwargs.get("blackboard_namespace")
        if namespace and not self._fixed and namespace != self.namespace:
            self.namespace = namespace
            self.release()

    def release(self) -> None:
        if self._client is not None:
            self._client.unregister(clear=False)
            self._client = None

    def task(self) -> Optional[Task]:
        if self._client is None:
            self._client = py_trees.blackboard.Client(name=self.owner, namespace=self.namespace or keys.ROOT_NAMESPACE)
            self._client.register_key(key=keys.TASK, access=Access.READ)
        try:
            return self._client.get(keys.TASK)
        except KeyError:
            return None


class TaskBehaviour(py_trees.behaviour.Behaviour):
    """Base of the lifecycle nodes: access to the current task on the manager's blackboard."""

    def __init__(self, name: str, *, namespace: Optional[str] = None) -> None:
        super().__init__(name)
        self._task_access = TaskAccess(name, namespace)

    def setup(self, **kwargs: Any) -> None:
        self._task_access.setup(**kwargs)

    def shutdown(self) -> None:
        self._task_access.release()

    def current_task(self) -> Optional[Task]:
        return self._task_access.task()


class CheckTaskName(TaskBehaviour):
    """SUCCESS if a SUBMITTED task named `task_name` waits on the blackboard, else FAILURE."""

    def __init__(self, name: str, task_name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.task_name = task_name

    def update(self) -> Status:
        task = self.current_task()
        if task is not None and task.name == self.task_name and task.get_state() is TaskStates.SUBMITTED:
            return Status.SUCCESS
        return Status.FAILURE


class ValidateTaskParameters(TaskBehaviour):
    """SUCCESS if the validator accepts the task's parameters. Otherwise the task becomes INVALID
    (with the validator's reason) and the node returns FAILURE, before anything has moved.

    The validator gets the parameters dict and returns None/True (valid), or False / a reason
    string (invalid), or raises (invalid, with the exception text as reason).
    """

    def __init__(self, name: str, validator: Validator, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        if not callable(validator):
            raise TypeError(f"{type(self).__name__} '{name}': validator must be callable, got {validator!r}")
        self.validator = validator

    def update(self) -> Status:
        task = self.current_task()
        if task is None:
            return Status.FAILURE
        try:
            verdict = self.validator(dict(task.parameters))
        except Exception as exc:  # noqa: BLE001 - an invalid task must not kill the tick thread
            verdict = f"{type(exc).__name__}: {exc}"
        if verdict is None or verdict is True:
            return Status.SUCCESS
        reason = "parameters rejected" if verdict is False else str(verdict)
        task.complete_if(frozenset({TaskStates.SUBMITTED}), TaskStates.INVALID,
                         f"invalid parameters for {task.name}: {reason}")
        self.feedback_message = reason
        return Status.FAILURE


class SetTaskWorking(TaskBehaviour):
    """SUBMITTED -> WORKING: SUCCESS; FAILURE if the task is no longer SUBMITTED (e.g. cancelled)."""

    def update(self) -> Status:
        task = self.current_task()
        return Status.SUCCESS if task is not None and task.start_working() else Status.FAILURE


class SetTaskSucceeded(TaskBehaviour):
    """WORKING -> SUCCEEDED: SUCCESS; FAILURE if the task was not WORKING."""

    def update(self) -> Status:
        task = self.current_task()
        if task is not None and task.complete_if(frozenset({TaskStates.WORKING}), TaskStates.SUCCEEDED, "done"):
            return Status.SUCCESS
        return Status.FAILURE


class TaskGuard(py_trees.decorators.EternalGuard):
    """The task-guarded subtree (report Figure 14): an EternalGuard around a task's sequence.

    Before every tick of the child it checks that the task is still WORKING, that no cancel was
    requested and that the optional `condition_fn` holds. While so, it returns the child's status.
    Otherwise the child is stopped (terminate(INVALID) through the subtree, aborting the running
    command without blocking) and, once stopped, a cancelled task becomes CANCELLED; a false
    `condition_fn` is recorded as the task's error (and, with `trip_state`, ends the task in that
    state once the child has stopped, e.g. GUARD_ABORTED). It then returns FAILURE.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour,
                 condition_fn: Union[ConditionForm, Condition] = True, *, namespace: Optional[str] = None,
                 trip_state: Optional[TaskStates] = None) -> None:
        self.extra_condition = as_condition(condition_fn, owner=f"{type(self).__name__} '{name}'")
        super().__init__(name=name, child=child, condition=self._still_active)
        self._task_access = TaskAccess(name, namespace)
        self._trip_reason = ""
        self.trip_state = trip_state
        self._condition_tripped = False

    def setup(self, **kwargs: Any) -> None:
        self._task_access.setup(**kwargs)

    def shutdown(self) -> None:
        self._task_access.release()

    def _still_active(self) -> bool:
        task = self._task_access.task()
        if task is None or task.get_state() is not TaskStates.WORKING:
            self._trip_reason = "task not working"
            return False
        if task.cancel_requested:
            self._trip_reason = "cancel"
            return False
        try:
            ok = self.extra_condition.evaluate()
        except Exception as exc:  # noqa: BLE001
            self._trip_reason = f"exception in guard condition: {type(exc).__name__}: {exc}"
            task.record_error(f"{self.name}: {self._trip_reason}")
            self._condition_tripped = True
            return False
        if not ok:
            self._trip_reason = f"guard condition false: {self.extra_condition.describe()}"
            task.record_error(f"{self.name}: {self._trip_reason}")
            self._condition_tripped = True
            return False
        return True

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        self._trip_reason = ""
        self._condition_tripped = False
        for node in super().tick():
            if node is self and self._condition_tripped and self.trip_state is not None:
                # super().tick() stopped the child before yielding: end the task as configured.
                task = self._task_access.task()
                if task is not None:
                    task.complete_if(frozenset({TaskStates.WORKING}), self.trip_state,
                                     f"{self.name}: {self._trip_reason}")
            if node is self and self._trip_reason == "cancel":
                # super().tick() stopped the child before yielding: the branch has stopped.
                task = self._task_access.task()
                if task is not None:
                    task.complete_if(frozenset({TaskStates.WORKING}), TaskStates.CANCELLED,
                                     "cancelled while working; its branch was stopped")
            if node is self and self._trip_reason:
                self.feedback_message = self._trip_reason
            yield node


class UnknownTaskHandler(TaskBehaviour):
    """A SUBMITTED task that no branch took: INVALID with a reason naming the known tasks, SUCCESS.
    FAILURE when there is no such task."""

    def __init__(self, name: str, known_names: Callable[[], list], **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.known_names = known_names

    def update(self) -> Status:
        task = self.current_task()
        if task is None or task.get_state() is not TaskStates.SUBMITTED:
            return Status.FAILURE
        known = ", ".join(sorted(self.known_names())) or "none registered"
        if task.complete_if(frozenset({TaskStates.SUBMITTED}), TaskStates.INVALID,
                            f"unknown task {task.name!r} (known: {known})"):
            return Status.SUCCESS
        return Status.FAILURE


class FailureHandler(TaskBehaviour):
    """A WORKING task whose branch failed: FAILED with the failing behaviour's message, SUCCESS.
    FAILURE when no task is WORKING (nothing failed)."""

    def __init__(self, name: str, branches: Callable[[], Mapping[str, py_trees.behaviour.Behaviour]],
                 **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.branches = branches

    def update(self) -> Status:
        task = self.current_task()
        if task is None or task.get_state() is not TaskStates.WORKING:
            return Status.FAILURE
        message = task.last_error
        if not message:
            branch = self.branches().get(task.name)
            leaf = failed_leaf(branch) if branch is not None else None
            if leaf is None:
                message = "the task branch failed"
            else:
                detail = f": {leaf.feedback_message}" if leaf.feedback_message else ""
                message = f"behaviour '{leaf.name}' failed{detail}"
        if task.complete_if(frozenset({TaskStates.WORKING}), TaskStates.FAILED, message):
            return Status.SUCCESS
        return Status.FAILURE


class GlobalGuard:
    """A latching global guard (an e-stop): tripped by a source callable, a blackboard flag or
    `trip()`, it stays tripped until `reset()` succeeds. Thread-safe."""

    def __init__(self, name: str, source: Optional[Callable[[], Any]] = None) -> None:
        if source is not None and not callable(source):
            raise TypeError(f"guard '{name}': source must be callable, got {source!r}")
        self.name = name
        self.source = source
        self._lock = threading.Lock()
        self._latched = False
        self._reason = ""
        self._trip_count = 0

    def poll(self, flag: Any = False) -> bool:
        """Evaluate the sources; latch on a trip. True while tripped."""
        reason = ""
        if flag:
            reason = f"{self.name}: blackboard flag set ({flag!r})"
        elif self.source is not None:
            try:
                if self.source():
                    reason = f"{self.name}: tripped"
            except Exception as exc:  # noqa: BLE001 - a failing e-stop source must stop the arm
                reason = f"{self.name}: source raised {type(exc).__name__}: {exc}"
        if reason:
            self.trip(reason)
        return self.tripped

    def trip(self, reason: str) -> None:
        with self._lock:
            if not self._latched:
                self._latched = True
                self._reason = reason
                self._trip_count += 1

    def reset(self, flag: Any = False) -> bool:
        """Unlatch if no source still asserts the trip. True if the guard is clear afterwards."""
        still = bool(flag)
        if not still and self.source is not None:
            try:
                still = bool(self.source())
            except Exception:  # noqa: BLE001
                still = True
        with self._lock:
            if still:
                return False
            self._latched = False
            self._reason = ""
            return True

    @property
    def tripped(self) -> bool:
        with self._lock:
            return self._latched

    @property
    def reason(self) -> str:
        with self._lock:
            return self._reason

    @property
    def trip_count(self) -> int:
        with self._lock:
            return self._trip_count


class GlobalGuardBranch(py_trees.behaviour.Behaviour):
    """The highest-priority branch of the skeleton: RUNNING while the global guard is tripped
    (which preempts, i.e. stops, every lower branch and so aborts their commands), FAILURE
    otherwise. On each new trip it also requests `abort_move(wait=False)` of the commander."""

    def __init__(self, name: str, guard: GlobalGuard, *, arm_commander: Any = None,
                 namespace: Optional[str] = None) -> None:
        super().__init__(name)
        self.guard = guard
        self.arm_commander = arm_commander
        self._namespace = namespace
        self._client: Optional[py_trees.blackboard.Client] = None
        self._handled_trip = 0

    def setup(self, **kwargs: Any) -> None:
        self._namespace = self._namespace or kwargs.get("blackboard_namespace")

    def _flag(self) -> Any:
        if self._client is None:
            self._client = self.attach_blackboard_client(name=self.name,
                                                         namespace=self._namespace or keys.ROOT_NAMESPACE)
            self._client.register_key(key=keys.ESTOP, access=Access.READ)
        try:
            return self._client.get(keys.ESTOP)
        except KeyError:
            return False

    def update(self) -> Status:
        if not self.guard.poll(self._flag()):
            return Status.FAILURE
        if self.guard.trip_count != self._handled_trip:
            self._handled_trip = self.guard.trip_count
            if self.arm_commander is not None:
                try:
                    self.arm_commander.abort_move(wait=False)
                except Exception as exc:  # noqa: BLE001 - keep the guard branch alive
                    self.logger.error(f"abort on guard trip failed: {exc}")
        self.feedback_message = self.guard.reason
        return Status.RUNNING


class IdleTimeoutCheck(py_trees.behaviour.Behaviour):
    """SUCCESS once per idle period, when no task has been active for `timeout` seconds
    (`idle_since()` gives the monotonic time the manager last had a task); FAILURE otherwise."""

    def __init__(self, name: str, timeout: float, idle_since: Callable[[], Optional[float]]) -> None:
        super().__init__(name)
        if not (isinstance(timeout, (int, float)) and timeout > 0):
            raise ValueError(f"{type(self).__name__} '{name}': timeout must be > 0 s, got {timeout!r}")
        self.timeout = float(timeout)
        self.idle_since = idle_since
        self._fired_for: Optional[float] = None
        self.fire_count = 0

    def update(self) -> Status:
        since = self.idle_since()
        if since is None or since == self._fired_for:
            return Status.FAILURE
        idle = time.monotonic() - since
        if idle < self.timeout:
            return Status.FAILURE
        self._fired_for = since
        self.fire_count += 1
        self.feedback_message = f"idle for {idle:.1f} s"
        return Status.SUCCESS
