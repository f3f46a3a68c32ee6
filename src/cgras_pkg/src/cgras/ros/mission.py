"""The CGRAS mission over ROS: what `make demo` runs.

Starts a private ROS master (arm_commander.ros.session.RosSession), launch/cgras.launch
(headless, sim time, faster than real time) and a rosbag recorder, then drives the task server
through the Task action: CalibrateTask, CaptureAllTask, MoveNamedPoseTask stow. It writes
runs/<timestamp>/:

    images/<task id>/tile_<x>_<y>.png + .json   the captures and their metadata (DoCapture)
    tree/                                       the tree picture (dot, png, ascii, table) of the server
    mission.bag                                 /joint_states /tf /tf_static /sim/range_finder /task_status
                                                /ur_hardware_interface/safety_mode /tank_calibration
    summary.json                                each task's outcome, sim and wall durations, motion and
                                                trajectory times, the calibration error against the
                                                true tank pose, protective stops
    logs/                                       every process's output

    scripts/with-env.sh python -m cgras.ros.mission [--real-time-factor 4] [--runs-dir runs] [--gui]

Exit code 0 only if every task SUCCEEDED, calibration is within tolerance and the arm never
entered a protective stop. Every wait has a wall-clock timeout; the session stops every process
on exit (also on Ctrl-C or an error).

The helpers (`TaskClient`, `MissionObserver`) are shared by the rostests and bench/cgras_mission.py.
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import threading
import time
from typing import Any, Callable, Optional

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[5]  # cgras/ros/mission.py -> the repository
CGRAS_LAUNCH = ROOT / "launch" / "cgras.launch"
CELL_CONFIG = ROOT / "config" / "cgras_cell.yaml"

MISSION = (("CalibrateTask", {}), ("CaptureAllTask", {}), ("MoveNamedPoseTask", {"named_pose": "stow"}))
BAG_TOPICS = ("joint_states", "/tf", "/tf_static", "sim/range_finder", "task_status",
              "ur_hardware_interface/safety_mode", "ur_hardware_interface/robot_mode", "speed_scaling_factor",
              "tank_calibration")
MOVING_VELOCITY = 1e-3      # rad/s: a joint state with any joint faster counts as motion
POSITION_TOLERANCE_M = 0.005
ROTATION_TOLERANCE_DEG = 0.5


def wait_for(predicate: Callable[[], bool], timeout: float, interval: float = 0.02) -> bool:
    """Poll `predicate` until it is true or `timeout` wall seconds passed; its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


def calibration_error(estimate: np.ndarray, cell_config: pathlib.Path = CELL_CONFIG) -> dict:
    """Position [m] and rotation [deg] error of an estimated T_world_tank against the true pose
    (nominal * true_offset of the cell config)."""
    from arm_commander.geometry import transforms as tf
    from cgras.calibration import pose_error
    from cgras.cell_model import load_cell
    truth = load_cell(str(cell_config)).tank_true_pose()
    dp, dr = pose_error(np.asarray(estimate, dtype=float), truth)
    return {"true_tank_pose_xyzrpy": [float(v) for v in tf.matrix_to_xyzrpy(truth)],
            "estimated_tank_pose_xyzrpy": [float(v) for v in tf.matrix_to_xyzrpy(np.asarray(estimate))],
            "position_error_m": dp, "rotation_error_deg": math.degrees(dr),
            "within_tolerance": dp <= POSITION_TOLERANCE_M and math.degrees(dr) <= ROTATION_TOLERANCE_DEG,
            "tolerance": {"position_m": POSITION_TOLERANCE_M, "rotation_deg": ROTATION_TOLERANCE_DEG}}


class TaskGoal:
    """One Task goal followed through its own goal handle (transitions, feedback, result)."""

    def __init__(self, client: Any, name: str, parameters: Any) -> None:
        import actionlib
        import rospy
        from task_trees_pkg.msg import TaskGoal as TaskGoalMsg
        self._actionlib = actionlib
        self.name = name
        self.parameters_json = parameters if isinstance(parameters, str) else json.dumps(parameters)
        self.feedback: list = []
        self.done = threading.Event()
        self.sim_start, self.wall_start = rospy.get_time(), time.monotonic()
        self.sim_end = self.wall_end = None
        self.lost = ""   # why the goal can get no result any more (its server went away)
        self.handle = client.send_goal(TaskGoalMsg(name=name, parameters_json=self.parameters_json),
                                       transition_cb=self._on_transition, feedback_cb=self._on_feedback)

    def _on_transition(self, handle: Any) -> None:
        import rospy
        if handle.get_comm_state() == self._actionlib.CommState.DONE and not self.done.is_set():
            self.sim_end, self.wall_end = rospy.get_time(), time.monotonic()
            self.done.set()

    def _on_feedback(self, _handle: Any, feedback: Any) -> None:
        self.feedback.append(feedback)

    def wait(self, timeout: float, server_problem: Optional[Callable[[], str]] = None,
             lost_after: float = 3.0) -> bool:
        """Wait at most `timeout` wall s for the result; with `server_problem` (why the action
        server is gone, "" while it is there), stop waiting once the server has been gone for
        `lost_after` s (its node died: the result can never come) and say so in `lost`."""
        deadline = time.monotonic() + timeout
        gone_since: Optional[float] = None
        while not self.done.wait(min(0.1, max(0.0, deadline - time.monotonic()))):
            now = time.monotonic()
            if now >= deadline:
                return False
            problem = server_problem() if server_problem is not None else ""
            gone_since = (gone_since or now) if problem else None
            if gone_since is not None and now - gone_since >= lost_after:
                self.lost = f"no result: {problem} (for {now - gone_since:.1f} s)"
                self.wall_end = now
                return False
        return True

    def cancel(self) -> None:
        self.handle.cancel()

    @property
    def status(self) -> int:
        return self.handle.get_goal_status()

    @property
    def result(self) -> Any:
        return self.handle.get_result()

    @property
    def state(self) -> str:
        """The task's final state (SUCCEEDED, FAILED, INVALID, REFUSED, CANCELLED, ...) or ''."""
        result = self.result
        return result.state if result is not None else ""

    @property
    def text(self) -> str:
        result = self.result
        if result is not None and result.result:
            return result.result
        return self.lost or self.handle.get_goal_status_text()

    def durations(self) -> dict:
        if self.sim_end is None:
            return {"sim_duration": None, "wall_duration": None}
        return {"sim_duration": self.sim_end - self.sim_start, "wall_duration": self.wall_end - self.wall_start}


class TaskClient:
    """actionlib.ActionClient of the Task action with wall-clock bounded waits."""

    def __init__(self, action: str = "task") -> None:
        import actionlib
        from task_trees_pkg.msg import TaskAction

        from arm_commander.ros.action_util import StatusHeartbeat
        self.client = actionlib.ActionClient(action, TaskAction)
        self.action = action
        # the task server's status heartbeat (wall time): a dead server ends our wait for a result
        self.heartbeat = StatusHeartbeat(self.client, action, timeout=3.0)

    def wait_for_server(self, timeout: float) -> bool:
        # actionlib's own wait counts ROS time, which does not advance before /clock: a daemon
        # thread bounded by wall time.
        ready = threading.Event()

        def wait() -> None:
            import rospy
            if self.client.wait_for_server(rospy.Duration(timeout)):
                ready.set()
        threading.Thread(target=wait, daemon=True, name="task_client_wait").start()
        return ready.wait(timeout)

    def send(self, name: str, parameters: Any = None) -> TaskGoal:
        return TaskGoal(self.client, name, {} if parameters is None else parameters)

    def run(self, name: str, parameters: Any = None, timeout: float = 600.0) -> TaskGoal:
        """Send a goal and wait for its end (cancelled if no result within `timeout`; given up,
        with the reason in `goal.lost`, once the task server has gone away)."""
        goal = self.send(name, parameters)
        if not goal.wait(timeout, self.heartbeat.problem) and not goal.lost:
            goal.cancel()
            goal.wait(30.0, self.heartbeat.problem)
        return goal


class MissionObserver:
    """What the runner, the rostests and the benchmark watch: joint states (motion intervals,
    velocities), robot status (protective stops), the driver's trajectory goals (their planned
    durations) and the latched calibration topic. Callbacks only record."""

    def __init__(self, joint_states: str = "joint_states", safety_mode: str = "ur_hardware_interface/safety_mode",
                 trajectory_action: str = "scaled_pos_joint_traj_controller/follow_joint_trajectory",
                 calibration: str = "tank_calibration") -> None:
        import rospy
        from control_msgs.msg import FollowJointTrajectoryActionGoal, FollowJointTrajectoryActionResult
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from ur_dashboard_msgs.msg import SafetyMode
        self._rospy = rospy
        self._lock = threading.Lock()
        self.latest_joint_state: Any = None
        self.motion_time = 0.0             # sim s with some joint faster than MOVING_VELOCITY
        self._last_stamp: Optional[float] = None
        self._last_moving = False
        self.stops: list = []              # (stamp, mode name, message) of non-NORMAL statuses
        self.trajectories: dict = {}       # goal id -> {"planned": s, "start": stamp, "result": code}
        self.calibration: Optional[dict] = None
        self._subs = [
            rospy.Subscriber(joint_states, JointState, self._on_joint_state, queue_size=50),
            rospy.Subscriber(safety_mode, SafetyMode, self._on_safety_mode, queue_size=20),
            rospy.Subscriber(trajectory_action + "/goal", FollowJointTrajectoryActionGoal, self._on_traj_goal,
                             queue_size=20),
            rospy.Subscriber(trajectory_action + "/result", FollowJointTrajectoryActionResult, self._on_traj_result,
                             queue_size=20),
            rospy.Subscriber(calibration, String, self._on_calibration, queue_size=5),
        ]

    # -- callbacks ------------------------------------------------------------------------
    def _on_joint_state(self, msg: Any) -> None:
        stamp = msg.header.stamp.to_sec()
        moving = bool(msg.velocity) and max(abs(v) for v in msg.velocity) > MOVING_VELOCITY
        with self._lock:
            if self._last_stamp is not None and stamp > self._last_stamp and (moving or self._last_moving):
                self.motion_time += stamp - self._last_stamp
            self._last_stamp, self._last_moving = stamp, moving
            self.latest_joint_state = msg

    def _on_safety_mode(self, msg: Any) -> None:
        from arm_commander.moves.robot_state import SAFETY_MODES, RobotState

        reason = RobotState(safety_mode=int(msg.mode)).blocking_reason()
        if reason:
            with self._lock:
                self.stops.append((self._rospy.get_time(), SAFETY_MODES.get(int(msg.mode), str(msg.mode)), reason))

    def _on_traj_goal(self, msg: Any) -> None:
        points = msg.goal.trajectory.points
        planned = points[-1].time_from_start.to_sec() if points else 0.0
        with self._lock:
            self.trajectories[msg.goal_id.id] = {"planned": planned, "start": msg.header.stamp.to_sec(),
                                                 "result": None}

    def _on_traj_result(self, msg: Any) -> None:
        with self._lock:
            entry = self.trajectories.setdefault(msg.status.goal_id.id, {"planned": 0.0, "start": None})
            entry["result"] = msg.result.error_code
            entry["status"] = msg.status.status

    def _on_calibration(self, msg: Any) -> None:
        try:
            data = json.loads(msg.data)
        except ValueError:
            return
        with self._lock:
            self.calibration = data

    # -- queries --------------------------------------------------------------------------
    def joint_positions(self) -> Optional[np.ndarray]:
        with self._lock:
            msg = self.latest_joint_state
        return None if msg is None else np.asarray(msg.position, dtype=float)

    def max_joint_speed(self) -> float:
        with self._lock:
            msg = self.latest_joint_state
        return math.inf if msg is None or not msg.velocity else max(abs(v) for v in msg.velocity)

    def at_rest(self) -> bool:
        return self.max_joint_speed() < MOVING_VELOCITY

    def protective_stops(self) -> list:
        with self._lock:
            return list(self.stops)

    def snapshot(self) -> dict:
        """Counters to difference over a task: motion time, trajectories and their planned time."""
        with self._lock:
            trajs = dict(self.trajectories)
            return {"motion_time": self.motion_time, "trajectory_ids": set(trajs),
                    "trajectory_time": sum(t["planned"] for t in trajs.values())}

    @staticmethod
    def difference(before: dict, after: dict) -> dict:
        return {"motion_time": after["motion_time"] - before["motion_time"],
                "trajectory_time": after["trajectory_time"] - before["trajectory_time"],
                "trajectories": len(after["trajectory_ids"] - before["trajectory_ids"])}

    def shutdown(self) -> None:
        for sub in self._subs:
            sub.unregister()


def _rest_at(observer: MissionObserver, target: np.ndarray, timeout: float, tolerance: float = 0.02) -> bool:
    def ok() -> bool:
        q = observer.joint_positions()
        return q is not None and observer.at_rest() and float(np.max(np.abs(q - target))) <= tolerance
    return wait_for(ok, timeout, 0.1)


def _deaths(events: list) -> list:
    """The deaths (and clean exits: a node should not end while the mission runs) among roslaunch's
    node events."""
    return [e for e in events if e["event"] in ("died", "exited")]


def _report_node_events(summary: dict, events: list, log: Callable[[str], None]) -> None:
    """Every node death of the run into the summary (node_events) and its errors: a node that
    died makes the mission fail, also when roslaunch respawned it and the tasks still succeeded."""
    if "node_events" in summary:
        return
    summary["node_events"] = events
    for event in _deaths(events):
        code = f"exit code {event['exit_code']}" if event["exit_code"] is not None else "exited cleanly"
        message = f"node process {event['process']} ended while the mission ran ({code}, pid {event['pid']})"
        restarts = sum(1 for e in events if e["event"] == "restarted" and e["process"] == event["process"])
        summary["errors"].append(message + (f"; restarted by roslaunch ({restarts}x)" if restarts else ""))
        log(f"cgras mission: {message}")
        summary["succeeded"] = False


def run_mission(run_dir: pathlib.Path, *, real_time_factor: float = 4.0, gui: bool = False,
                task_timeout: float = 900.0, startup_timeout: float = 180.0, mission=MISSION,
                tick_rate_hz: float = 50.0, log: Callable[[str], None] = print) -> dict:
    """Run the mission in a private ROS graph; the summary (also written to run_dir/summary.json)."""
    # long: the mission script, read top to bottom: start the graph, run the tasks, record each.
    from arm_commander.ros.session import RosSession, RosSessionError
    from cgras.scene import CGRASSceneModel
    run_dir = pathlib.Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    scene = CGRASSceneModel.load()
    stow = np.asarray(scene.named_pose("stow"), dtype=float)
    summary: dict = {"run_dir": str(run_dir), "real_time_factor": real_time_factor, "tick_rate_hz": tick_rate_hz,
                     "mission": [{"name": n, "parameters": p} for n, p in mission],
                     "tasks": [], "succeeded": False, "errors": []}
    wall0 = time.monotonic()
    ros_events: Optional[Callable[[], list]] = None
    try:
        with RosSession(log_dir=run_dir / "logs") as ros:
            ros_events = ros.node_events
            log(f"cgras mission: ROS master {ros.master_uri}; starting launch/cgras.launch (real-time factor "
                f"{real_time_factor:g}, {'GUI' if gui else 'headless'}); logs in {run_dir / 'logs'}")
            ros.launch(CGRAS_LAUNCH, use_sim_time="true", real_time_factor=str(real_time_factor),
                       gui=str(gui).lower(), output_dir=str(run_dir), tick_rate_hz=str(tick_rate_hz))
            ros.wait_for_topic("/joint_states", timeout=startup_timeout)
            # Our rospy recorder, not `rosbag record` (a C++ node listening on 0.0.0.0).
            bag = ros.run([sys.executable, "-m", "arm_commander.ros.bag_recorder", "-O", str(run_dir / "mission.bag")]
                          + ["/" + t.lstrip("/") for t in BAG_TOPICS], "rosbag")
            import rospy
            rospy.init_node("cgras_mission", disable_signals=True)
            observer = MissionObserver()
            client = TaskClient("task")
            ros.wait_for_topic("/task/status", timeout=startup_timeout)
            if not client.wait_for_server(startup_timeout):
                raise RosSessionError(f"no task server at /task within {startup_timeout:g} s")
            log("cgras mission: task server up; waiting for the arm to reach stow (init branch)")
            if not _rest_at(observer, stow, startup_timeout):
                raise RosSessionError(f"the arm did not come to rest at stow within {startup_timeout:g} s")
            sim0, wall_tasks0 = rospy.get_time(), time.monotonic()
            ok = True
            deaths_before = _deaths(ros.node_events())
            for name, parameters in mission:
                before = observer.snapshot()
                log(f"cgras mission: {name} {json.dumps(parameters)} ...")
                goal = client.run(name, parameters, timeout=task_timeout)
                done = goal.done.is_set()
                if done and not wait_for(observer.at_rest, 30.0):
                    summary["errors"].append(f"{name}: the arm was still moving 30 s after the result")
                motion = MissionObserver.difference(before, observer.snapshot())
                deaths = _deaths(ros.node_events())
                entry = {"name": name, "parameters": parameters, "state": goal.state or "NO RESULT",
                         "result": goal.text, "completed": done, **goal.durations(), **motion,
                         "node_deaths": deaths[len(deaths_before):]}
                deaths_before = deaths
                summary["tasks"].append(entry)
                sim = entry["sim_duration"]
                log(f"cgras mission: {name}: {entry['state']}: {entry['result'][:300]}"
                    + (f" (sim {sim:.1f} s, wall {entry['wall_duration']:.1f} s, {motion['trajectories']} "
                       f"trajectories {motion['trajectory_time']:.1f} s)" if sim is not None else ""))
                if entry["state"] != "SUCCEEDED":
                    ok = False
                    break
                if name == "CalibrateTask":
                    wait_for(lambda: bool(observer.calibration and observer.calibration.get("calibrated")), 10.0)
                    calibration = observer.calibration or {}
                    if calibration.get("calibrated"):
                        summary["calibration"] = {**calibration_error(np.asarray(calibration["tank_pose_matrix"])),
                                                  "tags": calibration.get("tag_ids"),
                                                  "reprojection_error_px": calibration.get("reprojection_error_px"),
                                                  "source": calibration.get("source")}
                        c = summary["calibration"]
                        log(f"cgras mission: calibration error {c['position_error_m'] * 1000:.2f} mm, "
                            f"{c['rotation_error_deg']:.3f} deg")
                    else:
                        summary["errors"].append("CalibrateTask succeeded but no calibrated tank pose was published")
            summary["mission_sim_duration"] = rospy.get_time() - sim0
            summary["mission_wall_duration"] = time.monotonic() - wall_tasks0
            traj = sum(t["trajectory_time"] for t in summary["tasks"])
            motion = sum(t["motion_time"] for t in summary["tasks"])
            summary["trajectory_time"] = traj
            summary["motion_time"] = motion
            summary["overhead_ratio"] = summary["mission_sim_duration"] / traj if traj > 0 else None
            summary["protective_stops"] = [{"stamp": s, "mode": m, "message": msg}
                                           for s, m, msg in observer.protective_stops()]
            observer.shutdown()
            ros.stop(bag)
            _report_node_events(summary, ros.node_events(), log)
            cal_ok = bool(summary.get("calibration", {}).get("within_tolerance"))
            summary["succeeded"] = bool(ok and cal_ok and not summary["protective_stops"] and not summary["errors"])
            if ok and not cal_ok:
                summary["errors"].append("calibration error out of tolerance (or missing)")
    except (RosSessionError, OSError, RuntimeError) as exc:
        summary["errors"].append(f"{type(exc).__name__}: {exc}")
        log(f"cgras mission: ERROR: {exc}")
        if ros_events is not None:
            _report_node_events(summary, ros_events(), log)
    except KeyboardInterrupt:
        summary["errors"].append("interrupted")
        log("cgras mission: interrupted; all processes stopped")
    summary["total_wall_duration"] = time.monotonic() - wall0
    images = sorted(p.relative_to(run_dir).as_posix() for p in (run_dir / "images").rglob("*.png"))
    summary["images"] = images
    summary["image_metadata"] = sorted(p.relative_to(run_dir).as_posix() for p in (run_dir / "images").rglob("*.json"))
    summary["bag"] = "mission.bag" if (run_dir / "mission.bag").exists() else None
    summary["tree_picture"] = sorted(p.relative_to(run_dir).as_posix() for p in (run_dir / "tree").glob("*")) \
        if (run_dir / "tree").exists() else []
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real-time-factor", type=float, default=4.0)
    parser.add_argument("--runs-dir", default=str(ROOT / "runs"))
    parser.add_argument("--run-dir", default="", help="exact output directory (default: RUNS_DIR/<timestamp>)")
    parser.add_argument("--gui", action="store_true")
    parser.add_argument("--task-timeout", type=float, default=900.0, help="wall s per task")
    parser.add_argument("--tick-rate-hz", type=float, default=50.0, help="tick rate of the CGRAS tree")
    args = parser.parse_args(argv)
    run_dir = (pathlib.Path(args.run_dir) if args.run_dir
               else pathlib.Path(args.runs_dir) / time.strftime("%Y%m%d-%H%M%S"))
    print(f"cgras mission: output in {run_dir}", flush=True)
    summary = run_mission(run_dir, real_time_factor=args.real_time_factor, gui=args.gui,
                          task_timeout=args.task_timeout, tick_rate_hz=args.tick_rate_hz,
                          log=lambda s: print(s, flush=True))
    cal = summary.get("calibration")
    print(f"cgras mission: {'SUCCEEDED' if summary['succeeded'] else 'FAILED'}; "
          f"{len(summary['images'])} images, {len(summary['tree_picture'])} tree files, bag "
          f"{summary['bag'] or 'missing'}"
          + (f", calibration error {cal['position_error_m'] * 1000:.2f} mm / {cal['rotation_error_deg']:.3f} deg"
             if cal else "")
          + (f", mission sim {summary['mission_sim_duration']:.1f} s vs trajectories "
             f"{summary['trajectory_time']:.1f} s" if "mission_sim_duration" in summary else ""))
    for error in summary["errors"]:
        print(f"cgras mission: error: {error}", file=sys.stderr)
    print(f"cgras mission: summary in {run_dir / 'summary.json'}", flush=True)
    return 0 if summary["succeeded"] else 1


if __name__ == "__main__":
    sys.exit(main())
