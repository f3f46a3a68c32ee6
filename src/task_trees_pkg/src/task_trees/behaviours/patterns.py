"""Builders for the design patterns of report section 5.4 (and Figure 14/15).

* `task_guarded` - the task eternal guard: a task's sequence interrupted as soon as the task is
  no longer active (cancelled, aborted) or an extra condition (e.g. no e-stop) fails.
* `guarded` - the same with any condition form (not tied to a task).
* `convergence` - an ordered list of (condition, behaviour) steps that bring the arm from any of
  several starting states to one target (Figure 13).
* `sense_and_move_cycle` - sense, move, repeat until close enough (Figure 15).
* The behaviour exception pattern lives in `ConditionalCommanderBehaviour.check_when_busy()` /
  `add_busy_check()`; `with_busy_check` adds a check to a library behaviour without subclassing.
"""
from __future__ import annotations

from typing import Callable, Optional, Sequence, Union

import py_trees

from task_trees.behaviours.base import ConditionalBehaviour, ConditionalCommanderBehaviour, Policy
from task_trees.behaviours.conditions import Condition, ConditionForm, as_condition
from task_trees.behaviours.flow import ConditionCheck, ConditionGuard, CycleUntil
from task_trees.behaviours.task import TaskGuard

Step = tuple[Union[ConditionForm, Condition], py_trees.behaviour.Behaviour]


def _sequence(name: str, children: Union[py_trees.behaviour.Behaviour, Sequence[py_trees.behaviour.Behaviour]]
              ) -> py_trees.behaviour.Behaviour:
    if isinstance(children, py_trees.behaviour.Behaviour):
        return children
    return py_trees.composites.Sequence(name, memory=True, children=list(children))


def task_guarded(name: str, children: Union[py_trees.behaviour.Behaviour, Sequence[py_trees.behaviour.Behaviour]],
                 condition_fn: Union[ConditionForm, Condition] = True, *,
                 namespace: Optional[str] = None) -> TaskGuard:
    """A TaskGuard (EternalGuard) around a task's sequence (memory=True) of `children`: runs while
    the current task is WORKING, not cancelled and `condition_fn` holds; a cancelled task becomes
    CANCELLED once the sequence is stopped. Returns the sequence's status, or FAILURE when tripped."""
    return TaskGuard(name, _sequence(f"{name}_sequence", children), condition_fn, namespace=namespace)


def guarded(name: str, children: Union[py_trees.behaviour.Behaviour, Sequence[py_trees.behaviour.Behaviour]],
            condition_fn: Union[ConditionForm, Condition]) -> ConditionGuard:
    """An eternal guard with a condition form around a sequence (memory=True) of `children`."""
    return ConditionGuard(name, _sequence(f"{name}_sequence", children), condition_fn)


def convergence(name: str, steps: Sequence[Step], target: py_trees.behaviour.Behaviour) -> py_trees.composites.Sequence:
    """The convergence pattern: Sequence(memory=True) of the steps, then the target.

    Each step runs only if its condition holds at the moment the sequence reaches it and is
    skipped otherwise (SUCCESS_IF_FALSE), so the arm converges to the target through the
    intermediate poses that apply to where it starts. A ConditionalBehaviour step built with the
    default condition (True) takes the step's condition; any other behaviour is wrapped as
    "if condition then behaviour else skip". The sequence fails when a step that ran fails.
    """
    if not isinstance(target, py_trees.behaviour.Behaviour):
        raise TypeError(f"convergence '{name}': target must be a behaviour, got {target!r}")
    children: list[py_trees.behaviour.Behaviour] = []
    for i, step in enumerate(steps):
        if not (isinstance(step, tuple) and len(step) == 2 and isinstance(step[1], py_trees.behaviour.Behaviour)):
            raise TypeError(f"convergence '{name}': steps[{i}] must be a (condition, behaviour) pair, got {step!r}")
        condition, behaviour = step
        children.append(_conditional_step(f"{name}.steps[{i}]", condition, behaviour))
    children.append(target)
    return py_trees.composites.Sequence(name, memory=True, children=children)


def _conditional_step(where: str, condition: Union[ConditionForm, Condition],
                      behaviour: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour:
    compiled = as_condition(condition, owner=where)
    if isinstance(behaviour, ConditionalBehaviour):
        if not behaviour.condition.is_constant_true:
            raise ValueError(f"{where}: behaviour '{behaviour.name}' already has the condition "
                             f"{behaviour.condition.describe()}; give the condition in the step or in "
                             f"the behaviour, not both")
        behaviour.condition = compiled
        behaviour.policy = Policy.SUCCESS_IF_FALSE
        return behaviour
    # if condition: behaviour; else: skip -> Selector(memory) [ not condition , behaviour ]
    skip = py_trees.decorators.Inverter(f"{behaviour.name}_not_applicable",
                                        ConditionCheck(f"{behaviour.name}_applies", compiled))
    return py_trees.composites.Selector(f"{behaviour.name}_if", memory=True, children=[skip, behaviour])


def sense_and_move_cycle(name: str, sense: py_trees.behaviour.Behaviour, move: py_trees.behaviour.Behaviour,
                         done_fn: Union[ConditionForm, Condition], *,
                         precondition_fn: Union[ConditionForm, Condition] = True,
                         max_cycles: Optional[int] = None) -> py_trees.composites.Sequence:
    """The sense-and-move cycle (Figure 15): if the precondition holds (e.g. the object is
    sighted), repeat [sense, move] until `done_fn` holds (e.g. within delta of the object).

    Returns SUCCESS when done; FAILURE if the precondition is false, sensing fails (object lost),
    moving fails (e.g. collision detected in its update_when_busy) or `max_cycles` pass. The move
    usually takes its target as a function of what `sense` found (tick-tock time binding).
    """
    cycle = py_trees.composites.Sequence(f"{name}_sense_move", memory=True, children=[sense, move])
    return py_trees.composites.Sequence(name, memory=True, children=[
        ConditionCheck(f"{name}_precondition", precondition_fn),
        CycleUntil(f"{name}_until_done", cycle, done_fn, max_cycles=max_cycles),
    ])


def with_busy_check(behaviour: ConditionalCommanderBehaviour, check: Callable[[], Optional[str]]
                    ) -> ConditionalCommanderBehaviour:
    """The behaviour exception pattern without subclassing: while the behaviour's command is BUSY,
    `check()` returning an error string aborts the command and fails the behaviour with it."""
    if not isinstance(behaviour, ConditionalCommanderBehaviour):
        raise TypeError(f"with_busy_check: expected a ConditionalCommanderBehaviour, got {behaviour!r}")
    return behaviour.add_busy_check(check)
