"""The mixed cell's mission over ROS: what `make demo-mixed` runs.

Starts a private ROS master, launch/cell_mixed.launch (arm1 doing CGRAS on its tank, arm2 the
conveyor pick-and-place, in one sim world; headless, sim time, faster than real time) and a
rosbag recorder, then runs both arms' missions at the same time (task_trees.ros.multi_mission):

    arm1: CalibrateTask, CaptureAllTask (every tile), MoveNamedPoseTask stow     (cgras.ros.mission_roles)
    arm2: PickAllTask for --objects objects, the belt at --belt-speed            (pickplace.ros.mission_roles)

--sequential runs arm1's whole mission, then arm2's (the belt holds still until arm2 starts): the
baseline of bench/multi_arm.py. It writes runs/<timestamp>/:

    summary.json          per arm its tasks and durations; arm1's calibration error and images,
                          arm2's per-object records, totals, throughput and conveyor counts; the
                          mission's sim and wall durations; the arms' minimum distance (their
                          sphere models, from the bag's joint states); protective stops; node events
    <arm>/summary.json    that arm's part
    arm1/images/          the tile images;  <arm>/tree/  each task server's tree picture
    mission.bag           both arms' joint states, safety modes, task status; arm1's range finder
                          and calibration; arm2's I/O, objects and report; the conveyor; /tf
    logs/                 every process's output

    scripts/with-env.sh python -m mixed_cell.ros.mission [--objects 8] [--belt-speed 0.1] [--sequential]

Exit code 0 only if every task of both arms SUCCEEDED, the calibration is within tolerance,
every tile was imaged once, every object was placed in the bin and no arm entered a protective stop.
"""
from __future__ import annotations

import pathlib
import sys
from typing import Callable, Dict, Optional, Sequence

from cgras.ros.mission_multi import record_arm_distance
from cgras.ros.mission_roles import CGRASArmRole
from pickplace.ros.mission import add_belt_arguments, check_belt_arguments
from pickplace.ros.mission_roles import PickPlaceArmRole
from task_trees.ros.mission_runner import print_errors, run_dir_of
from task_trees.ros.multi_mission import MultiArmMissionRunner, multi_arm_arguments, multi_arm_outcome

__all__ = ["MixedCellMission", "run_mixed_mission", "mission_of", "main", "ARMS"]

ROOT = pathlib.Path(__file__).resolve().parents[5]  # mixed_cell/ros/mission.py -> the repository
CELL_MIXED_LAUNCH = ROOT / "launch" / "cell_mixed.launch"
CGRAS_CELL = ROOT / "config" / "mixed_cgras_cell.yaml"
CGRAS_SCENE = ROOT / "config" / "mixed_cgras_scene.yaml"
ROBOT_CONFIGS = (str(ROOT / "config" / "robots" / "mixed" / "arm1_ur10_camera.yaml"),
                 str(ROOT / "config" / "robots" / "mixed" / "arm2_ur10_suction.yaml"))
ARMS = ("arm1", "arm2")


def mission_of(objects: int) -> Dict[str, Sequence]:
    """Each arm's tasks."""
    return {"arm1": (("CalibrateTask", {}), ("CaptureAllTask", {}), ("MoveNamedPoseTask", {"named_pose": "stow"})),
            "arm2": (("PickAllTask", {"count": int(objects)}),)}


class MixedCellMission(MultiArmMissionRunner):
    """arm1 a CGRAS arm, arm2 a pick-and-place arm (see the module docstring)."""

    name = "mixed-cell"

    def __init__(self, run_dir: pathlib.Path, *, objects: int, belt_speed: float,
                 missions: Optional[Dict[str, Sequence]] = None, **kwargs) -> None:
        roles = {"arm1": CGRASArmRole(CGRAS_SCENE, CGRAS_CELL), "arm2": PickPlaceArmRole(objects, belt_speed)}
        super().__init__(run_dir, CELL_MIXED_LAUNCH, missions or mission_of(objects), roles=roles, **kwargs)

    def collect_outputs(self) -> None:
        super().collect_outputs()
        self.summary["images"] = list(self.summary["arms"]["arm1"].get("images", []))
        record_arm_distance(self, ROBOT_CONFIGS)


def run_mixed_mission(run_dir: pathlib.Path, *, objects: int = 8, belt_speed: float = 0.1,
                      spawn_interval: float = 8.0, real_time_factor: float = 2.0, concurrent: bool = True,
                      arbiter: bool = True, gui: bool = False, task_timeout: float = 900.0,
                      startup_timeout: float = 240.0, tick_rate_hz: float = 50.0,
                      missions: Optional[Dict[str, Sequence]] = None,
                      log: Callable[[str], None] = print) -> dict:
    """Run the mixed cell's mission in a private ROS graph; the summary (also run_dir/summary.json)."""
    runner = MixedCellMission(
        pathlib.Path(run_dir), objects=objects, belt_speed=belt_speed, missions=missions, concurrent=concurrent,
        task_timeout=task_timeout, startup_timeout=startup_timeout, log=log,
        settings={"real_time_factor": real_time_factor, "objects": objects, "belt_speed": belt_speed,
                  "spawn_interval": spawn_interval, "arbiter": arbiter, "tick_rate_hz": tick_rate_hz},
        launch_args={"real_time_factor": str(real_time_factor), "gui": str(gui).lower(),
                     "tick_rate_hz": str(tick_rate_hz), "arbiter": str(arbiter).lower(),
                     "max_objects": str(objects), "spawn_interval": str(spawn_interval)},
        launch_note=f"real-time factor {real_time_factor:g}, {objects} objects at {belt_speed:g} m/s, "
                    f"{'concurrent' if concurrent else 'one arm after the other'}")
    return runner.run()


def main(argv=None) -> int:
    parser = multi_arm_arguments(__doc__.splitlines()[0], ROOT / "runs", real_time_factor=2.0)
    add_belt_arguments(parser, objects=8)
    args = parser.parse_args(argv)
    check_belt_arguments(parser, args)
    run_dir = run_dir_of(args)
    print(f"mixed-cell mission: output in {run_dir}", flush=True)
    summary = run_mixed_mission(run_dir, objects=args.objects, belt_speed=args.belt_speed,
                                spawn_interval=args.spawn_interval, real_time_factor=args.real_time_factor,
                                concurrent=not args.sequential, arbiter=not args.no_arbiter, gui=args.gui,
                                task_timeout=args.task_timeout, tick_rate_hz=args.tick_rate_hz,
                                log=lambda s: print(s, flush=True))
    placed = (summary["arms"]["arm2"].get("totals") or {}).get("placed", 0)
    print(f"mixed-cell mission: {'SUCCEEDED' if summary['succeeded'] else 'FAILED'}; "
          f"{len(summary.get('images', []))} images, {placed}/{args.objects} objects placed"
          + multi_arm_outcome(summary))
    print_errors(summary, "mixed-cell mission")
    return 0 if summary["succeeded"] else 1


if __name__ == "__main__":
    sys.exit(main())
