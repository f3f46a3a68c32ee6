"""What a run report is drawn from: a run's bag as plain arrays and records (no ROS types).

:class:`RunData` is filled by the bag reader (:mod:`task_trees.report.ros.bag_data`) or built by
hand (tests); the plots, the HTML and the plug-ins read only it. Times are ROS time in seconds
(sim time under ``use_sim_time``): message stamps where the message has one, else the time the
recorder received it.

The timeline is derived here from plain records, so that it is the same for a bag of typed
messages and one of JSON in ``std_msgs/String``:

* :func:`task_intervals` / :func:`behaviour_intervals` from the task status records (one per
  change: task_id, name, state, running_behaviour, stamp);
* :func:`command_intervals` from an action's goal and result records (goal id, stamp, label;
  result status and outcome text);
* :func:`commander_intervals`: the commander BUSY while any command of it runs, else the state
  of its status topic (READY, ERROR: ...).
"""
from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

__all__ = ["Series", "JointLimits", "Interval", "RunData", "task_intervals", "behaviour_intervals",
           "command_intervals", "commander_intervals", "ReportDataError", "TERMINAL_TASK_STATES"]

#: Task states after which a task does nothing more (task_trees.states).
TERMINAL_TASK_STATES = ("SUCCEEDED", "FAILED", "ABORTED", "CANCELLED", "GUARD_ABORTED", "INVALID", "REFUSED")


class ReportDataError(ValueError):
    """The bag or run folder cannot give a report (the message names the path or topic)."""


@dataclass
class Series:
    """Samples of named channels: ``values[i, j]`` is channel ``names[j]`` at time ``t[i]``."""

    t: np.ndarray
    values: np.ndarray
    names: Tuple[str, ...]

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float).reshape(-1)
        self.names = tuple(self.names)
        self.values = np.asarray(self.values, dtype=float).reshape(len(self.t), len(self.names))

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class JointLimits:
    """Position [rad or m] and velocity limits per joint, and where they came from."""

    names: Tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    source: str = ""

    def of(self, joint: str) -> Optional[Tuple[float, float, float]]:
        """(lower, upper, max velocity) of ``joint``; None if the limits do not name it."""
        if joint not in self.names:
            return None
        i = self.names.index(joint)
        return float(self.lower[i]), float(self.upper[i]), float(self.velocity[i])


@dataclass
class Interval:
    """One bar of the timeline: on ``lane``, ``label`` from ``start`` to ``end`` [s], with its
    outcome (a task state, a command's result, a commander state; "" while it ran at the end)."""

    lane: str
    label: str
    start: float
    end: float
    outcome: str = ""
    detail: str = ""

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass
class RunData:
    """A run as the report sees it (see the module docstring)."""

    source: str                                  # the bag's path
    run_dir: Optional[pathlib.Path] = None       # the run folder (images, summary), if known
    summary: Dict[str, Any] = field(default_factory=dict)
    positions: Optional[Series] = None           # joint positions
    velocities: Optional[Series] = None          # joint velocities (from the joint states)
    limits: Optional[JointLimits] = None
    robot_config: str = ""                       # the robot config file the limits and FK came from
    ee_path: Optional[Series] = None             # x, y, z of the end-effector link in ee_frame
    ee_link: str = ""
    ee_frame: str = ""
    tasks: List[Interval] = field(default_factory=list)
    behaviours: List[Interval] = field(default_factory=list)
    commander: List[Interval] = field(default_factory=list)
    commands: List[Interval] = field(default_factory=list)
    messages: Dict[str, List[Tuple[float, Any]]] = field(default_factory=dict)  # topic -> (time, plain record)
    topic_types: Dict[str, str] = field(default_factory=dict)
    namespace: str = ""
    notes: List[str] = field(default_factory=list)   # how things were found (robot config, ...)

    def topic(self, name: str) -> str:
        """``name`` in the run's namespace (absolute names stay)."""
        if name.startswith("/"):
            return name
        return "/" + "/".join(p for p in (self.namespace.strip("/"), name) if p)

    def records(self, name: str) -> List[Tuple[float, Any]]:
        """The plain records of topic ``name`` (relative names in the run's namespace); [] if none."""
        return self.messages.get(self.topic(name), [])

    def time_range(self) -> Optional[Tuple[float, float]]:
        """The first and last time of the joint states, else of the tasks; None without either."""
        if self.positions is not None and len(self.positions):
            return float(self.positions.t[0]), float(self.positions.t[-1])
        if self.tasks:
            return min(i.start for i in self.tasks), max(i.end for i in self.tasks)
        return None


def _stamp(record: Mapping[str, Any], received: float) -> float:
    """A status record's own stamp (typed: header.stamp; JSON: stamp), else when it was received."""
    header = record.get("header")
    if isinstance(header, Mapping) and isinstance(header.get("stamp"), (int, float)) and header["stamp"] > 0:
        return float(header["stamp"])
    stamp = record.get("stamp")
    if isinstance(stamp, (int, float)) and math.isfinite(stamp) and stamp > 0:
        return float(stamp)
    return float(received)


def task_intervals(records: Sequence[Tuple[float, Mapping[str, Any]]], end: float) -> List[Interval]:
    """One interval per task id, from its first status to its terminal one (``end`` if none)."""
    spans: Dict[str, Interval] = {}
    for received, rec in records:
        task_id = str(rec.get("task_id") or "")
        if not task_id:
            continue   # a goal rejected before it became a task
        t = _stamp(rec, received)
        state = str(rec.get("state", ""))
        span = spans.setdefault(task_id, Interval("task", f"{rec.get('name', '')} ({task_id})", t, t))
        span.end = max(span.end, t)
        if state in TERMINAL_TASK_STATES:
            span.outcome, span.detail = state, str(rec.get("result", ""))
    for span in spans.values():
        if not span.outcome:
            span.end, span.outcome = max(span.end, end), "RUNNING"
    return sorted(spans.values(), key=lambda i: i.start)


def behaviour_intervals(records: Sequence[Tuple[float, Mapping[str, Any]]], end: float) -> List[Interval]:
    """The running behaviour over time: one interval per change of it (none while it is empty)."""
    out: List[Interval] = []
    current: Optional[Interval] = None
    for received, rec in records:
        t = _stamp(rec, received)
        name = str(rec.get("running_behaviour") or "")
        if rec.get("state") in TERMINAL_TASK_STATES:
            name = ""
        if current is not None and name == current.label:
            continue
        if current is not None:
            current.end = t
            out.append(current)
            current = None
        if name:
            current = Interval("behaviour", name, t, t, detail=str(rec.get("message", "")))
    if current is not None:
        current.end = max(current.start, end)
        out.append(current)
    return out


def command_intervals(lane: str, goals: Iterable[Tuple[float, str, str]],
                      results: Iterable[Tuple[float, str, str, str]], end: float) -> List[Interval]:
    """Commands of one action: ``goals`` (time, goal id, label), ``results`` (time, goal id,
    outcome, detail). A goal without a result ran to ``end`` (outcome "NO RESULT")."""
    done = {gid: (t, outcome, detail) for t, gid, outcome, detail in results}
    out = []
    for t, gid, label in goals:
        t_end, outcome, detail = done.get(gid, (max(t, end), "NO RESULT", ""))
        out.append(Interval(lane, label, t, max(t, t_end), outcome, detail))
    return sorted(out, key=lambda i: i.start)


def commander_intervals(status: Sequence[Tuple[float, str]], commands: Sequence[Interval], start: float,
                        end: float) -> List[Interval]:
    """The commander's state over [start, end]: BUSY while one of ``commands`` (its own, not the
    driver's) runs, else its latest status text (before the first: UNKNOWN)."""
    # The commander's lane starts with what is known of it: its first status or command.
    known = [t for t, _ in status] + [c.start for c in commands]
    if not known:
        return []
    start = max(start, min(known))
    busy: List[List[float]] = []
    for c in sorted(commands, key=lambda i: i.start):
        if busy and c.start <= busy[-1][1]:
            busy[-1][1] = max(busy[-1][1], c.end)
        else:
            busy.append([c.start, c.end])
    cuts = sorted({start, end, *(t for t, _ in status if start < t < end), *(x for b in busy for x in b
                                                                             if start < x < end)})
    out: List[Interval] = []
    for a, b in zip(cuts[:-1], cuts[1:], strict=False):
        mid = 0.5 * (a + b)
        if any(s <= mid <= e for s, e in busy):
            state = "BUSY"
        else:
            before = [text for t, text in status if t <= mid]
            state = before[-1] if before else "UNKNOWN"
        label = state.split(":")[0]
        if out and out[-1].label == label:
            out[-1].end = b
        else:
            out.append(Interval("commander", label, a, b, label, state))
    return out
