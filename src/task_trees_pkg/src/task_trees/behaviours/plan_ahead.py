"""Planning the next move of a tree while the current one executes.

When the command of a ConditionalCommanderBehaviour starts executing (the commander reports where
its trajectory ends: ``GeneralCommander.trajectory_end()``), :func:`offer` looks at the
behaviours that follow it in its Sequence and plans the first one that will move, *from the
state the current trajectory ends in*, without executing it:

* which behaviours may be planned ahead: planning ahead calls a behaviour's target functions
  (and its condition) before its tick, so by default (``plan_ahead`` None) only a behaviour whose
  condition is constant true and whose targets have no function (constants, scene names) is;
  ``plan_ahead=True`` (a behaviour's attribute or MoveBehaviour keyword) says its functions and
  condition are pure reads of the state (the tree's cursor, the arm's pose) that may be called
  ahead; ``plan_ahead=False`` never;
* inside ``commander.planning_ahead(end)`` (``arm_commander.api.plan_ahead``) the condition of a
  ``plan_ahead=True`` behaviour is evaluated (a prediction: conditions that read the arm's pose
  see it at the trajectory's end); one predicted to be skipped (SUCCESS_IF_FALSE) passes the
  offer on to its next sibling, one predicted to fail stops it;
* the first behaviour predicted to run has its ``update_when_ready()`` called inside the same
  view: the move it would issue becomes a plan-only request from ``end``; the behaviour's
  attributes are restored afterwards (it has not started).

Two ahead: a move shorter than the planning of the move after it would end before that plan is
ready, and the tree would wait for it. So once the next move's plan is made (its handle says
where the plan ends), the look-ahead plans the move after it from there, in the same way, while
the current move still executes (at most :data:`MAX_DEPTH` moves ahead). It does so only where
nothing but moves lies between them: a transparent behaviour passed over (a cursor's advance)
may change what follows it. When the next move starts, its own look-ahead asks for the move
after it again, and the core answers with the plan it already has.

Nothing of the tree's semantics changes: when the next behaviour ticks, its condition is
evaluated as always and its ``update_when_ready()`` issues its move as always; the core executes
the pre-planned trajectory only if it still applies (the same request, the scene unchanged, the
measured start within tolerance: ``arm_commander.moves.plan_store``), else it plans afresh. A
pre-planned move whose behaviour is skipped, or whose target changed meanwhile, is never executed.
Behaviours other than moves (attaching an object, switching the end-effector: any behaviour that
is not a MoveBehaviour and does not declare ``plan_ahead=True``) end the look-ahead: what they do
may change the next target, and nothing of theirs may run early (the commander refuses its
world-changing calls inside the view). A behaviour that neither moves the arm nor changes the
scene (a camera capture, a progress report, a cursor) may say so with
``plan_ahead_transparent = True``: the look-ahead passes over it (never calling it) to the move
after it. ``ENABLED`` (or a commander's ``plan_ahead_enabled = False``) switches it off.

Where the next move is: the look-ahead follows the tree's flow after ``current`` succeeds (only
as far as :data:`MAX_STEPS` behaviours): the next child of a Sequence, else on past the end of
the Sequence; a Selector whose child succeeds succeeds; a :class:`~task_trees.behaviours.flow.CycleUntil`
whose child succeeds runs it again (predicted: the loop's condition is not evaluated ahead; when
the loop ends instead, the plan is simply never used). Entering a Sequence starts at its first
child; any other composite or decorator met ends the look-ahead. A prediction is only ever a
plan: a move whose request, scene or start differs from it at its tick plans afresh.
"""
from __future__ import annotations

import logging
from typing import Any, Iterator

import py_trees

from arm_commander.api.states import GeneralCommanderStates

__all__ = ["ENABLED", "MAX_STEPS", "MAX_DEPTH", "TRANSPARENT", "offer", "next_mover", "may_plan_ahead"]

#: switch for every tree of this process (the commander node's param ``plan_ahead`` is the other)
ENABLED = True
#: the attribute by which a behaviour that neither moves the arm nor changes the scene lets the look-ahead pass
TRANSPARENT = "plan_ahead_transparent"
#: behaviours the look-ahead follows the flow over at most (a loop of transparent behaviours ends)
MAX_STEPS = 64
#: moves planned ahead of the executing one at most (the next one, and the one after it)
MAX_DEPTH = 2
_log = logging.getLogger(__name__)


def _is_mover(behaviour: Any, commander: Any) -> bool:
    """A move of the same commander: a behaviour of the move library, or a commander behaviour
    that declares itself one (``plan_ahead=True``). Any other commander behaviour (attaching an
    object, switching the end-effector) ends the look-ahead: what it does may change the next move,
    and it must not run early (the commander refuses such calls inside the view as well)."""
    from task_trees.behaviours.move_base import MoveBehaviour

    if getattr(behaviour, "arm_commander", None) is not commander or not callable(
            getattr(behaviour, "update_when_ready", None)) or not hasattr(behaviour, "is_condition_satisfied"):
        return False
    return isinstance(behaviour, MoveBehaviour) or getattr(behaviour, "plan_ahead", None) is True


def next_mover(current: Any) -> Iterator[Any]:
    """The commander behaviours of the same commander that would tick after ``current`` succeeds,
    in the order of the tree's flow (see the module docstring), passing over transparent
    behaviours, up to the first behaviour that is neither (a generator)."""
    for node, _passed in _movers_after(current, True):
        yield node


def _movers_after(current: Any, through_transparent: bool) -> Iterator[tuple]:
    """(mover, whether a transparent behaviour lies between ``current`` and it), in flow order;
    a transparent behaviour ends it unless ``through_transparent``."""
    node = _next_leaf(current)
    passed = False
    for _ in range(MAX_STEPS):
        if node is None:
            return
        if _is_mover(node, current.arm_commander):
            yield node, passed
        elif getattr(node, TRANSPARENT, False) is not True or not through_transparent:
            return
        else:
            passed = True
        node = _next_leaf(node)


def _next_leaf(node: Any) -> Any:
    """The behaviour that ticks after ``node`` succeeds, or None where the flow cannot be followed
    ahead (the root, a composite other than a Sequence, a decorator other than CycleUntil)."""
    from task_trees.behaviours.flow import CycleUntil

    while True:
        parent = node.parent
        if isinstance(parent, py_trees.composites.Sequence):
            children = list(parent.children)
            at = children.index(node)
            if at + 1 < len(children):
                return _first_leaf(children[at + 1])
        elif isinstance(parent, CycleUntil):
            return _first_leaf(parent.decorated)
        elif not isinstance(parent, py_trees.composites.Selector):
            return None
        node = parent   # the end of a Sequence, or a Selector's child succeeded: the parent succeeds


def _first_leaf(node: Any) -> Any:
    while isinstance(node, py_trees.composites.Sequence) and node.children:
        node = node.children[0]
    return node


def offer(current: Any) -> list:
    """Plan ahead the move that follows ``current`` (see the module docstring), once per command
    of ``current``, and on a later call (a later tick of ``current``) the move after that one
    once its plan is made; the plan-only handles started (empty when nothing was planned).
    Never raises."""
    commander = current.arm_commander
    if not ENABLED or not getattr(commander, "plan_ahead_enabled", True):
        return []
    try:
        if getattr(current, "_ahead_offered_for", None) == current.command_id:
            return _plan_further(current, commander)
        end_of = getattr(commander, "trajectory_end", None)
        end = end_of() if callable(end_of) else None
        if end is None:
            return []   # not executing yet: the next tick offers again
        current._ahead_offered_for = current.command_id
        planned, handles, passed = _plan_next(current, commander, end, through_transparent=True)
        current._ahead_chain = [(planned, handles, passed)]
        return handles
    except Exception as exc:  # noqa: BLE001 - planning ahead is an optimisation: never break the tick
        current._ahead_chain = []
        _log.warning("%s: planning ahead failed: %s: %s", current.name, type(exc).__name__, exc)
        return []


def _plan_further(current: Any, commander: Any) -> list:
    """The next step of ``current``'s look-ahead: the move after the last one planned, from where
    that plan ends, once it is made (see "Two ahead" in the module docstring)."""
    chain = getattr(current, "_ahead_chain", None)
    if not chain or len(chain) >= MAX_DEPTH:
        return []
    planned, handles, passed = chain[-1]
    if planned is None or passed or len(handles) != 1:
        return []
    handle = handles[0]
    if not handle.done():
        return []   # a later tick looks again
    end, result = handle.trajectory_end, handle.result()
    if end is None or result is None or result.state is not GeneralCommanderStates.SUCCEEDED:
        chain.append((None, [], False))
        return []
    step = _plan_next(planned, commander, list(end), through_transparent=False)
    chain.append(step)
    return step[1]


def may_plan_ahead(behaviour: Any) -> bool:
    """Whether ``behaviour`` may be planned ahead (see the module docstring)."""
    from task_trees.behaviours import binding

    flag = getattr(behaviour, "plan_ahead", None)
    if flag is not None:
        return bool(flag)
    condition = getattr(behaviour, "condition", None)
    if condition is None or not condition.is_constant_true:
        return False
    values = list(getattr(behaviour, "_parameters", {}).values())
    values += [getattr(behaviour, "reference_frame", None), getattr(behaviour, "constraint_fn", None)]
    return not any(_has_function(v, binding) for v in values)


def _has_function(value: Any, binding: Any) -> bool:
    if isinstance(value, (list, tuple)):
        return any(_has_function(v, binding) for v in value)
    return binding.is_function(value)


def _plan_next(current: Any, commander: Any, end: list, through_transparent: bool) -> tuple:
    """(the behaviour planned ahead from ``end`` or None, its plan-only handles, whether a
    transparent behaviour lies between ``current`` and it)."""
    from task_trees.behaviours.base import Policy

    with commander.planning_ahead(end) as ahead:
        for behaviour, passed in _movers_after(current, through_transparent):
            if not may_plan_ahead(behaviour):
                return None, [], False
            saved = dict(behaviour.__dict__)
            try:
                if not behaviour.is_condition_satisfied():
                    if behaviour._resolve_policy() is Policy.SUCCESS_IF_FALSE:
                        continue   # predicted to be skipped: the one after it may move
                    return None, [], False
                behaviour.update_when_ready()
            finally:
                behaviour.__dict__.clear()
                behaviour.__dict__.update(saved)
            if ahead.refused:
                _log.debug("%s: %s not planned ahead: %s", current.name, behaviour.name, ahead.refused)
            elif ahead.handles:
                _log.debug("%s: planning %s ahead", current.name, behaviour.name)
            return behaviour, list(ahead.handles), passed
    return None, [], False
