"""Reads a run's bag into :class:`~task_trees.report.data.RunData` (rosbag's Python API: no master).

What is read, per topic (relative names in the run's namespace, ``--namespace`` for one arm of a
multi-arm bag):

* ``joint_states``: positions and velocities (the first message's joint order);
* ``task_status``: the task and behaviour timeline; typed ``task_trees_pkg/TaskStatus`` or the older
  JSON in ``std_msgs/String`` (dispatch on the bag connection's type: both give the same records);
* the commander's ``move``/``servo``/``track`` action goals and results and the driver's
  ``follow_joint_trajectory`` goals and results: the commands with their outcomes;
  ``commander/status``: the commander's state between commands;
* every other topic but /tf, /tf_static and speed_scaling_factor: plain records (dicts of the
  message's fields, times as float seconds; a ``std_msgs/String`` holding a JSON object is that
  object) in ``RunData.messages``, for the plug-ins.
"""
from __future__ import annotations

import json
import math
import pathlib
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from task_trees.report import data as rd
from task_trees.report.data import ReportDataError, RunData, Series

__all__ = ["find_bag", "read_run", "to_plain", "SKIPPED_TOPICS", "COMMAND_ACTIONS", "TRAJECTORY_ACTIONS"]

#: Topics too big for plain records and not drawn.
SKIPPED_TOPICS = ("/tf", "/tf_static", "speed_scaling_factor")
#: The commander's actions (lane name -> action namespace relative to the run's namespace).
COMMAND_ACTIONS = {"move": "commander/move", "servo": "commander/servo", "track": "commander/track"}
#: the timeline lane of the Move goals with plan_only (planned while another move executes; no motion)
PLAN_AHEAD_LANE = "plan ahead"
#: The driver's trajectory actions (either name, as the robot configs use one or the other).
TRAJECTORY_ACTIONS = ("scaled_pos_joint_traj_controller/follow_joint_trajectory",
                      "position_joint_trajectory_controller/follow_joint_trajectory")
GOAL_STATUS = {0: "PENDING", 1: "ACTIVE", 2: "PREEMPTED", 3: "SUCCEEDED", 4: "ABORTED", 5: "REJECTED",
               6: "PREEMPTING", 7: "RECALLING", 8: "RECALLED", 9: "LOST"}
MOVE_KINDS = {1: "named pose", 2: "joint pose", 3: "pose", 4: "position", 5: "orientation", 6: "displacement",
              7: "multi-pose", 8: "multi-position"}


def find_bag(path: pathlib.Path) -> Tuple[pathlib.Path, pathlib.Path]:
    """(the bag, the run folder) of a bag file or a run folder; ReportDataError naming the path."""
    path = pathlib.Path(path)
    if path.is_file():
        return path, path.parent
    if not path.is_dir():
        raise ReportDataError(f"{path}: no such bag file or run folder")
    if (path / "mission.bag").is_file():
        return path / "mission.bag", path
    bags = sorted(path.glob("*.bag"))
    if len(bags) == 1:
        return bags[0], path
    if not bags:
        raise ReportDataError(f"{path}: no bag in this folder (expected mission.bag)")
    raise ReportDataError(f"{path}: several bags {[b.name for b in bags]} and no mission.bag: give the bag")


def _secs(value: Any) -> float:
    return float(value.to_sec())


def to_plain(msg: Any, depth: int = 0) -> Any:
    """A message as plain Python: dicts of fields, lists, numbers, strings; times as float seconds."""
    if depth > 20:
        return None
    if hasattr(msg, "to_sec") and hasattr(msg, "secs"):
        return _secs(msg)
    slots = getattr(msg, "__slots__", None)
    if slots is not None and hasattr(msg, "_slot_types"):
        return {s: to_plain(getattr(msg, s), depth + 1) for s in slots}
    if isinstance(msg, (list, tuple)):
        return [to_plain(v, depth + 1) for v in msg]
    if isinstance(msg, bytes):
        return len(msg)   # uint8[] payloads (images) are not for the report
    return msg


def _record(msg_type: str, msg: Any) -> Any:
    """The plain record of a message; a String holding a JSON object is that object."""
    if msg_type == "std_msgs/String":
        text = msg.data
        if text.lstrip().startswith("{"):
            try:
                parsed = json.loads(text)
                if isinstance(parsed, dict):
                    return parsed
            except ValueError:
                pass
        return {"data": text}
    return to_plain(msg)


def _stamp_or(header: Any, received: float) -> float:
    t = _secs(header.stamp) if header is not None else 0.0
    return t if t > 0 else received


class _Reader:
    """One pass over the bag (see the module docstring)."""

    def __init__(self, data: RunData) -> None:
        self.data = data
        t = data.topic
        self.joint_topic = t("joint_states")
        self.skipped = {t(s) for s in SKIPPED_TOPICS}
        self.names: Tuple[str, ...] = ()
        self.t: List[float] = []
        self.q: List[Any] = []
        self.v: List[Any] = []
        self.goals: Dict[str, List[Tuple[float, str, str]]] = {}
        self.results: Dict[str, List[Tuple[float, str, str, str]]] = {}
        self.plan_only_goals: set = set()   # Move goals with plan_only: their own lane (no motion)
        self.action_of: Dict[str, Tuple[str, str]] = {}
        self.tf_topics = {"/tf": 0, "/tf_static": 0}
        self.tf_frames: set = set()
        for lane, ns in COMMAND_ACTIONS.items():
            self.action_of[t(ns + "/goal")] = (lane, "goal")
            self.action_of[t(ns + "/result")] = (lane, "result")
        for ns in TRAJECTORY_ACTIONS:
            self.action_of[t(ns + "/goal")] = ("driver trajectory", "goal")
            self.action_of[t(ns + "/result")] = ("driver trajectory", "result")

    def joint_state(self, msg: Any, received: float) -> None:
        if not self.names:
            self.names = tuple(msg.name)
        if tuple(msg.name) != self.names:
            index = {n: i for i, n in enumerate(msg.name)}
            if not all(n in index for n in self.names):
                return   # another publisher's joints (e.g. a gripper on its own message)
            order = [index[n] for n in self.names]
        else:
            order = list(range(len(self.names)))
        n = len(self.names)
        self.t.append(_stamp_or(msg.header, received))
        self.q.append([msg.position[i] for i in order] if len(msg.position) >= n else [math.nan] * n)
        self.v.append([msg.velocity[i] for i in order] if len(msg.velocity) >= n else [math.nan] * n)

    def frames(self, topic: str, msg: Any) -> None:
        """The frames on /tf (its first messages: every link is in each) and /tf_static."""
        self.tf_topics[topic] += 1
        if topic == "/tf_static" or self.tf_topics[topic] <= 100:
            self.tf_frames.update(t.child_frame_id for t in msg.transforms)

    def action(self, lane: str, part: str, msg: Any, received: float) -> None:
        if part == "goal" and lane == "move" and getattr(msg.goal, "plan_only", False):
            self.plan_only_goals.add(msg.goal_id.id)
        goal_id = msg.goal_id.id if part == "goal" else msg.status.goal_id.id
        if lane == "move" and goal_id in self.plan_only_goals:
            lane = PLAN_AHEAD_LANE
        if part == "goal":
            self.goals.setdefault(lane, []).append((_stamp_or(msg.header, received), msg.goal_id.id,
                                                    _goal_label(lane, msg.goal)))
            return
        status = GOAL_STATUS.get(msg.status.status, str(msg.status.status))
        result = msg.result
        outcome = getattr(result, "state", "") or status
        if lane == "driver trajectory":
            outcome = status if result.error_code == 0 else f"ABORTED ({result.error_code})"
        detail = getattr(result, "message", "") or getattr(result, "error_string", "") or msg.status.text
        self.results.setdefault(lane, []).append((_stamp_or(msg.header, received), msg.status.goal_id.id,
                                                  outcome, detail))


def _goal_label(lane: str, goal: Any) -> str:
    if lane == "driver trajectory":
        pts = goal.trajectory.points
        return f"{len(pts)} points, {_secs(pts[-1].time_from_start):.2f} s" if pts else "empty trajectory"
    description = getattr(goal, "description", "")
    if description:
        return description
    if lane in ("move", PLAN_AHEAD_LANE):
        return MOVE_KINDS.get(goal.kind, f"kind {goal.kind}")
    return lane


def _read_messages(bag: Any, reader: _Reader) -> None:
    data = reader.data
    for topic, msg, stamp in bag.read_messages():
        received = _secs(stamp)
        if topic == reader.joint_topic:
            reader.joint_state(msg, received)
        elif topic in reader.action_of:
            reader.action(*reader.action_of[topic], msg, received)
        elif topic in reader.tf_topics:
            reader.frames(topic, msg)
        elif topic not in reader.skipped:
            data.messages.setdefault(topic, []).append((received, _record(data.topic_types.get(topic, ""), msg)))


def _timeline(reader: _Reader, end: float) -> None:
    data = reader.data
    status = data.records("task_status")
    data.tasks = rd.task_intervals(status, end)
    data.behaviours = rd.behaviour_intervals(status, end)
    for lane in list(COMMAND_ACTIONS) + [PLAN_AHEAD_LANE, "driver trajectory"]:
        if lane in reader.goals:
            data.commands += rd.command_intervals(lane, reader.goals[lane], reader.results.get(lane, []), end)
    own = [c for c in data.commands if c.lane in COMMAND_ACTIONS]
    states = [(t, str(r.get("data", ""))) for t, r in data.records("commander/status")]
    span = data.time_range()
    if span and (own or states):
        data.commander = rd.commander_intervals(states, own, span[0], span[1])


def read_run(path: pathlib.Path, *, namespace: str = "", robot_config: str = "",
             summary: Optional[dict] = None) -> RunData:
    """The run of a bag or run folder (see the module docstring); ReportDataError naming the path
    or topic when there is no bag or no joint states. ``summary``: the run's summary.json (read
    from the run folder when None)."""
    import rosbag
    bag_path, run_dir = find_bag(pathlib.Path(path))
    if summary is None:
        summary_file = run_dir / "summary.json"
        summary = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    data = RunData(str(bag_path), run_dir, summary, namespace=namespace.strip("/"))
    try:
        bag = rosbag.Bag(str(bag_path))
    except (rosbag.ROSBagException, OSError) as exc:
        raise ReportDataError(f"{bag_path}: not a readable bag ({type(exc).__name__}: {exc})") from exc
    with bag:
        data.topic_types = {t: info.msg_type for t, info in bag.get_type_and_topic_info().topics.items()}
        reader = _Reader(data)
        if reader.joint_topic not in data.topic_types:
            raise ReportDataError(f"{bag_path}: no {reader.joint_topic} in the bag (topics: "
                                  f"{sorted(data.topic_types)}); for one arm of a multi-arm bag give --namespace")
        _read_messages(bag, reader)
    if not reader.t:
        raise ReportDataError(f"{bag_path}: {reader.joint_topic} has no message of the arm's joints")
    order = np.argsort(np.asarray(reader.t), kind="stable")
    t = np.asarray(reader.t)[order]
    data.positions = Series(t, np.asarray(reader.q, dtype=float)[order], reader.names)
    data.velocities = Series(t, np.asarray(reader.v, dtype=float)[order], reader.names)
    _timeline(reader, float(t[-1]))
    _robot(data, robot_config, reader.tf_frames)
    return data


def _robot(data: RunData, given: str, frames: set) -> None:
    """Limits and the end-effector path from the robot config (a failure is a note: the joint
    plots are still drawn, without limits)."""
    from task_trees.report.ros.robot_data import find_robot_config, limits_and_path
    assert data.positions is not None
    try:
        path, how = find_robot_config(data.positions.names, given, data.summary, data.run_dir, frames)
        data.limits, data.ee_path, data.ee_link, data.ee_frame = limits_and_path(data.positions, path)
        data.robot_config = path
        data.notes.append(f"joint limits and end-effector path (FK): {how}")
    except Exception as exc:  # the report without limits and path beats no report
        data.notes.append(f"no joint limits or end-effector path: {type(exc).__name__}: {exc}")
