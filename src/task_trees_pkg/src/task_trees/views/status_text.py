"""The task status as a few lines of text and a colour, ROS-free (what the status marker node,
`task_trees.ros.status_marker`, shows in RViz as a text marker).

The input is a status report as the task server publishes it (its fields: task_id, name, state,
result, message, running_behaviour, progress (a dict with its text); missing fields are left out
of the text).
"""
from __future__ import annotations

import json
from typing import Any, Mapping, Tuple

from arm_commander.validation.checks import short_text

__all__ = ["IDLE_TEXT", "STATE_COLOURS", "status_text", "status_colour", "parse_status"]

IDLE_TEXT = "no task yet"
#: RGBA by task state; any other state is drawn in OTHER_COLOUR
STATE_COLOURS = {
    "WORKING": (1.0, 0.85, 0.1, 1.0), "SUBMITTED": (0.9, 0.9, 0.9, 1.0),
    "SUCCEEDED": (0.2, 0.9, 0.2, 1.0), "FAILED": (1.0, 0.25, 0.2, 1.0), "ABORTED": (1.0, 0.25, 0.2, 1.0),
    "GUARD_ABORTED": (1.0, 0.25, 0.2, 1.0), "INVALID": (1.0, 0.25, 0.2, 1.0), "CANCELLED": (1.0, 0.6, 0.2, 1.0),
}
OTHER_COLOUR = (0.8, 0.8, 0.8, 1.0)
LINE_LENGTH = 60   # characters of the message line (RViz draws a text marker on one billboard)


def parse_status(data: str) -> dict:
    """The status report of the JSON text ``data``; ValueError saying what is wrong with it."""
    try:
        status = json.loads(data)
    except ValueError as exc:
        raise ValueError(f"task status is not JSON ({exc}): {short_text(data)}") from None
    if not isinstance(status, dict):
        raise ValueError(f"task status is not a JSON object: {short_text(data)}")
    return status


def status_text(status: Mapping[str, Any]) -> str:
    """``task <id> (<name>): <state>`` then the running behaviour and the message, one a line (the
    name is left out when the id already starts with it, as the task manager's ids do)."""
    if not status:
        return IDLE_TEXT
    task_id, name = str(status.get("task_id") or ""), str(status.get("name") or "")
    head = task_id if name and task_id.startswith(name) else " ".join(v for v in (task_id, name and f"({name})") if v)
    state = str(status.get("state") or "?")
    lines = [f"task {head}: {state}" if head else f"task: {state}"]
    progress = status.get("progress")
    if isinstance(progress, Mapping) and progress.get("text"):
        lines.append(f"progress: {short_text(progress['text'], LINE_LENGTH)}")
    if status.get("running_behaviour"):
        lines.append(f"running: {short_text(status['running_behaviour'], LINE_LENGTH)}")
    if status.get("message"):
        lines.append(short_text(status["message"], LINE_LENGTH))
    return "\n".join(lines)


def status_colour(status: Mapping[str, Any]) -> Tuple[float, float, float, float]:
    """The colour of a status report's text (by its state)."""
    return STATE_COLOURS.get(str(status.get("state", "")), OTHER_COLOUR)
