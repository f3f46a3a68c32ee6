"""The tabulated view of a behaviour subtree (report section 5.5), generated from the tree itself.

One row per node, depth first: node name (indented by depth), behaviour class, condition (the
readable text of its condition form; "Nil" for nodes without one) and parameters. Rendered as
aligned text or as a markdown table.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import py_trees

from task_trees.behaviours.base import ConditionalBehaviour
from task_trees.behaviours.conditions import callable_name
from task_trees.behaviours.flow import ConditionGuard, CycleUntil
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
)

NIL = "Nil"


@dataclass(frozen=True)
class Row:
    """One node of the table."""

    depth: int
    name: str
    behaviour_class: str
    condition: str
    parameters: str


def walk(node: py_trees.behaviour.Behaviour, depth: int = 0) -> Iterator[tuple[int, py_trees.behaviour.Behaviour]]:
    """(depth, node) for the subtree under `node`, depth first (the table's row order)."""
    yield depth, node
    for child in node.children:
        yield from walk(child, depth + 1)


def condition_text(node: py_trees.behaviour.Behaviour) -> str:
    """The readable condition of a node, NIL if it has none."""
    if isinstance(node, ConditionalBehaviour):
        return node.condition.describe()
    if isinstance(node, TaskGuard):
        extra = node.extra_condition
        base = "task working and not cancelled"
        return base if extra.is_constant_true else f"{base} and {extra.describe()}"
    if isinstance(node, ConditionGuard):
        return node.guard_condition.describe()
    if isinstance(node, CycleUntil):
        return f"until {node.done_condition.describe()}"
    if isinstance(node, py_trees.decorators.EternalGuard):
        return f"{callable_name(node.condition)}()"
    if isinstance(node, GlobalGuardBranch):
        return f"{node.guard.name} tripped (latched until reset)"
    return NIL

_SETS = {SetTaskWorking: "WORKING", SetTaskSucceeded: "SUCCEEDED", UnknownTaskHandler: "INVALID",
         FailureHandler: "FAILED"}


def parameters_text(node: py_trees.behaviour.Behaviour) -> str:
    """The readable parameters of a node ("" if none are known)."""
    params: dict[str, str] = {}
    if isinstance(node, ConditionalBehaviour):
        params.update(node.describe_parameters())
        if node.policy is not None:
            params["policy"] = node.policy.name
    elif isinstance(node, CheckTaskName):
        params["check"] = f"task.name == {node.task_name!r} and task.state == SUBMITTED"
    elif isinstance(node, ValidateTaskParameters):
        params["validator"] = f"{callable_name(node.validator)}()"
    elif isinstance(node, IdleTimeoutCheck):
        params["timeout"] = f"{node.timeout:g} s"
    elif type(node) in _SETS:
        params["sets"] = f"task.state = {_SETS[type(node)]}"
    elif isinstance(node, CycleUntil) and node.max_cycles is not None:
        params["max_cycles"] = str(node.max_cycles)
    elif isinstance(node, py_trees.behaviours.CheckBlackboardVariableValue):
        check = node.check
        # py_trees 2.2 keeps the compared value as a generator (there is no `value` attribute).
        params["check"] = f"{check.variable} {callable_name(check.operator)} {check.value_generator()!r}"
    elif isinstance(node, py_trees.behaviours.SetBlackboardVariable):
        params["set"] = node.variable_name
    elif isinstance(node, (py_trees.composites.Sequence, py_trees.composites.Selector)):
        params["memory"] = str(node.memory)
    return ", ".join(f"{k}={v}" for k, v in params.items())


def tabulate(root: py_trees.behaviour.Behaviour, *, leaves_only: bool = False) -> list[Row]:
    """The rows of the subtree under `root` (composites and decorators included unless leaves_only)."""
    return [row_of(node, depth) for depth, node in walk(root) if not (leaves_only and node.children)]


def row_of(node: py_trees.behaviour.Behaviour, depth: int = 0) -> Row:
    """The table row of one node at `depth`."""
    return Row(depth, node.name, type(node).__name__, condition_text(node), parameters_text(node))


HEADERS = ("Node Names", "Behaviour Classes", "Conditions", "Parameters")


def _cells(rows: list[Row], indent: str) -> list[tuple[str, str, str, str]]:
    return [(indent * r.depth + r.name, r.behaviour_class, r.condition, r.parameters) for r in rows]


def as_text(root: py_trees.behaviour.Behaviour, *, leaves_only: bool = False) -> str:
    """The table as aligned plain text."""
    cells = [HEADERS] + _cells(tabulate(root, leaves_only=leaves_only), "  ")
    widths = [max(len(row[i]) for row in cells) for i in range(4)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + "\n"


def _md(cell: str) -> str:
    return cell.replace("|", "\\|") or " "


def as_markdown(root: py_trees.behaviour.Behaviour, *, leaves_only: bool = False) -> str:
    """The table as a markdown table (depth shown by non-breaking indentation of the name)."""
    rows = _cells(tabulate(root, leaves_only=leaves_only), "&nbsp;&nbsp;")
    lines = ["| " + " | ".join(HEADERS) + " |", "|" + "---|" * len(HEADERS)]
    lines += ["| " + " | ".join(_md(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
