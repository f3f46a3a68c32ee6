"""The skeleton of an application's behaviour tree (report appendix A.3, Figures A.3.1/A.3.2).

::

    root  Selector(memory=False)           priorities re-evaluated on every tick
    ├── global_guards                      RUNNING while an e-stop is latched: preempts all below
    ├── init_once                          RunOnce(initialisation subtree), e.g. move to a start pose
    ├── <priority branches>                app subtrees: FAILURE when inactive, RUNNING when active
    ├── do_work  Selector(memory=False)
    │   ├── task_<Name>  Sequence(memory=True)
    │   │   ├── is_<Name>                  CheckTaskName: a SUBMITTED task of this name?
    │   │   ├── validate_<Name>            ValidateTaskParameters (optional): else INVALID
    │   │   ├── start_<Name>               SetTaskWorking
    │   │   ├── guard_<Name>               TaskGuard(the application's task subtree)
    │   │   └── succeed_<Name>             SetTaskSucceeded
    │   ├── ...
    │   ├── unknown_task                   UnknownTaskHandler -> INVALID
    │   └── task_failed                    FailureHandler -> FAILED with the failing message
    ├── idle_timeout  Sequence(memory=True) [IdleTimeoutCheck, hook subtree]   (optional)
    └── idle                               Running: the tree idles when nothing else runs

A branch higher in `root` that turns RUNNING makes py_trees stop (terminate(INVALID)) the lower
running branch, so a priority branch or the e-stop really interrupts the task trunk, and the
interrupted ConditionalCommanderBehaviour aborts its command without blocking. Tasks sit above the
idle-timeout hook, so a new task preempts an idle-time move.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import py_trees

from task_trees.behaviours.conditions import ConditionForm
from task_trees.behaviours.flow import RunOnce
from task_trees.behaviours.task import (
    CheckTaskName,
    FailureHandler,
    GlobalGuardBranch,
    IdleTimeoutCheck,
    SetTaskSucceeded,
    SetTaskWorking,
    TaskGuard,
    UnknownTaskHandler,
    ValidateTaskParameters,
    Validator,
)
from task_trees.manager.task import TaskStates

SubtreeSource = Union[py_trees.behaviour.Behaviour, Callable[[], py_trees.behaviour.Behaviour]]


def materialise(source: SubtreeSource, what: str) -> py_trees.behaviour.Behaviour:
    """A behaviour from a behaviour or a zero-argument builder; raises TypeError naming `what`."""
    node = source() if callable(source) and not isinstance(source, py_trees.behaviour.Behaviour) else source
    if not isinstance(node, py_trees.behaviour.Behaviour):
        raise TypeError(f"{what}: expected a py_trees behaviour or a function building one, got {node!r}")
    if node.parent is not None:
        raise ValueError(f"{what}: behaviour '{node.name}' already has a parent '{node.parent.name}'")
    return node


@dataclass
class TaskRegistration:
    """What an application registers for one task class: the subtree and its parameter check."""

    name: str
    subtree: SubtreeSource
    validator: Optional[Validator] = None
    guard_condition: ConditionForm = True
    guard_trip_state: Optional[TaskStates] = None   # the state a false guard condition ends the task in


@dataclass
class Skeleton:
    """The built tree and handles on its named parts."""

    root: py_trees.composites.Selector
    do_work: py_trees.composites.Selector
    task_branches: dict = field(default_factory=dict)       # task name -> its task_<Name> Sequence
    init_branch: Optional[RunOnce] = None
    priority_branches: list = field(default_factory=list)
    idle_timeout_check: Optional[IdleTimeoutCheck] = None


def build_task_branch(registration: TaskRegistration) -> py_trees.composites.Sequence:
    """The branch of one task class: check name, validate, set WORKING, guarded subtree, SUCCEEDED."""
    name = registration.name
    subtree = materialise(registration.subtree, f"task {name!r} subtree")
    children: list[py_trees.behaviour.Behaviour] = [CheckTaskName(f"is_{name}", name)]
    if registration.validator is not None:
        children.append(ValidateTaskParameters(f"validate_{name}", registration.validator))
    children += [SetTaskWorking(f"start_{name}"),
                 TaskGuard(f"guard_{name}", subtree, registration.guard_condition,
                           trip_state=registration.guard_trip_state),
                 SetTaskSucceeded(f"succeed_{name}")]
    return py_trees.composites.Sequence(f"task_{name}", memory=True, children=children)


def build_skeleton(*, registrations: Sequence[TaskRegistration], guard_branch: Optional[GlobalGuardBranch],
                   init: Optional[SubtreeSource] = None,
                   priority_branches: Sequence[tuple[str, SubtreeSource]] = (),
                   idle_timeout: Optional[tuple[float, SubtreeSource, Callable[[], Optional[float]]]] = None,
                   root_name: str = "root") -> Skeleton:
    """Assemble the A.3 skeleton (see the module docstring) from the application's parts."""
    branches: dict[str, py_trees.composites.Sequence] = {}
    for registration in registrations:
        branches[registration.name] = build_task_branch(registration)
    known: Mapping[str, Any] = branches
    do_work = py_trees.composites.Selector("do_work", memory=False, children=[
        *branches.values(),
        UnknownTaskHandler("unknown_task", known_names=lambda: list(known)),
        FailureHandler("task_failed", branches=lambda: known),
    ])
    children: list[py_trees.behaviour.Behaviour] = []
    if guard_branch is not None:
        children.append(guard_branch)
    init_branch = None
    if init is not None:
        init_branch = RunOnce("init_once", materialise(init, "initialisation branch"))
        children.append(init_branch)
    priority_nodes = []
    for name, source in priority_branches:
        node = materialise(source, f"priority branch {name!r}")
        priority_nodes.append(node)
        children.append(node)
    children.append(do_work)
    idle_check = None
    if idle_timeout is not None:
        timeout, hook, idle_since = idle_timeout
        idle_check = IdleTimeoutCheck("idle_for_timeout", timeout, idle_since)
        children.append(py_trees.composites.Sequence("idle_timeout", memory=True, children=[
            idle_check, materialise(hook, "idle-timeout hook")]))
    children.append(py_trees.behaviours.Running("idle"))
    root = py_trees.composites.Selector(root_name, memory=False, children=children)
    return Skeleton(root=root, do_work=do_work, task_branches=branches, init_branch=init_branch,
                    priority_branches=priority_nodes, idle_timeout_check=idle_check)
