"""ConditionalBehaviour and ConditionalCommanderBehaviour (report sections 5.3, 5.6, 5.7).

`ConditionalBehaviour` separates the *condition* of a behaviour (a pluggable condition form, see
`task_trees.behaviours.conditions`) from its *action* (`update_when_satisfied`). `ConditionalCommanderBehaviour`
adds the lifecycle of one asynchronous command of the GeneralCommander: issue it with
`wait=False`, follow *its own* outcome record, abort it without blocking when interrupted.

Both record failures (a false condition under FAILURE_IF_FALSE excepted, which is an answer, not a
fault) in `failure_message` and on the current task of their task manager (the `task` key of the
manager's blackboard namespace), where the failure handler of the tree finds it.
"""
from __future__ import annotations

import enum
import time
from typing import Any, Callable, Optional, Union

import py_trees
from py_trees.common import Access, Status

from arm_commander.api.states import GeneralCommanderStates
from task_trees.behaviours import plan_ahead, published
from task_trees.behaviours.conditions import Condition, ConditionForm, as_condition
from task_trees.manager import blackboard_keys as keys


class Policy(enum.Enum):
    """What a conditional behaviour returns when its condition is false."""

    SUCCESS_IF_FALSE = 0   # "nothing to do here": a Sequence moves on to the next step
    FAILURE_IF_FALSE = 1   # "not my case": a Selector tries its next child
    # The published names (ConditionalBehaviour.Policies.SUCCESS_IF_FALSE_POLICY): aliases.
    SUCCESS_IF_FALSE_POLICY = 0
    FAILURE_IF_FALSE_POLICY = 1


def default_policy_for(behaviour: py_trees.behaviour.Behaviour) -> Policy:
    """The policy implied by the behaviour's parent composite (report 5.6).

    Decorators between the behaviour and the composite are looked through. A Sequence parent
    gives SUCCESS_IF_FALSE (skip the step), a Selector FAILURE_IF_FALSE (try the next option);
    a Parallel or no parent gives SUCCESS_IF_FALSE, the report's default.
    """
    parent = behaviour.parent
    while isinstance(parent, py_trees.decorators.Decorator):
        parent = parent.parent
    if isinstance(parent, py_trees.composites.Selector):
        return Policy.FAILURE_IF_FALSE
    return Policy.SUCCESS_IF_FALSE


_NO_PARENT = object()   # "no parent seen yet" (None is a valid parent: a root behaviour)


def _check_policy(policy: Any, owner: str) -> Optional[Policy]:
    if policy is None or isinstance(policy, Policy):
        return policy
    if isinstance(policy, int) and not isinstance(policy, bool) and policy in (0, 1):
        return Policy(policy)
    hint = (" (pass arm_commander= by keyword: the third positional parameter is policy)"
            if hasattr(policy, "get_commander_state") else "")
    raise TypeError(f"{owner}: policy must be Policy.SUCCESS_IF_FALSE, Policy.FAILURE_IF_FALSE or None "
                    f"(default from the parent), got {policy!r}{hint}")


class ConditionalBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour whose action runs only if its condition holds.

    The condition is evaluated once per activation (the first tick after the behaviour was not
    RUNNING), never again while it is RUNNING (a subclass waiting in `pre_condition_status()`
    may also consult it while it waits: ConditionalCommanderBehaviour does). Returns:

    * the policy's status (SUCCESS or FAILURE) if the condition is false;
    * whatever `update_when_satisfied()` returns if it is true (the base returns SUCCESS);
    * FAILURE if the condition or the action raised; the exception text is recorded
      (`failure_message`, the feedback message and the current task's `last_error`), and the
      exception does not propagate, so the tick thread lives on.

    `policy=None` takes the default from the parent (see `default_policy_for`), resolved when the
    behaviour is activated, because py_trees sets the parent after construction.
    Subclasses that override `initialise()` or `setup()` call the base method.
    """

    SUCCESS_IF_FALSE = Policy.SUCCESS_IF_FALSE
    FAILURE_IF_FALSE = Policy.FAILURE_IF_FALSE
    Policies = Policy                                       # the published name of the enum
    published_aliases = {"condition_policy": "policy"}      # see task_trees.behaviours.published

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        published.install(cls)
        published.check_hooks(cls, commander=lambda c: hasattr(c, "update_when_ready"))

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, namespace: Optional[str] = None) -> None:
        super().__init__(name)
        owner = f"{type(self).__name__} '{name}'"
        self.condition: Condition = as_condition(condition_fn, owner=owner)
        self.policy: Optional[Policy] = _check_policy(policy, owner)
        self.resolved_policy: Optional[Policy] = self.policy
        self.failure_message: str = ""
        self._namespace: Optional[str] = namespace
        self._namespace_fixed = namespace is not None
        self._client: Optional[py_trees.blackboard.Client] = None
        self._condition_checked = False
        # The default policy of the last parent seen (see _resolve_policy): the parent is known
        # only once the tree is built, and asking for it on every activation is the tick's cost.
        self._policy_parent: Any = _NO_PARENT
        self._parent_policy: Policy = Policy.SUCCESS_IF_FALSE

    # -- py_trees lifecycle ------------------------------------------------------------------
    def setup(self, **kwargs: Any) -> None:
        """Takes `blackboard_namespace` (the task manager's) unless one was given at construction,
        and `task_manager` (for :meth:`wake_tree`)."""
        self._task_manager = kwargs.get("task_manager", getattr(self, "_task_manager", None))
        namespace = kwargs.get("blackboard_namespace")
        if namespace and not self._namespace_fixed and namespace != self._namespace:
            self._namespace = namespace
            self._drop_client()
        self.resolved_policy = self._resolve_policy()

    def wake_tree(self) -> None:
        """Ask the task manager ticking this behaviour (if any) to tick at once: for work that
        ends in another thread (a sensor's answer), so the tree sees it without waiting out the
        tick period. Never blocks; callable from any thread."""
        wake = getattr(getattr(self, "_task_manager", None), "wake", None)
        if callable(wake):
            wake()

    def initialise(self) -> None:
        self._condition_checked = False
        self.failure_message = ""
        self.feedback_message = ""
        self.resolved_policy = self._resolve_policy()

    def _resolve_policy(self) -> Policy:
        """The explicit policy, else default_policy_for(self), remembered per parent: a parent
        that is a composite decides alone and is cached; through a decorator the ancestors
        decide, and they may be re-parented, so that case is looked up every time."""
        if self.policy is not None:
            return self.policy
        parent = self.parent
        if parent is not self._policy_parent:
            policy = default_policy_for(self)
            if isinstance(parent, py_trees.decorators.Decorator):
                return policy
            self._policy_parent, self._parent_policy = parent, policy
        return self._parent_policy

    def update(self) -> Status:
        phase = "condition"
        try:
            if not self._condition_checked:
                waiting = self.pre_condition_status()
                if waiting is not None:
                    return waiting
                satisfied = self.is_condition_satisfied()
                self._condition_checked = True
                if not satisfied:
                    return self.status_if_false()
            phase = "action"
            return self.update_when_satisfied()
        except Exception as exc:  # noqa: BLE001 - a fault of one behaviour must not kill the tick thread
            return self.fail(f"exception in {phase}: {type(exc).__name__}: {exc}")

    def shutdown(self) -> None:
        self._drop_client()

    # -- hooks for subclasses ----------------------------------------------------------------
    def pre_condition_status(self) -> Optional[Status]:
        """Before the condition is evaluated: None to evaluate now, or a status to return instead
        (RUNNING to wait for a settled state, FAILURE to give up)."""
        return None

    def is_condition_satisfied(self) -> bool:
        """Evaluates the compiled condition (exceptions propagate to update(), which records them)."""
        return self.condition.evaluate()

    def update_when_satisfied(self) -> Status:
        """The action, called while the condition (evaluated at activation) held. Default: a
        subclass's `update_if_true()` (the published hook name) if it defines one, else SUCCESS."""
        if type(self).update_if_true is not ConditionalBehaviour.update_if_true:
            return self.update_if_true()
        return Status.SUCCESS

    def update_if_true(self) -> Status:
        """The published name of the action hook; override this or `update_when_satisfied`."""
        return Status.SUCCESS

    def describe_parameters(self) -> dict[str, str]:
        """Parameters shown in the tabulated view of a tree (name -> readable value)."""
        return {}

    # -- helpers -----------------------------------------------------------------------------
    def status_if_false(self) -> Status:
        policy = self.resolved_policy or default_policy_for(self)
        if policy is Policy.FAILURE_IF_FALSE:
            self.feedback_message = f"condition false: {self.condition.describe()}"
            return Status.FAILURE
        self.feedback_message = f"skipped, condition false: {self.condition.describe()}"
        return Status.SUCCESS

    def fail(self, message: str) -> Status:
        """Record `message` as the reason of a failure and return FAILURE."""
        self.record_failure(message)
        return Status.FAILURE

    def record_failure(self, message: str) -> None:
        """Keep a failure message here and on the current task (for the tree's failure handler)."""
        self.failure_message = message
        self.feedback_message = message
        self.logger.warning(message)
        try:
            task = self.current_task()
        except Exception:  # noqa: BLE001 - recording must never raise
            task = None
        if task is not None and hasattr(task, "record_error"):
            task.record_error(f"{self.name}: {message}")

    @property
    def blackboard_namespace(self) -> str:
        return self._namespace or keys.ROOT_NAMESPACE

    def _blackboard(self) -> py_trees.blackboard.Client:
        if self._client is None:
            self._client = self.attach_blackboard_client(name=self.name, namespace=self.blackboard_namespace)
            self._client.register_key(key=keys.TASK, access=Access.READ)
            self._client.register_key(key=keys.SCENE, access=Access.READ)
        return self._client

    def _drop_client(self) -> None:
        if self._client is not None:
            self._client.unregister(clear=False)
            if self._client in self.blackboards:
                self.blackboards.remove(self._client)
            self._client = None

    def current_task(self) -> Any:
        """The task on the manager's blackboard, or None (no manager, or no task yet)."""
        try:
            return self._blackboard().get(keys.TASK)
        except KeyError:
            return None

    def scene_or_none(self) -> Any:
        """The task scene model on the manager's blackboard, or None."""
        try:
            return self._blackboard().get(keys.SCENE)
        except KeyError:
            return None

    def scene(self) -> Any:
        """The task scene model; raises LookupError naming the blackboard key if there is none."""
        scene = self.scene_or_none()
        if scene is None:
            raise LookupError(f"no task scene model on the blackboard at "
                              f"'{keys.absolute(self.blackboard_namespace, keys.SCENE)}'")
        return scene


published.install(ConditionalBehaviour)

_FINAL = (GeneralCommanderStates.SUCCEEDED, GeneralCommanderStates.ABORTED, GeneralCommanderStates.ERROR)
_NOT_IDLE = (GeneralCommanderStates.BUSY, GeneralCommanderStates.INIT)

BusyCheck = Callable[[], Optional[str]]


class ConditionalCommanderBehaviour(ConditionalBehaviour):
    """A conditional behaviour that runs one asynchronous GeneralCommander command.

    Per activation (report 5.3/5.7, Figure 12):

    1. While the commander is BUSY with a command that is not this behaviour's (e.g. one still
       being aborted, or a lower branch's move) or INIT, the condition is evaluated first: false
       -> the policy's status at once (a behaviour with nothing to do never waits, so an idle
       priority branch neither holds a task back nor pre-empts it); true -> RUNNING until the
       commander is idle (re-evaluated on each tick of the wait), for at most `ready_timeout`
       seconds, then FAILURE.
    2. Once the commander is idle the condition is evaluated (the decisive evaluation, on a
       settled state); false -> the policy's status.
    3. A final state left by an earlier command is cleared (`reset_state()`), then
       `update_when_ready()` issues the command with `wait=False` and returns RUNNING (or FAILURE
       if it could not). The behaviour remembers the command id of the new outcome record and from
       then on reacts only to that record:
       BUSY -> `update_when_busy()` (RUNNING; FAILURE after aborting when `check_when_busy()`
       reports an error: the behaviour exception pattern); SUCCEEDED -> `tidy_up()` and SUCCESS;
       ABORTED / ERROR -> `tidy_up()` and FAILURE with the outcome's message recorded.
    4. Interrupted while its command runs (terminate(INVALID): a guard, a cancel, a timeout, a
       higher priority): `abort_move(wait=False)`, never blocking the tick.

    Behaviours never call the commander with `wait=True`.
    """

    published_positional: tuple[str, ...] = ("arm_commander",)   # after name, condition_fn, condition_policy

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, namespace: Optional[str] = None,
                 ready_timeout: float = 10.0) -> None:
        super().__init__(name, condition_fn, policy, namespace=namespace)
        if arm_commander is None:
            raise ValueError(f"{type(self).__name__} '{name}': arm_commander is required")
        if not (isinstance(ready_timeout, (int, float)) and ready_timeout > 0):
            raise ValueError(f"{type(self).__name__} '{name}': ready_timeout must be > 0 s, got {ready_timeout!r}")
        self.arm_commander = arm_commander
        self.ready_timeout = float(ready_timeout)
        self._busy_checks: list[BusyCheck] = []
        self._command_id: Optional[int] = None
        self._command_done = False
        self._abort_sent = False
        self._wait_started: Optional[float] = None

    # -- py_trees lifecycle ------------------------------------------------------------------
    def initialise(self) -> None:
        super().initialise()
        self._command_id = None
        self._command_done = False
        self._abort_sent = False
        self._wait_started = None

    def terminate(self, new_status: Status) -> None:
        """On interruption, abort this behaviour's own command if it is still running."""
        if new_status == Status.INVALID:
            try:
                self.abort_command()
            except Exception as exc:  # noqa: BLE001 - terminate must not raise into the tree
                self.record_failure(f"abort on interruption failed: {type(exc).__name__}: {exc}")

    # -- the commander state machine ---------------------------------------------------------
    def pre_condition_status(self) -> Optional[Status]:
        if self.arm_commander.get_commander_state() in _NOT_IDLE and not self.is_condition_satisfied():
            # Condition before the busy wait: waiting (RUNNING) with nothing to do would let an
            # idle priority branch of the root Selector pre-empt the task whose move keeps the
            # commander busy. (The published base waited first; its root was a memory Sequence.)
            self._wait_started = None
            return self.status_if_false()
        return self._wait_until_idle()

    def update_when_satisfied(self) -> Status:
        if self._command_id is None:
            return self._issue()
        return self._track()

    def _wait_until_idle(self) -> Optional[Status]:
        state = self.arm_commander.get_commander_state()
        if state not in _NOT_IDLE:
            self._wait_started = None
            return None
        now = time.monotonic()
        if self._wait_started is None:
            self._wait_started = now
        elif now - self._wait_started > self.ready_timeout:
            return self.fail(f"the commander stayed {state.name} with another command for more than "
                             f"{self.ready_timeout:g} s")
        self.feedback_message = f"waiting for the commander ({state.name})"
        return Status.RUNNING

    def _issue(self) -> Status:
        waiting = self._wait_until_idle()
        if waiting is not None:
            return waiting
        if self.arm_commander.get_commander_state() in _FINAL:
            # A final state left by an earlier command must not be taken for this one's outcome.
            self.arm_commander.reset_state()
        before = self.arm_commander.get_latest_outcome()
        before_id = getattr(before, "command_id", None)
        status = self.update_when_ready()
        if status != Status.RUNNING:
            return status
        outcome = self.arm_commander.get_latest_outcome()
        if outcome is None or outcome.command_id == before_id:
            return self.fail("the commander registered no new command after update_when_ready()")
        self._command_id = outcome.command_id
        if outcome.state.is_final:
            return self._track()   # rejected or finished at once: report it in this tick
        return Status.RUNNING

    def _track(self) -> Status:
        outcome = self.arm_commander.get_latest_outcome()
        if outcome is None or outcome.command_id != self._command_id:
            latest = getattr(outcome, "command_id", None)
            return self.fail(f"lost track of command #{self._command_id}: the commander's latest "
                             f"command is #{latest} (another client commanded the arm)")
        state = outcome.state
        if state is GeneralCommanderStates.BUSY:
            plan_ahead.offer(self)   # once it executes: plan the next move from where it ends
            return self.update_when_busy()
        self._command_done = True
        if state is GeneralCommanderStates.SUCCEEDED:
            self.tidy_up()
            return Status.SUCCESS
        message = (f"command #{outcome.command_id} '{outcome.description}' ended {state.name}"
                   f" [{getattr(outcome.error_code, 'name', outcome.error_code)}]: {outcome.message}")
        self.tidy_up()
        return self.fail(message)

    # -- hooks for subclasses ----------------------------------------------------------------
    def update_when_ready(self) -> Status:
        """Issue the command with `wait=False`; RUNNING if issued, FAILURE if it could not be."""
        return self.fail(f"{type(self).__name__} does not implement update_when_ready()")

    def update_when_busy(self) -> Status:
        """Called each tick while this behaviour's command runs. RUNNING, or FAILURE after an abort
        when `check_when_busy()` reports an error (the behaviour exception pattern)."""
        error = self.check_when_busy()
        if error:
            self.abort_command()
            return self.fail(error)
        return Status.RUNNING

    def check_when_busy(self) -> Optional[str]:
        """An error message if the running command must be stopped, else None. The default runs
        the checks added with `add_busy_check()`; subclasses may override (call super())."""
        for check in self._busy_checks:
            error = check()
            if error:
                return error
        return None

    def add_busy_check(self, check: BusyCheck) -> "ConditionalCommanderBehaviour":
        """Add an error check run while the command is BUSY (returns an error string or None)."""
        if not callable(check):
            raise TypeError(f"{type(self).__name__} '{self.name}': busy check must be callable, got {check!r}")
        self._busy_checks.append(check)
        return self

    def tidy_up(self) -> None:
        """Called once the command ended (SUCCEEDED, ABORTED, ERROR): returns the commander to READY."""
        self.arm_commander.reset_state()

    # -- helpers -----------------------------------------------------------------------------
    @property
    def command_id(self) -> Optional[int]:
        """The id of the command this activation issued (None before issuing)."""
        return self._command_id

    def abort_command(self) -> None:
        """Request, without waiting, the abort of this behaviour's command if it still runs."""
        if self._command_id is None or self._command_done or self._abort_sent:
            return
        outcome = self.arm_commander.get_latest_outcome()
        if outcome is None or outcome.command_id != self._command_id or outcome.state.is_final:
            return   # never abort another client's command
        self._abort_sent = True
        self.arm_commander.abort_move(wait=False)
