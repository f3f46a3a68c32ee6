"""The pick-and-place mission over ROS: what `make demo-pickplace` runs.

Starts a private ROS master, launch/pickplace.launch (headless, sim time, faster than real time;
the spawner limited to ``--objects`` objects, one every ``--spawn-interval`` s) and a rosbag
recorder; holds the belt still (the conveyor's set_speed service) until the tree is
ready, then runs it at ``--belt-speed`` and sends `PickAllTask` for ``--objects`` objects, and
stops the belt when the task ends (the generic runner: task_trees.ros.mission_runner). It writes runs/<timestamp>/:

    summary.json    the task's outcome, sim and wall durations; per object: detected (track id),
                    picked, placed, missed, grasp attempts, tracking error at grasp; throughput
                    in picks per minute of sim time; the conveyor's counts (spawned, in the bin,
                    rejected, dropped); protective stops; node events
    mission.bag     /joint_states /tf /tf_static /task_status, the driver's safety and robot mode
                    and I/O, /objects, /conveyor/state, /sim/object_truth, /pick_report
    tree/           the tree picture (dot, png, ascii, table) of the server
    logs/           every process's output

    scripts/with-env.sh python -m pickplace.ros.mission [--objects 6] [--belt-speed 0.1] [--spawn-interval 8]
                                                        [--arm panda] [--real-time-factor 4] [--gui]

Exit code 0 only if the task SUCCEEDED, every object was placed in the bin, none fell off the
belt's end or anywhere else, and the arm never entered a protective stop.

`PickPlaceObserver` and `object_records` are shared with the rostest (test/pickplace_mission.test).
"""
from __future__ import annotations

import math
import pathlib
import sys
import threading
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from arm_commander.ros.arm_observer import ArmObserver, wait_for
from task_trees.ros.mission_runner import (
    ARM_BAG_TOPICS,
    MissionError,
    MissionRunner,
    mission_arguments,
    print_errors,
    run_dir_of,
)
from task_trees.ros.task_goals import TaskGoal

__all__ = ["PickPlaceObserver", "PickPlaceMission", "object_records", "score_objects", "set_belt_speed", "run_mission",
           "add_belt_arguments", "check_belt_arguments", "main"]

ROOT = pathlib.Path(__file__).resolve().parents[5]  # pickplace/ros/mission.py -> the repository
PICKPLACE_LAUNCH = ROOT / "launch" / "pickplace.launch"

OBJECTS_TOPIC = "objects"
CONVEYOR_NS = "conveyor"
TRUTH_TOPIC = "sim/object_truth"
REPORT_TOPIC = "pick_report"
BAG_TOPICS = ARM_BAG_TOPICS + ("ur_hardware_interface/io_states", OBJECTS_TOPIC, f"{CONVEYOR_NS}/state",
                               TRUTH_TOPIC, REPORT_TOPIC)
ASSOCIATION_RADIUS = 0.05   # m: a new track is the true object nearest to it within this radius


class PickPlaceObserver(ArmObserver):
    """The arm (ArmObserver), the conveyor's state, the perception's tracks (each new track
    associated with the true object nearest to it when first seen) and the tree's report."""

    def __init__(self, *, objects: str = OBJECTS_TOPIC, conveyor_state: str = f"{CONVEYOR_NS}/state",
                 truth: str = TRUTH_TOPIC, report: str = REPORT_TOPIC, **kwargs: Any) -> None:
        import rospy
        from pickplace_pkg.msg import ConveyorState, DetectedObjects, PickReport
        super().__init__(topics={"report": (report, PickReport)}, **kwargs)
        self._conveyor_lock = threading.Lock()
        self.conveyor: Any = None
        self._truth: Any = None
        self.tracks: Dict[int, dict] = {}   # track id -> {"first_seen", "position", "truth_id"}
        self._subs += [rospy.Subscriber(conveyor_state, ConveyorState, self._on_conveyor, queue_size=5),
                       rospy.Subscriber(truth, DetectedObjects, self._on_truth, queue_size=5),
                       rospy.Subscriber(objects, DetectedObjects, self._on_objects, queue_size=20)]

    def _on_conveyor(self, msg: Any) -> None:
        with self._conveyor_lock:
            self.conveyor = msg

    def _on_truth(self, msg: Any) -> None:
        with self._conveyor_lock:
            self._truth = msg

    def _on_objects(self, msg: Any) -> None:
        with self._conveyor_lock:
            truth = self._truth
            for obj in msg.objects:
                known = self.tracks.get(int(obj.id))
                if known is not None and known["truth_id"] is not None:
                    continue
                p = obj.pose.position
                # Associated again at each sighting until a true object is near: the first image
                # can come before the simulator's first truth message (seen on a loaded machine).
                truth_id = _nearest(truth, p.x, p.y)
                if known is None:
                    self.tracks[int(obj.id)] = {"first_seen": msg.header.stamp.to_sec(),
                                                "position": [p.x, p.y, p.z], "truth_id": truth_id}
                else:
                    known["truth_id"] = truth_id

    @property
    def report(self) -> Optional[dict]:
        """The tree's latest report (the task factory's latched PickReport, as the dict of
        `pickplace.pick_report.pick_report`), None before the first."""
        from pickplace.ros.report_msg import report_of_message
        msg = self.latest("report")
        return None if msg is None else report_of_message(msg)

    def conveyor_counts(self) -> Optional[dict]:
        """The conveyor's latest counts and speed, None before its first state message."""
        with self._conveyor_lock:
            msg = self.conveyor
        if msg is None:
            return None
        return {"speed": msg.speed, "running": msg.running, "spawned": msg.spawned, "on_belt": msg.on_belt,
                "rejected": msg.rejected, "in_bin": msg.in_bin, "dropped": msg.dropped}

    def truth_table(self) -> List[dict]:
        """The simulator's latest true objects not in the bin (id, top face centre, speed)."""
        with self._conveyor_lock:
            truth = self._truth
        return [] if truth is None else [
            {"id": int(o.id), "name": o.child_frame_id,
             "top": [round(o.pose.position.x, 3), round(o.pose.position.y, 3), round(o.pose.position.z, 3)],
             "speed": round(math.sqrt(o.linear_velocity.x ** 2 + o.linear_velocity.y ** 2
                                      + o.linear_velocity.z ** 2), 3)} for o in truth.objects]

    def track_table(self) -> Dict[int, dict]:
        with self._conveyor_lock:
            return {k: dict(v) for k, v in self.tracks.items()}


def _nearest(truth: Any, x: float, y: float) -> Optional[int]:
    """Id of the true object nearest to (x, y) within ASSOCIATION_RADIUS, else None."""
    if truth is None:
        return None
    best, best_d = None, ASSOCIATION_RADIUS
    for obj in truth.objects:
        d = math.hypot(obj.pose.position.x - x, obj.pose.position.y - y)
        if d <= best_d:
            best, best_d = int(obj.id), d
    return best


def set_belt_speed(speed: float, timeout: float, service: str = f"/{CONVEYOR_NS}/set_speed") -> Tuple[Any, str]:
    """Call the conveyor's set_speed service (bounded by ``timeout`` wall s): (response, problem)."""
    from pickplace_pkg.srv import SetConveyorSpeed

    from arm_commander.ros.service_call import call_service
    return call_service(service, SetConveyorSpeed, speed, timeout=timeout, what="the belt speed")


def object_records(report: Optional[dict], tracks: Dict[int, dict]) -> List[dict]:
    """One record per object the perception tracked or the tree handled: detected (track id,
    the true object it was), picked, placed, missed (and why), grasp attempts, tracking error at
    grasp [mm] (the tree's records, pickplace.targets.ObjectRecord)."""
    handled = {int(o["id"]): o for o in (report or {}).get("objects", []) if "id" in o}
    records = []
    for track_id in sorted(set(tracks) | set(handled)):
        entry, seen = handled.get(track_id, {}), tracks.get(track_id, {})
        records.append({
            "track_id": track_id, "truth_id": seen.get("truth_id"), "detected": bool(seen) or bool(entry),
            "first_seen": seen.get("first_seen"), "picked": bool(entry.get("picked")),
            "placed": bool(entry.get("placed")), "missed": bool(entry.get("missed")),
            "reason": entry.get("reason", "" if entry else "never handled by the tree"),
            "grasp_attempts": int(entry.get("grasp_attempts", 0)),
            "tracking_error_at_grasp_mm": entry.get("tracking_error_at_grasp_mm")})
    return records


class PickPlaceMission(MissionRunner):
    """Set the belt speed, PickAllTask for ``objects`` objects; the per-object table in the summary."""

    name = "pickplace"
    bag_topics = BAG_TOPICS
    report_plugins = ("pickplace.report:plugin",)

    def __init__(self, run_dir: pathlib.Path, *, objects: int, belt_speed: float, **kwargs: Any) -> None:
        super().__init__(run_dir, PICKPLACE_LAUNCH, **kwargs)
        self.objects = objects
        self.belt_speed = belt_speed

    def make_observer(self) -> PickPlaceObserver:
        return PickPlaceObserver()

    def after_launch(self) -> None:
        # The belt holds still until the tree is ready: the spawner puts one object at its
        # upstream end and waits for room (nothing falls off while the graph comes up).
        self.set_belt_speed(0.0, self.startup_timeout)

    def wait_until_ready(self) -> None:
        self.log("task server up; waiting for the arm at rest at its ready pose")
        super().wait_until_ready()
        self.set_belt_speed(self.belt_speed, 30.0)

    def set_belt_speed(self, speed: float, timeout: float) -> None:
        """conveyor/set_speed (waiting at most ``timeout`` s for the service); MissionError if refused."""
        response, problem = set_belt_speed(speed, timeout)
        if response is None or not response.success:
            raise MissionError(problem or f"the conveyor refused speed {speed:g}: {response.message}")
        self.log(f"belt at {speed:g} m/s")

    def progress(self) -> str:
        report = self.observer.report or {}
        counts = self.observer.conveyor_counts() or {}
        return (f"picked {report.get('picked', 0)}/{self.objects}, placed {report.get('placed', 0)}, "
                f"missed {report.get('missed', 0)}; belt: spawned {counts.get('spawned', 0)}, in bin "
                f"{counts.get('in_bin', 0)}, rejected {counts.get('rejected', 0)}, dropped {counts.get('dropped', 0)}")

    def after_task(self, entry: dict, goal: TaskGoal) -> None:
        if entry["name"] != "PickAllTask":
            return
        self.set_belt_speed(0.0, 30.0)     # no more objects towards the belt's end
        if entry["sim_duration"]:
            wait_for(lambda: (self.observer.report or {}).get("placed", 0) >= self.objects, 5.0)
            placed = (self.observer.report or {}).get("placed", 0)
            self.summary["throughput_picks_per_min"] = 60.0 * placed / entry["sim_duration"]

    def finish(self, tasks_ok: bool) -> None:
        section, errors = score_objects(self.observer, self.objects, tasks_ok)
        self.summary.update(section)
        self.summary["errors"] += errors
        self.log(f"{section['totals']['placed']} of {self.objects} objects placed; conveyor {section['conveyor']}")


def score_objects(observer: PickPlaceObserver, objects: int, tasks_ok: bool) -> Tuple[dict, List[str]]:
    """After the task, still in the graph: the summary's per-object records, conveyor counts and
    totals, and the errors that fail the mission (fewer than `objects` placed and in the bin, an
    object rejected or dropped), once the last objects have landed (bounded wait)."""
    # the bin's count needs the last objects to land: a few s of sim time at most
    wait_for(lambda: (observer.conveyor_counts() or {}).get("in_bin", 0) >= objects, 10.0, 0.1)
    records = object_records(observer.report, observer.track_table())
    counts = observer.conveyor_counts() or {}
    placed = sum(r["placed"] for r in records)
    grasp_errors = [r["tracking_error_at_grasp_mm"] for r in records if r["tracking_error_at_grasp_mm"] is not None]
    section = {"objects": records, "conveyor": counts,
               "totals": {"detected": sum(r["detected"] for r in records),
                          "picked": sum(r["picked"] for r in records), "placed": placed,
                          "missed": sum(r["missed"] for r in records),
                          "grasp_attempts": sum(r["grasp_attempts"] for r in records),
                          "tracking_error_at_grasp_mm_median": float(np.median(grasp_errors)) if grasp_errors else None,
                          "tracking_error_at_grasp_mm_max": max(grasp_errors) if grasp_errors else None},
               "objects_not_in_bin": observer.truth_table()}
    errors: List[str] = []
    if not tasks_ok:
        return section, errors
    if counts.get("in_bin", 0) < objects or placed < objects:
        errors.append(f"{placed} objects placed by the tree, {counts.get('in_bin', 0)} in the bin: expected {objects}")
    for key in ("rejected", "dropped"):
        if counts.get(key, 0):
            errors.append(f"{counts[key]} objects {key} (fell off the belt's end or outside the bin)")
    return section, errors


def run_mission(run_dir: pathlib.Path, *, objects: int = 6, belt_speed: float = 0.1, spawn_interval: float = 8.0,
                arm: str = "ur10",
                robot_config: str = "", real_time_factor: float = 4.0, gui: bool = False,
                task_timeout: float = 600.0, startup_timeout: float = 180.0,
                log: Callable[[str], None] = print) -> dict:
    """Run the mission in a private ROS graph; the summary (also written to run_dir/summary.json)."""
    launch_args = {"real_time_factor": str(real_time_factor), "gui": str(gui).lower(), "arm": arm,
                   "max_objects": str(objects), "spawn_interval": str(spawn_interval)}
    if robot_config:
        launch_args["robot_config"] = robot_config
    runner = PickPlaceMission(pathlib.Path(run_dir), objects=objects, belt_speed=belt_speed,
                              mission=[("PickAllTask", {"count": objects})], task_timeout=task_timeout,
                              startup_timeout=startup_timeout, log=log, launch_args=launch_args,
                              settings={"arm": arm, "robot_config": robot_config, "objects": objects,
                                        "belt_speed": belt_speed, "spawn_interval": spawn_interval,
                                        "real_time_factor": real_time_factor},
                              launch_note=f"{arm}, belt {belt_speed:g} m/s, {objects} objects, real-time factor "
                                          f"{real_time_factor:g}, {'GUI' if gui else 'headless'}")
    return runner.run()


def add_belt_arguments(parser: Any, objects: int = 6) -> None:
    """--objects, --belt-speed, --spawn-interval: the options of a mission with the conveyor."""
    parser.add_argument("--objects", type=int, default=objects, help="objects to spawn and pick")
    parser.add_argument("--belt-speed", type=float, default=0.1, help="m/s (0 .. 0.3]")
    parser.add_argument("--spawn-interval", type=float, default=8.0, help="s of belt running time between objects")


def check_belt_arguments(parser: Any, args: Any) -> None:
    """parser.error naming a bad --objects, --belt-speed or --spawn-interval."""
    if args.objects < 1:
        parser.error(f"--objects must be >= 1, got {args.objects}")
    if not 0.0 < args.belt_speed <= 0.3:
        parser.error(f"--belt-speed must be within (0, 0.3] m/s, got {args.belt_speed}")
    if not args.spawn_interval > 0:
        parser.error(f"--spawn-interval must be > 0 s, got {args.spawn_interval}")


def main(argv: Optional[List[str]] = None) -> int:
    parser = mission_arguments(__doc__.splitlines()[0], ROOT / "runs", task_timeout=600.0)
    add_belt_arguments(parser)
    parser.add_argument("--arm", choices=("ur10", "panda"), default="ur10")
    parser.add_argument("--robot-config", default="", help="robot config YAML (default: the arm's)")
    args = parser.parse_args(argv)
    check_belt_arguments(parser, args)
    run_dir = run_dir_of(args)
    print(f"pickplace mission: output in {run_dir}", flush=True)
    summary = run_mission(run_dir, objects=args.objects, belt_speed=args.belt_speed,
                          spawn_interval=args.spawn_interval, arm=args.arm,
                          robot_config=args.robot_config, real_time_factor=args.real_time_factor, gui=args.gui,
                          task_timeout=args.task_timeout, log=lambda s: print(s, flush=True))
    totals = summary.get("totals", {})
    rate = summary.get("throughput_picks_per_min")
    print(f"pickplace mission: {'SUCCEEDED' if summary['succeeded'] else 'FAILED'}; placed "
          f"{totals.get('placed', 0)}/{args.objects}" + (f", {rate:.1f} picks/min (sim time)" if rate else "")
          + f", {len(summary['tree_picture'])} tree files, bag {summary['bag'] or 'missing'}", flush=True)
    print_errors(summary, "pickplace mission")
    return 0 if summary["succeeded"] else 1


if __name__ == "__main__":
    sys.exit(main())
