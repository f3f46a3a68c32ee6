"""A mission over ROS, run by a program: what `make demo` and the applications' runners share.

`MissionRunner.run()` starts a private ROS master (arm_commander.ros.session.RosSession, loopback
by default), an application's launch file (headless, sim time), a rosbag recorder (our rospy
recorder: `rosbag record` is a C++ node listening on 0.0.0.0), then sends the mission's tasks as
Task action goals one after the other and writes the run folder:

    summary.json    the settings, each task's state, result text, sim and wall durations, motion
                    and trajectory times, node deaths, the progress it reported ([sim s since the
                    goal, text] per change, e.g. [41.2, "item 3/12"]); the mission's durations, protective stops,
                    every node event of roslaunch, errors, and what the application adds
    mission.bag     the bag topics (the arm's, plus the application's)
    tree/           the task server's tree picture (the launch file points snapshot_dir there)
    logs/           every process's output

An application subclasses it and fills in the hooks (`make_observer`, `after_launch`,
`wait_until_ready`, `progress`, `after_task`, `finish`, `collect_outputs`); the runner does the
rest. Every wait has a wall-clock bound; the session stops every process on exit (also on
Ctrl-C or an error). While a task runs, its feedback is a live progress line
(task_trees.views.progress_line: rewritten in place on a terminal, plain lines otherwise). The
run fails on a task that does not succeed, a protective stop, a node that died, or an error a
hook reports.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time
from typing import Any, Callable, List, Mapping, Optional, Sequence, TextIO, Tuple

from arm_commander.ros.arm_observer import ArmObserver, wait_for
from task_trees.ros.task_goals import TaskClient, TaskGoal
from task_trees.views.progress_line import ProgressLine

__all__ = ["ARM_BAG_TOPICS", "MissionRunner", "MissionError", "node_deaths", "report_node_events",
           "mission_arguments", "run_dir_of", "print_errors"]

# What every mission records of the arm (relative names resolve in the root namespace).
# The commander's and the driver's action goals and results are what the run report's command
# timeline is drawn from (task_trees.report); both trajectory controllers' names are listed, as the
# robot configs use one or the other (a topic nobody publishes costs nothing).
ARM_BAG_TOPICS = ("joint_states", "/tf", "/tf_static", "task_status", "ur_hardware_interface/safety_mode",
                  "ur_hardware_interface/robot_mode", "speed_scaling_factor", "commander/status",
                  "commander/move/goal", "commander/move/result", "commander/servo/goal", "commander/servo/result",
                  "commander/track/goal", "commander/track/result",
                  "scaled_pos_joint_traj_controller/follow_joint_trajectory/goal",
                  "scaled_pos_joint_traj_controller/follow_joint_trajectory/result",
                  "position_joint_trajectory_controller/follow_joint_trajectory/goal",
                  "position_joint_trajectory_controller/follow_joint_trajectory/result")

Task = Tuple[str, Mapping[str, Any]]


class MissionError(RuntimeError):
    """The graph did not come up, or the application's readiness check failed."""


def commander_robot_config(node: str) -> str:
    """The robot config file of the commander node ``node`` (its param ``~robot_config``; "" when
    unset): the run report's joint limits and end-effector path come from it."""
    import rospy
    return str(rospy.get_param("/" + node.strip("/") + "/robot_config", ""))


def node_deaths(events: List[dict]) -> List[dict]:
    """The deaths (and clean exits: a node should not end while the mission runs) among roslaunch's
    node events."""
    return [e for e in events if e["event"] in ("died", "exited")]


def report_node_events(summary: dict, events: List[dict], log: Callable[[str], None], prefix: str) -> None:
    """Every node death of the run into the summary (node_events) and its errors: a node that
    died makes the mission fail, also when roslaunch respawned it and the tasks still succeeded."""
    if "node_events" in summary:
        return
    summary["node_events"] = events
    for event in node_deaths(events):
        code = f"exit code {event['exit_code']}" if event["exit_code"] is not None else "exited cleanly"
        message = f"node process {event['process']} ended while the mission ran ({code}, pid {event['pid']})"
        restarts = sum(1 for e in events if e["event"] == "restarted" and e["process"] == event["process"])
        summary["errors"].append(message + (f"; restarted by roslaunch ({restarts}x)" if restarts else ""))
        log(f"{prefix}: {message}")
        summary["succeeded"] = False


class MissionRunner:
    """One mission: the launch file, the tasks, the run folder (see the module docstring).

    Subclasses set ``name`` (log prefix "<name> mission:" and the node name) and
    ``bag_topics``, and override the hooks; ``self.summary``, ``self.ros``, ``self.observer``
    and ``self.client`` are theirs to use from the hooks."""

    name = "arm"
    bag_topics: Sequence[str] = ARM_BAG_TOPICS
    #: The run report's plug-ins (``module:attr``, task_trees.report.plugins), recorded in the summary.
    report_plugins: Sequence[str] = ()
    #: the commander node's name (in each arm's namespace): its ``~robot_config`` goes into the summary
    commander_node = "commander"

    def __init__(self, run_dir: pathlib.Path, launch_file: pathlib.Path, mission: Sequence[Task], *,
                 launch_args: Optional[Mapping[str, str]] = None, settings: Optional[Mapping[str, Any]] = None,
                 task_timeout: float = 900.0, startup_timeout: float = 180.0, action: str = "task",
                 launch_note: str = "", log: Callable[[str], None] = print,
                 progress_stream: Optional[TextIO] = None) -> None:
        """``launch_args``: roslaunch arguments (``output_dir`` defaults to the run folder);
        ``settings``: recorded at the top of the summary; ``launch_note``: said when starting;
        ``progress_stream``: where the live progress line goes (default: stdout)."""
        self.run_dir = pathlib.Path(run_dir)
        self.launch_file = pathlib.Path(launch_file)
        self.mission = [(str(n), dict(p)) for n, p in mission]
        self.launch_args = {"use_sim_time": "true", "output_dir": str(self.run_dir), **(launch_args or {})}
        self.task_timeout = task_timeout
        self.startup_timeout = startup_timeout
        self.action = action
        self.launch_note = launch_note
        self._log = log
        self.summary: dict = {"run_dir": str(self.run_dir), **(settings or {}),
                              "mission": [{"name": n, "parameters": p} for n, p in self.mission],
                              "tasks": [], "succeeded": False, "errors": [],
                              "report_plugins": list(self.report_plugins)}
        self.ros: Any = None
        self.observer: Any = None
        self.client: Any = None
        self.progress_line = ProgressLine(progress_stream if progress_stream is not None else sys.stdout)

    # -- hooks ----------------------------------------------------------------------------
    def log(self, text: str) -> None:
        self.progress_line.clear()   # a live progress line on a terminal gives way; the next poll redraws it
        self._log(f"{self.name} mission: {text}")

    def make_observer(self) -> ArmObserver:
        """What watches the arm (after rospy.init_node)."""
        return ArmObserver()

    def after_launch(self) -> None:
        """As soon as the graph publishes joint states (the observer exists; the task server may
        not be up yet): e.g. hold a process still until the mission starts it."""

    def wait_until_ready(self) -> None:
        """After the task server is up: wait for what the application needs before its first task
        (default: the arm at rest); raise MissionError if it does not come."""
        if not self.observer.wait_at_rest(None, self.startup_timeout):
            raise MissionError(f"the arm did not come to rest within {self.startup_timeout:g} s")

    def progress(self) -> str:
        """The application's part of the progress line while a task runs ("" = none), after the
        task's own (its state, progress and running behaviour)."""
        return ""

    def after_task(self, entry: dict, goal: TaskGoal) -> None:
        """After each task (``entry`` is in the summary already): add to the summary."""

    def finish(self, tasks_ok: bool) -> None:
        """After the tasks, still in the graph: the application's sections of the summary and its
        errors (an error makes the mission fail)."""

    def collect_outputs(self) -> None:
        """After the graph has stopped: list the application's files in the summary."""

    # -- the run --------------------------------------------------------------------------
    def run(self) -> dict:
        """Run the mission; the summary (also written to run_dir/summary.json)."""
        from arm_commander.ros.session import RosSession, RosSessionError
        self.run_dir.mkdir(parents=True, exist_ok=True)
        summary = self.summary
        wall0 = time.monotonic()
        try:
            with RosSession(log_dir=self.run_dir / "logs") as ros:
                self.ros = ros
                self._run_in(ros)
        except (MissionError, RosSessionError, OSError, RuntimeError) as exc:
            summary["errors"].append(f"{type(exc).__name__}: {exc}")
            self.log(f"ERROR: {exc}")
            if self.ros is not None:
                report_node_events(summary, self.ros.node_events(), self._log, f"{self.name} mission")
        except KeyboardInterrupt:
            summary["errors"].append("interrupted")
            self.log("interrupted; all processes stopped")
        summary["total_wall_duration"] = time.monotonic() - wall0
        self.collect_outputs()
        summary["bag"] = "mission.bag" if (self.run_dir / "mission.bag").exists() else None
        tree = self.run_dir / "tree"
        summary["tree_picture"] = sorted(p.relative_to(self.run_dir).as_posix() for p in tree.glob("*")) \
            if tree.exists() else []
        (self.run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if summary["bag"]:
            self._build_report()
        return summary

    def report_parts(self) -> List[Tuple[pathlib.Path, str, Sequence[str], dict]]:
        """The run reports to build: (HTML file, whose folder also holds the run's files it shows;
        the arm's namespace in the bag; plug-ins; the summary it reports on); default: one report
        of the whole run."""
        return [(self.run_dir / "report.html", "", self.report_plugins, self.summary)]

    def _build_report(self) -> None:
        """The run reports (task_trees.report) from the closed bag; a failure is logged and
        recorded in the summary's ``report`` list, never the mission's."""
        from task_trees.report.ros.cli import make_report
        done = []
        for html, namespace, plugins, summary in self.report_parts():
            rel = html.relative_to(self.run_dir).as_posix()
            try:
                result = make_report(self.run_dir / "mission.bag", html, plugins, namespace=namespace,
                                     summary=summary, files_dir=html.parent, log=self.log)
                done.append({"html": rel, "targets_met": result.met, "errors": result.errors})
            except Exception as exc:  # the report is a view of the run: it never fails the mission
                done.append({"html": rel, "error": f"{type(exc).__name__}: {exc}"})
                self.log(f"run report {rel} not written: {type(exc).__name__}: {exc}")
        self.summary["report"] = done
        (self.run_dir / "summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")

    def _start_graph(self, ros: Any, joint_state_topics: Sequence[str], what: str = "") -> Any:
        """Launch the graph, wait for its joint states, start the bag and this node (the mission
        runners' common start); returns the bag recorder's process."""
        note = f" ({self.launch_note})" if self.launch_note else ""
        self.log(f"ROS master {ros.master_uri}; starting {self.launch_file.parent.name}/{self.launch_file.name}"
                 f"{note}{what}; logs in {self.run_dir / 'logs'}")
        ros.launch(self.launch_file, **self.launch_args)
        for topic in joint_state_topics:
            ros.wait_for_topic(topic, timeout=self.startup_timeout)
        bag = ros.run([sys.executable, "-m", "arm_commander.ros.bag_recorder", "-O", str(self.run_dir / "mission.bag")]
                      + ["/" + t.lstrip("/") for t in self.bag_topics], "rosbag")
        import rospy
        rospy.init_node(f"{self.name.replace('-', '_')}_mission", disable_signals=True)
        return bag

    def _run_in(self, ros: Any) -> None:
        # long: the mission script, read top to bottom: start the graph, run the tasks, record each.
        summary = self.summary
        bag = self._start_graph(ros, ["/joint_states"])
        import rospy
        self.observer = observer = self.make_observer()
        self.after_launch()
        self.client = client = TaskClient(self.action)
        ros.wait_for_topic(f"/{self.action}/status", timeout=self.startup_timeout)
        if not client.wait_for_server(self.startup_timeout):
            raise MissionError(f"no task server at /{self.action} within {self.startup_timeout:g} s")
        summary["robot_config"] = commander_robot_config(self.commander_node)
        self.wait_until_ready()
        sim0, wall_tasks0 = rospy.get_time(), time.monotonic()
        ok = True
        deaths_before = node_deaths(ros.node_events())
        for name, parameters in self.mission:
            before = observer.snapshot()
            self.log(f"{name} {json.dumps(parameters)} ...")
            goal = client.run(name, parameters, timeout=self.task_timeout, on_poll=self.show_progress)
            self.show_progress(goal)
            self.progress_line.end()
            done = goal.done.is_set()
            if done and not wait_for(observer.at_rest, 30.0):
                summary["errors"].append(f"{name}: the arm was still moving 30 s after the result")
            motion = ArmObserver.difference(before, observer.snapshot())
            deaths = node_deaths(ros.node_events())
            entry = {"name": name, "parameters": parameters, "state": goal.state or "NO RESULT",
                     "result": goal.text, "completed": done, **goal.durations(), **motion,
                     "node_deaths": deaths[len(deaths_before):], "progress": list(goal.progress)}
            deaths_before = deaths
            summary["tasks"].append(entry)
            sim = entry["sim_duration"]
            self.log(f"{name}: {entry['state']}: {entry['result'][:300]}"
                     + (f" (sim {sim:.1f} s, wall {entry['wall_duration']:.1f} s, {motion['trajectories']} "
                        f"trajectories {motion['trajectory_time']:.1f} s)" if sim is not None else ""))
            if entry["state"] != "SUCCEEDED":
                ok = False
                break
            self.after_task(entry, goal)
        summary["mission_sim_duration"] = rospy.get_time() - sim0
        summary["mission_wall_duration"] = time.monotonic() - wall_tasks0
        traj = sum(t["trajectory_time"] for t in summary["tasks"])
        summary["trajectory_time"] = traj
        summary["motion_time"] = sum(t["motion_time"] for t in summary["tasks"])
        summary["overhead_ratio"] = summary["mission_sim_duration"] / traj if traj > 0 else None
        summary["protective_stops"] = [{"stamp": s, "mode": m, "message": msg}
                                       for s, m, msg in observer.protective_stops()]
        self.finish(ok)
        observer.shutdown()
        ros.stop(bag)
        report_node_events(summary, ros.node_events(), self._log, f"{self.name} mission")
        summary["succeeded"] = bool(ok and not summary["protective_stops"] and not summary["errors"])

    def show_progress(self, goal: TaskGoal) -> None:
        """The live progress line of a running goal (with the application's `progress()`)."""
        try:
            extra = self.progress()
        except Exception as exc:  # noqa: BLE001 - a progress hook must not end the mission
            extra = f"(progress: {type(exc).__name__}: {exc})"
        text, key = goal.progress_line(extra=extra)
        self.progress_line.show(text, key)
        self.progress_line.flush_pending()


# -- the command line ---------------------------------------------------------------------
def mission_arguments(description: str, runs_dir: pathlib.Path, real_time_factor: float = 4.0,
                      task_timeout: float = 900.0) -> argparse.ArgumentParser:
    """The options every mission runner takes: --real-time-factor, --runs-dir, --run-dir, --gui,
    --task-timeout (add the application's own to the parser returned)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--real-time-factor", type=float, default=real_time_factor)
    parser.add_argument("--runs-dir", default=str(runs_dir))
    parser.add_argument("--run-dir", default="", help="exact output directory (default: RUNS_DIR/<timestamp>)")
    parser.add_argument("--gui", action="store_true")
    parser.add_argument("--task-timeout", type=float, default=task_timeout, help="wall s per task")
    return parser


def run_dir_of(args: argparse.Namespace) -> pathlib.Path:
    """--run-dir, else RUNS_DIR/<timestamp>."""
    return pathlib.Path(args.run_dir) if args.run_dir else pathlib.Path(args.runs_dir) / time.strftime("%Y%m%d-%H%M%S")


def print_errors(summary: dict, prefix: str) -> None:
    """The summary's errors on stderr, then where the summary is."""
    for error in summary["errors"]:
        print(f"{prefix}: error: {error}", file=sys.stderr)
    print(f"{prefix}: summary in {pathlib.Path(summary['run_dir']) / 'summary.json'}", flush=True)
