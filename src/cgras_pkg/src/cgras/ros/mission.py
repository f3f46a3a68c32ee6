"""The CGRAS mission over ROS: what `make demo` runs.

Starts a private ROS master, launch/cgras.launch (headless, sim time, faster than real time) and
a rosbag recorder, then drives the task server through the Task action: CalibrateTask,
CaptureAllTask, MoveNamedPoseTask stow (the generic runner: task_trees.ros.mission_runner). It
writes runs/<timestamp>/:

    images/<task id>/tile_<x>_<y>.png + .json   the captures and their metadata (DoCapture)
    images/<task id>/calibration.png            the calibration image (DoCalibrate)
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

import math
import pathlib
import sys
from typing import Any, Callable

import numpy as np

from arm_commander.ros.arm_observer import ArmObserver, wait_for
from cgras.calibration import POSITION_TOLERANCE_M, ROTATION_TOLERANCE_DEG
from task_trees.ros.mission_runner import (
    ARM_BAG_TOPICS,
    MissionError,
    MissionRunner,
    mission_arguments,
    print_errors,
    run_dir_of,
)
from task_trees.ros.task_goals import TaskClient, TaskGoal

__all__ = ["MissionObserver", "TaskClient", "TaskGoal", "wait_for", "calibration_error", "run_mission", "main"]

ROOT = pathlib.Path(__file__).resolve().parents[5]  # cgras/ros/mission.py -> the repository
CGRAS_LAUNCH = ROOT / "launch" / "cgras.launch"
CELL_CONFIG = ROOT / "config" / "cgras_cell.yaml"

MISSION = (("CalibrateTask", {}), ("CaptureAllTask", {}), ("MoveNamedPoseTask", {"named_pose": "stow"}))
BAG_TOPICS = ARM_BAG_TOPICS + ("sim/range_finder", "tank_calibration")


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


class MissionObserver(ArmObserver):
    """The arm (ArmObserver) and the latched calibration topic (cgras_pkg/TankCalibration) of
    the CGRAS task server."""

    def __init__(self, *args: Any, calibration: str = "tank_calibration", **kwargs: Any) -> None:
        from cgras_pkg.msg import TankCalibration
        super().__init__(*args, topics={"calibration": (calibration, TankCalibration)}, **kwargs)

    @property
    def calibration(self) -> Any:
        """The latest calibration message as a dict (`cgras.ros.calibration_msg.
        calibration_of_message`), None before the first."""
        from cgras.ros.calibration_msg import calibration_of_message
        msg = self.latest("calibration")
        return None if msg is None else calibration_of_message(msg)


class CGRASMission(MissionRunner):
    """Calibrate, capture every tile, stow; the calibration error and the images in the summary."""

    name = "cgras"
    bag_topics = BAG_TOPICS
    report_plugins = ("cgras.report:plugin",)

    def __init__(self, run_dir: pathlib.Path, stow: np.ndarray, **kwargs: Any) -> None:
        super().__init__(run_dir, CGRAS_LAUNCH, **kwargs)
        self.stow = stow

    def make_observer(self) -> MissionObserver:
        return MissionObserver()

    def wait_until_ready(self) -> None:
        self.log("task server up; waiting for the arm to reach stow (init branch)")
        if not self.observer.wait_at_rest(self.stow, self.startup_timeout):
            raise MissionError(f"the arm did not come to rest at stow within {self.startup_timeout:g} s")

    def after_task(self, entry: dict, goal: TaskGoal) -> None:
        if entry["name"] != "CalibrateTask":
            return
        observer = self.observer
        wait_for(lambda: bool(observer.calibration and observer.calibration.get("calibrated")), 10.0)
        calibration = observer.calibration or {}
        if not calibration.get("calibrated"):
            self.summary["errors"].append("CalibrateTask succeeded but no calibrated tank pose was published")
            return
        self.summary["calibration"] = {**calibration_error(np.asarray(calibration["tank_pose_matrix"])),
                                       "tags": calibration.get("tag_ids"),
                                       "reprojection_error_px": calibration.get("reprojection_error_px"),
                                       "source": calibration.get("source")}
        c = self.summary["calibration"]
        self.log(f"calibration error {c['position_error_m'] * 1000:.2f} mm, {c['rotation_error_deg']:.3f} deg")

    def finish(self, tasks_ok: bool) -> None:
        if tasks_ok and not self.summary.get("calibration", {}).get("within_tolerance"):
            self.summary["errors"].append("calibration error out of tolerance (or missing)")

    def collect_outputs(self) -> None:
        images = self.run_dir / "images"
        self.summary["images"] = sorted(p.relative_to(self.run_dir).as_posix() for p in images.rglob("tile_*.png"))
        self.summary["calibration_images"] = sorted(p.relative_to(self.run_dir).as_posix()
                                                    for p in images.rglob("calibration.png"))
        self.summary["image_metadata"] = sorted(p.relative_to(self.run_dir).as_posix() for p in images.rglob("*.json"))


def run_mission(run_dir: pathlib.Path, *, real_time_factor: float = 4.0, gui: bool = False,
                task_timeout: float = 900.0, startup_timeout: float = 180.0, mission=MISSION,
                tick_rate_hz: float = 50.0, log: Callable[[str], None] = print, plan_ahead: bool = True) -> dict:
    """Run the mission in a private ROS graph; the summary (also written to run_dir/summary.json)."""
    from cgras.scene import CGRASSceneModel
    stow = np.asarray(CGRASSceneModel.load().named_pose("stow"), dtype=float)
    runner = CGRASMission(pathlib.Path(run_dir), stow, mission=mission, task_timeout=task_timeout,
                          startup_timeout=startup_timeout, log=log,
                          settings={"real_time_factor": real_time_factor, "tick_rate_hz": tick_rate_hz,
                                    "plan_ahead": plan_ahead},
                          launch_args={"real_time_factor": str(real_time_factor), "gui": str(gui).lower(),
                                       "tick_rate_hz": str(tick_rate_hz), "plan_ahead": str(plan_ahead).lower()},
                          launch_note=f"real-time factor {real_time_factor:g}, {'GUI' if gui else 'headless'}")
    return runner.run()


def main(argv=None) -> int:
    parser = mission_arguments(__doc__.splitlines()[0], ROOT / "runs")
    parser.add_argument("--tick-rate-hz", type=float, default=50.0, help="tick rate of the CGRAS tree")
    parser.add_argument("--no-plan-ahead", dest="plan_ahead", action="store_false",
                        help="the commander plans every move afresh (the baseline of the plan-ahead)")
    args = parser.parse_args(argv)
    run_dir = run_dir_of(args)
    print(f"cgras mission: output in {run_dir}", flush=True)
    summary = run_mission(run_dir, real_time_factor=args.real_time_factor, gui=args.gui,
                          task_timeout=args.task_timeout, tick_rate_hz=args.tick_rate_hz,
                          log=lambda s: print(s, flush=True), plan_ahead=args.plan_ahead)
    cal = summary.get("calibration")
    print(f"cgras mission: {'SUCCEEDED' if summary['succeeded'] else 'FAILED'}; "
          f"{len(summary['images'])} images, {len(summary['tree_picture'])} tree files, bag "
          f"{summary['bag'] or 'missing'}"
          + (f", calibration error {cal['position_error_m'] * 1000:.2f} mm / {cal['rotation_error_deg']:.3f} deg"
             if cal else "")
          + (f", mission sim {summary['mission_sim_duration']:.1f} s vs trajectories "
             f"{summary['trajectory_time']:.1f} s" if "mission_sim_duration" in summary else ""))
    print_errors(summary, "cgras mission")
    return 0 if summary["succeeded"] else 1


if __name__ == "__main__":
    sys.exit(main())
