"""Several arms' missions on one ROS graph: one task server per arm, each in the arm's namespace.

`MultiArmMissionRunner` is the `MissionRunner` (private master, one launch file, the bag, node
deaths, summary.json) for a cell of several arms: ``missions`` maps each arm's namespace to its
tasks; each arm's tasks go one after the other to ``/<arm>/<action>``, the arms at the same time
(``concurrent=True``, one thread per arm) or one arm's whole mission after the other's
(``concurrent=False``: the baseline a concurrent run is compared with). The run folder gets

    summary.json          the settings, per arm its tasks (each with the progress it reported),
                          mission sim duration, trajectory and motion times, protective stops; the
                          mission's sim and wall durations; node events
    <arm>/summary.json    that arm's part (the same keys as a single-arm mission's summary)
    mission.bag           every arm's topics (joint states, safety mode, task status) and /tf
    <arm>/tree/           that arm's task server's tree picture (the launch file points it there)

An arm's mission may hold the entry ``(WAIT_FOR, {"arm": other, "tasks": n})``: the arm waits
(bounded by the task timeout, in wall time) until the other arm has ended its first n tasks, so
that two arms which would block each other in a shared workspace take turns there.

Applications fill in the per-arm hooks (`make_arm_observer`, `wait_until_arm_ready`,
`after_arm_task`) and the run hooks of MissionRunner (`finish`, `collect_outputs`), or give each
arm its application's `task_trees.ros.arm_roles.ArmRole` (``roles``: a cell of arms of different
applications), whose hooks the runner's defaults call. Every wait has
a wall-clock bound. The run fails when a task of any arm does not succeed, an arm enters a
protective stop, a node dies or a hook reports an error.
"""
from __future__ import annotations

import json
import pathlib
import threading
import time
from typing import Any, Dict, Mapping, Optional, Sequence

from arm_commander.ros.arm_observer import ArmObserver, wait_for
from task_trees.ros.arm_roles import ArmRole
from task_trees.ros.mission_runner import (
    ARM_BAG_TOPICS,
    MissionError,
    MissionRunner,
    Task,
    commander_robot_config,
    mission_arguments,
    node_deaths,
    report_node_events,
)
from task_trees.ros.task_goals import TaskClient, TaskGoal

__all__ = ["MultiArmMissionRunner", "arm_bag_topics", "WAIT_FOR", "ArmRole", "multi_arm_arguments",
           "multi_arm_outcome"]

#: The mission entry that waits for another arm's tasks (see the module docstring).
WAIT_FOR = "WaitFor"


def multi_arm_arguments(description: str, runs_dir: pathlib.Path, real_time_factor: float = 2.0):
    """mission_arguments plus the options of every multi-arm mission: --tick-rate-hz,
    --sequential (the baseline: one arm's whole mission after the other's), --no-arbiter."""
    parser = mission_arguments(description, runs_dir, real_time_factor=real_time_factor)
    parser.add_argument("--tick-rate-hz", type=float, default=50.0, help="tick rate of the arms' trees")
    parser.add_argument("--sequential", action="store_true", help="arm1's whole mission, then arm2's")
    parser.add_argument("--no-arbiter", action="store_true",
                        help="without the workspace arbiter (nothing keeps the arms apart but their scenes)")
    return parser


def multi_arm_outcome(summary: Mapping[str, Any]) -> str:
    """The tail of a multi-arm mission's last line: its sim duration and the arms' closest approach."""
    distance = (summary.get("arm_distance") or {}).get("min_distance_m")
    return ((f", mission sim {summary['mission_sim_duration']:.1f} s" if "mission_sim_duration" in summary else "")
            + (f", minimum distance between the arms {distance * 1000:.0f} mm" if distance is not None else ""))


def _role_bag_topics(arms: Sequence[str], roles: Mapping[str, ArmRole]) -> list:
    """Every arm's topics (its role's, else ARM_BAG_TOPICS) under its namespace, absolute ones once."""
    topics: list = []
    for arm in arms:
        for t in arm_bag_topics([arm], roles[arm].bag_topics if arm in roles else ARM_BAG_TOPICS):
            if t not in topics:
                topics.append(t)
    return topics


def arm_bag_topics(arms: Sequence[str], per_arm: Sequence[str] = ARM_BAG_TOPICS) -> list:
    """The bag topics of every arm: relative names under each arm's namespace, absolute once."""
    topics: list = [t for t in per_arm if t.startswith("/")]
    for arm in arms:
        topics += [f"/{arm}/{t}" for t in per_arm if not t.startswith("/")]
    return topics


_DEFAULT_ROLE = ArmRole()


class MultiArmMissionRunner(MissionRunner):
    """The missions of several arms in one graph (see the module docstring)."""

    name = "multi-arm"

    def __init__(self, run_dir: pathlib.Path, launch_file: pathlib.Path, missions: Mapping[str, Sequence[Task]], *,
                 concurrent: bool = True, roles: Optional[Mapping[str, ArmRole]] = None, **kwargs: Any) -> None:
        """``missions``: arm namespace -> its tasks [(name, parameters), ...]; ``roles``: arm ->
        its application's ArmRole (an arm without one gets the defaults); other keywords as
        MissionRunner's (``action``: the task action's name inside each arm's namespace)."""
        if not missions:
            raise ValueError("MultiArmMissionRunner: no arm in missions")
        super().__init__(run_dir, launch_file, [], **kwargs)
        self.arms = [str(a).strip("/") for a in missions]
        self.roles: Dict[str, ArmRole] = {str(a).strip("/"): r for a, r in (roles or {}).items()}
        unknown = sorted(set(self.roles) - set(self.arms))
        if unknown:
            raise ValueError(f"MultiArmMissionRunner: roles for {unknown}, which have no mission (arms: {self.arms})")
        if self.roles:
            self.bag_topics = _role_bag_topics(self.arms, self.roles)
        self.missions = {a: [(str(n), dict(p)) for n, p in missions[arm]]
                         for a, arm in zip(self.arms, missions, strict=True)}
        self.concurrent = bool(concurrent)
        self.summary["mission"] = {a: [{"name": n, "parameters": p} for n, p in m] for a, m in self.missions.items()}
        self.summary["concurrent"] = self.concurrent
        self.summary["arms"] = {a: {"tasks": [], "errors": []} for a in self.arms}
        for arm, tasks in self.missions.items():
            for name, parameters in tasks:
                if name == WAIT_FOR and (parameters.get("arm") not in self.arms or parameters.get("arm") == arm
                                         or not isinstance(parameters.get("tasks"), int)):
                    raise ValueError(f"{arm}: {WAIT_FOR} {parameters!r}: expected another arm of {self.arms} "
                                     f"and a number of its tasks")
        self._progress: Dict[str, tuple] = {}    # arm -> (text, key) of its running goal's progress
        self.observers: Dict[str, ArmObserver] = {}
        self.clients: Dict[str, TaskClient] = {}
        self._lock = threading.Lock()

    # -- hooks (each default: the arm's role's, or ArmRole's) -------------------------------
    def role(self, arm: str) -> ArmRole:
        """The arm's role (the defaults of ArmRole for an arm without one)."""
        return self.roles.get(arm) or _DEFAULT_ROLE

    def make_arm_observer(self, arm: str) -> ArmObserver:
        """What watches one arm (after rospy.init_node)."""
        return self.role(arm).make_observer(self, arm)

    def wait_until_arm_ready(self, arm: str) -> None:
        """After the arm's task server is up; raise MissionError if the arm does not get ready."""
        self.role(arm).wait_until_ready(self, arm)

    def before_arm_tasks(self, arm: str) -> None:
        """Right before the arm's first task, in the arm's thread."""
        self.role(arm).before_tasks(self, arm)

    def after_arm_task(self, arm: str, entry: dict, goal: TaskGoal) -> None:
        """After each task of an arm (``entry`` is in the arm's summary already; runs in the arm's
        thread: touch only ``self.summary['arms'][arm]``)."""
        self.role(arm).after_task(self, arm, entry, goal)

    def after_launch(self) -> None:
        for arm in self.arms:
            self.role(arm).after_launch(self, arm)

    def finish(self, tasks_ok: bool) -> None:
        for arm in self.arms:
            self.role(arm).finish(self, arm, tasks_ok)

    def collect_outputs(self) -> None:
        for arm in self.arms:
            self.role(arm).collect_outputs(self, arm)

    def arm_error(self, arm: str, message: str) -> None:
        """Record an error of one arm (thread-safe)."""
        with self._lock:
            self.summary["arms"][arm]["errors"].append(message)
            self.summary["errors"].append(f"{arm}: {message}")

    def report_parts(self) -> list:
        """One run report per arm, in its folder, from its namespace in the bag, with its role's plug-ins."""
        return [(self.run_dir / arm / "report.html", arm, self.role(arm).report_plugins,
                 {"mission": self.summary["mission"][arm], **self.summary["arms"][arm]}) for arm in self.arms]

    # -- the run --------------------------------------------------------------------------
    def run(self) -> dict:
        summary = super().run()
        for arm in self.arms:
            part = {"run_dir": summary["run_dir"], "arm": arm, "concurrent": self.concurrent,
                    "mission": summary["mission"][arm], **summary["arms"][arm]}
            (self.run_dir / arm).mkdir(parents=True, exist_ok=True)
            (self.run_dir / arm / "summary.json").write_text(json.dumps(part, indent=2) + "\n")
        return summary

    def _run_in(self, ros: Any) -> None:
        # long: the mission script, read top to bottom: start the graph, run every arm's tasks, record.
        summary = self.summary
        bag = self._start_graph(ros, [f"/{arm}/joint_states" for arm in self.arms],
                                f" with arms {', '.join(self.arms)}")
        import rospy
        for arm in self.arms:
            self.observers[arm] = self.make_arm_observer(arm)
        self.observer = self.observers[self.arms[0]]
        self.after_launch()
        for arm in self.arms:
            action = f"/{arm}/{self.action}"
            self.clients[arm] = TaskClient(action)
            ros.wait_for_topic(f"{action}/status", timeout=self.startup_timeout)
            if not self.clients[arm].wait_for_server(self.startup_timeout):
                raise MissionError(f"no task server at {action} within {self.startup_timeout:g} s")
            summary["arms"][arm]["robot_config"] = commander_robot_config(f"{arm}/{self.commander_node}")
        for arm in self.arms:
            self.wait_until_arm_ready(arm)
        sim0, wall0 = rospy.get_time(), time.monotonic()
        ok = self._run_arms(sim0)
        summary["mission_sim_duration"] = rospy.get_time() - sim0
        summary["mission_wall_duration"] = time.monotonic() - wall0
        summary["protective_stops"] = []
        for arm in self.arms:
            part = summary["arms"][arm]
            part["trajectory_time"] = sum(t["trajectory_time"] for t in part["tasks"])
            part["motion_time"] = sum(t["motion_time"] for t in part["tasks"])
            part["protective_stops"] = [{"stamp": s, "mode": m, "message": msg}
                                        for s, m, msg in self.observers[arm].protective_stops()]
            summary["protective_stops"] += [{"arm": arm, **s} for s in part["protective_stops"]]
        summary["trajectory_time"] = sum(summary["arms"][a]["trajectory_time"] for a in self.arms)
        summary["motion_time"] = sum(summary["arms"][a]["motion_time"] for a in self.arms)
        self.finish(ok)
        for observer in self.observers.values():
            observer.shutdown()
        ros.stop(bag)
        report_node_events(summary, ros.node_events(), self._log, f"{self.name} mission")
        for arm in self.arms:
            part = summary["arms"][arm]
            part["succeeded"] = bool(part.get("tasks_ok") and not part["protective_stops"] and not part["errors"])
        summary["succeeded"] = bool(ok and not summary["protective_stops"] and not summary["errors"])

    def _run_arms(self, sim0: float) -> bool:
        """Every arm's tasks, concurrently (one thread per arm) or one arm after the other; True
        if every task succeeded."""
        bound = self.task_timeout * max(len(m) for m in self.missions.values()) + 60.0
        if not self.concurrent:
            for arm in self.arms:
                self._run_arm(arm, sim0)
        else:
            threads = [threading.Thread(target=self._run_arm, args=(arm, sim0), name=f"mission_{arm}", daemon=True)
                       for arm in self.arms]
            for t in threads:
                t.start()
            deadline = time.monotonic() + bound
            for t, arm in zip(threads, self.arms, strict=True):
                t.join(max(0.0, deadline - time.monotonic()))
                if t.is_alive():
                    self.arm_error(arm, f"its mission did not end within {bound:g} wall s")
        return all(self.summary["arms"][a].get("tasks_ok") for a in self.arms)

    def show_arm_progress(self, arm: str, goal: TaskGoal, ended: bool = False) -> None:
        """The live progress line of every arm's running goal, one part per arm ("arm1: ... |
        arm2: ..."); an arm whose goal `ended` leaves it (its result is logged)."""
        with self._lock:
            if ended:
                self._progress.pop(arm, None)
            else:
                self._progress[arm] = goal.progress_line(label=f"{arm}:")
            parts = [self._progress[a] for a in self.arms if a in self._progress]
        if not parts:
            self.progress_line.clear()   # the ended goal's result is logged next
            self.progress_line.end()
            return
        self.progress_line.show(" | ".join(p[0] for p in parts), " | ".join(p[1] for p in parts))
        self.progress_line.flush_pending()

    def _wait_for(self, arm: str, parameters: Mapping[str, Any]) -> bool:
        """Wait until the other arm has ended its first n tasks (or has stopped its mission);
        False, with an error, if it does not within the task timeout or it failed."""
        other, count = str(parameters["arm"]), int(parameters["tasks"])
        part = self.summary["arms"][other]
        self.log(f"{arm}: waiting for {other} to end {count} task(s) ...")
        if not wait_for(lambda: len(part["tasks"]) >= count or "mission_sim_duration" in part, self.task_timeout, 0.1):
            self.arm_error(arm, f"{other} did not end {count} task(s) within {self.task_timeout:g} wall s")
            return False
        if len(part["tasks"]) < count:
            self.arm_error(arm, f"{other} stopped its mission before ending {count} task(s)")
            return False
        return True

    def _run_arm(self, arm: str, sim0: float) -> None:
        import rospy
        part, observer, client = self.summary["arms"][arm], self.observers[arm], self.clients[arm]
        part["tasks_ok"] = False
        start = rospy.get_time()
        try:
            self.before_arm_tasks(arm)
            for name, parameters in self.missions[arm]:
                if name == WAIT_FOR:
                    if not self._wait_for(arm, parameters):
                        return
                    continue
                before = observer.snapshot()
                self.log(f"{arm}: {name} {json.dumps(parameters)} ...")
                goal = client.run(name, parameters, timeout=self.task_timeout,
                                  on_poll=lambda g, arm=arm: self.show_arm_progress(arm, g))
                self.show_arm_progress(arm, goal, ended=True)
                done = goal.done.is_set()
                if done and not wait_for(observer.at_rest, 30.0):
                    self.arm_error(arm, f"{name}: the arm was still moving 30 s after the result")
                motion = ArmObserver.difference(before, observer.snapshot())
                entry = {"name": name, "parameters": parameters, "state": goal.state or "NO RESULT",
                         "result": goal.text, "completed": done, **goal.durations(), **motion,
                         "progress": list(goal.progress)}
                part["tasks"].append(entry)
                sim = entry["sim_duration"]
                self.log(f"{arm}: {name}: {entry['state']}: {entry['result'][:300]}"
                         + (f" (sim {sim:.1f} s, {motion['trajectories']} trajectories "
                            f"{motion['trajectory_time']:.1f} s)" if sim is not None else ""))
                if entry["state"] != "SUCCEEDED":
                    return
                self.after_arm_task(arm, entry, goal)
            part["tasks_ok"] = True
        except Exception as exc:  # noqa: BLE001 - one arm's failure is recorded, the other arm goes on
            self.arm_error(arm, f"{type(exc).__name__}: {exc}")
        finally:
            end = rospy.get_time()
            part["mission_sim_start"] = start - sim0
            part["mission_sim_duration"] = end - start
            part["node_deaths"] = node_deaths(self.ros.node_events()) if self.ros is not None else []
