"""`ReportProgress`: a leaf that sets how far the running task is (report 2.6).

Put it where a unit of a long task's work is done, e.g. after each item of a `CycleUntil`::

    Sequence("one_item", memory=True, children=[
        do_one_item,
        ReportProgress("report_item_done", done=lambda: context.items_done(), total=12, unit="item")])

`done` and `total` are whole numbers or functions returning one (evaluated at each tick, in the
tick thread); the leaf sets the task's `TaskProgress` (task_trees.manager.progress) through the
manager's blackboard (the running task) and returns SUCCESS at once. A count that is not valid
(negative, done > total) fails the leaf with the reason: it is the tree's bug, better seen than
hidden. Without a running task (a tree ticked outside a manager) it only sets its feedback.
Behaviours of an application may instead call `task_trees.manager.progress.report_progress`
with `self.current_task()`.
"""
from __future__ import annotations

from typing import Any, Optional, Union

from py_trees.common import Status

from task_trees.behaviours import binding
from task_trees.behaviours.base import ConditionalBehaviour, Policy
from task_trees.behaviours.conditions import Condition, ConditionForm
from task_trees.manager.progress import TaskProgress

__all__ = ["ReportProgress"]


class ReportProgress(ConditionalBehaviour):
    """Sets the running task's progress to `done` of `total` `unit` (see the module docstring)."""

    #: it neither moves the arm nor changes the scene: planning ahead passes over it
    plan_ahead_transparent = True

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, done: Any, total: Any = 0, unit: str = "",
                 text: Any = "", **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        for what, value in (("done", done), ("total", total)):
            if not (binding.is_function(value) or (isinstance(value, int) and not isinstance(value, bool))):
                raise TypeError(f"ReportProgress '{name}': {what} must be a whole number or a function returning "
                                f"one, got {value!r}")
        if not isinstance(unit, str):
            raise TypeError(f"ReportProgress '{name}': unit must be a string, got {unit!r}")
        self.done, self.total, self.unit, self.text = done, total, unit, text
        self.reported: Optional[TaskProgress] = None

    def describe_parameters(self) -> dict[str, str]:
        return {"done": binding.describe(self.done), "total": binding.describe(self.total), "unit": repr(self.unit)}

    def update_when_satisfied(self) -> Status:
        try:
            progress = TaskProgress(binding.evaluate(self.done), binding.evaluate(self.total), self.unit,
                                    str(binding.evaluate(self.text) or ""))
        except ValueError as exc:
            return self.fail(str(exc))
        task = self.current_task()
        if task is not None:
            task.set_progress(progress)
        self.reported = progress
        self.feedback_message = progress.text
        return Status.SUCCESS
