"""How far a long task is (report 2.6): `TaskProgress` and `report_progress`.

A task's behaviours say how much of its work is done, e.g. 5 of 12 units counted as "item", and
the task server carries it in the task status and the action feedback (`task_trees_pkg/
TaskProgress`). The behaviour side needs no access to the manager: a behaviour calls
`report_progress(task, done, total, unit)` with the running task (`ConditionalBehaviour.
current_task()`), or the tree holds a `task_trees.behaviours.progress.ReportProgress` leaf.

`TaskProgress` is immutable and validated: non-negative whole numbers, ``done <= total`` unless
``total == 0`` (the task counts nothing, or does not know how much there is: the text may still
say what it is doing, e.g. "part 3" for a run with a time limit only).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from arm_commander.validation.checks import short_repr

__all__ = ["TaskProgress", "NO_PROGRESS", "report_progress", "MAX_PROGRESS_TEXT"]

#: Longest progress text kept (characters); longer text is cut with an ellipsis.
MAX_PROGRESS_TEXT = 200


def _count(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"task progress: {what} must be a non-negative whole number, got {short_repr(value)}")
    return int(value)


@dataclass(frozen=True)
class TaskProgress:
    """`done` of `total` units of work, counted as `unit` ("item", "part", ...); `text` for
    people (default: "<unit> <done>/<total>", or "<unit> <done>" when total is 0)."""

    done: int = 0
    total: int = 0
    unit: str = ""
    text: str = ""

    def __post_init__(self) -> None:
        done, total = _count(self.done, "done"), _count(self.total, "total")
        if total and done > total:
            raise ValueError(f"task progress: done {done} is more than total {total}")
        for name in ("unit", "text"):
            if not isinstance(getattr(self, name), str):
                raise ValueError(f"task progress: {name} must be a string, got {short_repr(getattr(self, name))}")
        text = self.text or self.default_text(done, total, self.unit)
        if len(text) > MAX_PROGRESS_TEXT:
            text = text[:MAX_PROGRESS_TEXT - 3] + "..."
        object.__setattr__(self, "text", text)

    @staticmethod
    def default_text(done: int, total: int, unit: str) -> str:
        if not unit and not total and not done:
            return ""
        count = f"{done}/{total}" if total else f"{done}"
        return f"{unit} {count}" if unit else count

    @property
    def counted(self) -> bool:
        """True when the task counts its work (total > 0)."""
        return self.total > 0

    @property
    def fraction(self) -> Optional[float]:
        """done / total in [0, 1], None when the task counts nothing."""
        return self.done / self.total if self.total else None

    def as_dict(self) -> dict:
        return {"done": self.done, "total": self.total, "unit": self.unit, "text": self.text}


#: What a task reports before any behaviour said how far it is.
NO_PROGRESS = TaskProgress()


def report_progress(task: Any, done: int, total: int = 0, unit: str = "", text: str = "") -> Optional[TaskProgress]:
    """Set the progress of `task` (a `Task`, or None: no task, nothing done); the progress set.

    Raises ValueError for bad counts (see `TaskProgress`)."""
    progress = TaskProgress(done, total, unit, text)
    if task is None:
        return None
    task.set_progress(progress)
    return progress
