"""task_trees_pkg/TaskStatus and TaskProgress messages <-> the ROS-free status and progress.

`status_message(status, goal_id)` is what the task server publishes on its status topic (a
`task_trees.manager.task_service.TaskStatus`, or a mapping of its fields, e.g. for a goal
rejected before it became a task); `status_fields(msg)` the plain dict of a received message
(what `task_trees.views.status_text` and the mission runners read); `progress_message` and
`progress_of` convert the progress alone (the Task action's feedback carries it).
"""
from __future__ import annotations

from typing import Any, Mapping, Union

import rospy
from task_trees_pkg.msg import TaskProgress as TaskProgressMsg
from task_trees_pkg.msg import TaskStatus as TaskStatusMsg

from task_trees.manager.progress import NO_PROGRESS, TaskProgress
from task_trees.manager.task_service import TaskStatus

__all__ = ["status_message", "status_fields", "progress_message", "progress_of"]

MAX_TEXT = 2000   # characters of a free text field (message, result) on the topic


def progress_message(progress: TaskProgress) -> Any:
    """The TaskProgress message of a progress."""
    return TaskProgressMsg(done=progress.done, total=progress.total, unit=progress.unit, text=progress.text)


def progress_of(msg: Any) -> TaskProgress:
    """The progress a TaskProgress message says; NO_PROGRESS for one that is not valid (a
    newer or foreign publisher: shown as nothing rather than raising in a callback)."""
    try:
        return TaskProgress(int(msg.done), int(msg.total), str(msg.unit), str(msg.text))
    except (ValueError, TypeError, AttributeError):
        return NO_PROGRESS


def status_message(status: Union[TaskStatus, Mapping[str, Any]], goal_id: str = "") -> Any:
    """The TaskStatus message of a status (stamp: its `stamp`, s of ROS time)."""
    fields = status.as_dict() if isinstance(status, TaskStatus) else dict(status)
    progress = fields.get("progress") or NO_PROGRESS
    if isinstance(progress, Mapping):
        progress = TaskProgress(**progress)
    msg = TaskStatusMsg(task_id=str(fields.get("task_id", "")), name=str(fields.get("name", "")),
                        state=str(fields.get("state", "")), result=str(fields.get("result", ""))[:MAX_TEXT],
                        message=str(fields.get("message", ""))[:MAX_TEXT],
                        running_behaviour=str(fields.get("running_behaviour", "")),
                        goal_id=str(fields.get("goal_id", goal_id) or goal_id), progress=progress_message(progress))
    msg.header.stamp = rospy.Time.from_sec(max(0.0, float(fields.get("stamp", 0.0))))
    return msg


def status_fields(msg: Any) -> dict:
    """The fields of a TaskStatus message as a dict (progress as a dict, stamp in s)."""
    return {"task_id": msg.task_id, "name": msg.name, "state": msg.state, "result": msg.result,
            "message": msg.message, "running_behaviour": msg.running_behaviour, "goal_id": msg.goal_id,
            "stamp": msg.header.stamp.to_sec(), "progress": progress_of(msg.progress).as_dict()}
