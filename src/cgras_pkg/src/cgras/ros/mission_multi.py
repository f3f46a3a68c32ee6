"""The two-arm CGRAS mission over ROS: what `make demo-multi` runs.

Starts a private ROS master, launch/cell_multi.launch (two UR10s with cameras across one tank in
one sim world, a commander and a CGRAS task server per arm, the workspace arbiter; headless, sim
time, faster than real time) and a rosbag recorder, then sends each arm its mission at the same
time (task_trees.ros.multi_mission): both CalibrateTask at once, then arm1's CaptureAllTask (its
share of the tiles, config/cgras_scene_arm1.yaml capture_tiles) while arm2 waits at home, then
arm2's once arm1 has stowed (MoveNamedPoseTask stow): MISSION_OF says why they take turns.
It writes runs/<timestamp>/:

    summary.json              per arm its tasks, durations, calibration error, protective stops; the
                              mission's sim and wall durations; the minimum distance between the
                              arms over the run (their sphere models, from the bag's joint states)
    <arm>/summary.json        that arm's part
    <arm>/images/<task id>/   the arm's captures and their metadata
    <arm>/tree/               the tree picture of the arm's task server
    mission.bag               /arm1/joint_states /arm2/joint_states /tf /tf_static, each arm's safety
                              mode, task status, range finder and calibration topics
    logs/                     every process's output

    scripts/with-env.sh python -m cgras.ros.mission_multi [--real-time-factor 2] [--sequential] [--no-arbiter]

--sequential runs arm1's whole mission, then arm2's (the other arm waits at stow): the baseline of
bench/multi_arm.py. Exit code 0 only if every task of both arms SUCCEEDED, both calibrations are
within tolerance, every tile was imaged once and no arm entered a protective stop.
"""
from __future__ import annotations

import pathlib
import sys
from typing import Any, Callable, Dict, Optional, Sequence

import numpy as np

from cgras.ros.mission_roles import CGRASArmRole
from task_trees.ros.mission_runner import print_errors, run_dir_of
from task_trees.ros.multi_mission import WAIT_FOR, MultiArmMissionRunner, multi_arm_arguments, multi_arm_outcome

__all__ = ["CGRASMultiMission", "arm_distances", "record_arm_distance", "run_multi_mission", "main", "ARMS"]

ROOT = pathlib.Path(__file__).resolve().parents[5]  # cgras/ros/mission_multi.py -> the repository
CELL_MULTI_LAUNCH = ROOT / "launch" / "cell_multi.launch"
CELL_CONFIG = ROOT / "config" / "cgras_cell_multi.yaml"
ARMS = ("arm1", "arm2")
MISSION = (("CalibrateTask", {}), ("CaptureAllTask", {}), ("MoveNamedPoseTask", {"named_pose": "stow"}))


#: Each arm's mission: both calibrate at the same time (their homes are apart), then arm1 captures
#: its share of the tiles (config/cgras_scene_arm1.yaml capture_tiles) and stows while arm2 waits
#: at its home, out of the way, then arm2 its share (leaving home while arm1 stowed, its plan went
#: around arm1's sweep and the range check stopped the detour). Over this small tank nearly every
#: pair of the two arms' tile poses is within the workspace arbiter's padding (the housings tilt
#: and the wrists lean towards the other arm), and two arms near each other that both want to
#: move each wait for the other (a deadlock the arbiter does not break: both moves end TIMEOUT
#: naming the other arm); so the arms take turns in the tank and the arbiter guards the handovers.
MISSION_OF = {
    "arm1": (("CalibrateTask", {}), ("CaptureAllTask", {}), ("MoveNamedPoseTask", {"named_pose": "stow"})),
    "arm2": (("CalibrateTask", {}), (WAIT_FOR, {"arm": "arm1", "tasks": 3}), ("CaptureAllTask", {}),
             ("MoveNamedPoseTask", {"named_pose": "stow"})),
}


def robot_config_of(arm: str) -> str:
    return str(ROOT / "config" / "robots" / "multi" / f"{arm}_ur10_camera.yaml")


def arm_distances(bag_path: pathlib.Path, arms: Sequence[str] = ARMS, margin: float = 0.0,
                  every: int = 1, robot_configs: Optional[Sequence[str]] = None) -> Dict[str, Any]:
    """The closest approach between two arms over a run: their sphere models
    (`arm_commander.planning.arm_spheres.SphereModel`, radii + `margin`; the robots of
    `robot_configs`, default this cell's) at every joint state of one arm against the latest of
    the other, read from the bag. Returns the minimum surface distance [m] (negative: spheres
    overlap), its sim time and the number of states compared."""
    import rosbag

    from arm_commander.planning.arm_spheres import SphereModel
    from arm_commander.planning.robot_config import RobotConfig
    a, b = arms
    configs = dict(zip(arms, robot_configs or [robot_config_of(arm) for arm in arms], strict=True))
    models = {arm: SphereModel.from_robot(RobotConfig.load(configs[arm]).robot_model(), margin=margin)
              for arm in (a, b)}
    names = {arm: list(models[arm].robot.joint_names) for arm in (a, b)}
    latest: Dict[str, Optional[np.ndarray]] = {a: None, b: None}
    best, at, count = float("inf"), None, 0
    with rosbag.Bag(str(bag_path)) as bag:
        for i, (topic, msg, _t) in enumerate(bag.read_messages(topics=[f"/{a}/joint_states", f"/{b}/joint_states"])):
            arm = a if topic == f"/{a}/joint_states" else b
            position = dict(zip(msg.name, msg.position, strict=False))
            if not all(n in position for n in names[arm]):
                continue
            latest[arm] = models[arm].centres([position[n] for n in names[arm]])
            if latest[a] is None or latest[b] is None or i % every:
                continue
            gaps = (np.linalg.norm(latest[a][:, None, :] - latest[b][None, :, :], axis=2)
                    - models[a].radii[:, None] - models[b].radii[None, :])
            count += 1
            gap = float(gaps.min())
            if gap < best:
                best, at = gap, msg.header.stamp.to_sec()
    return {"min_distance_m": best if count else None, "at_sim_time": at, "states_compared": count,
            "sphere_margin_m": margin, "arms": list(arms)}


class CGRASMultiMission(MultiArmMissionRunner):
    """Each arm (a `CGRASArmRole`): calibrate, capture its share of the tiles, stow; calibration
    errors, images and the arms' minimum distance in the summary."""

    name = "cgras-multi"

    def __init__(self, run_dir: pathlib.Path, missions: Dict[str, Sequence], **kwargs: Any) -> None:
        roles = {arm: CGRASArmRole(ROOT / "config" / f"cgras_scene_{arm}.yaml", CELL_CONFIG) for arm in missions}
        super().__init__(run_dir, CELL_MULTI_LAUNCH, missions, roles=roles, **kwargs)
        self.scenes = {arm: roles[arm].scene for arm in self.arms}

    def collect_outputs(self) -> None:
        super().collect_outputs()
        summary = self.summary
        summary["images"] = [f for arm in self.arms for f in summary["arms"][arm]["images"]]
        if summary.get("mission_sim_duration") is not None and all(
                self.summary["arms"][a].get("tasks_ok") for a in self.arms):
            everything = sorted(f"tile_{x}_{y}" for x, y in self.scenes[self.arms[0]].tile_indices())
            got = sorted(pathlib.Path(f).stem for f in summary["images"])
            if got != everything:
                summary["errors"].append(f"the arms imaged {got}, not every tile once ({everything})")
                summary["succeeded"] = False
        record_arm_distance(self, [robot_config_of(arm) for arm in self.arms])


def record_arm_distance(runner: Any, robot_configs: Sequence[str]) -> None:
    """The arms' closest approach over the run (`arm_distances` of the bag) in the summary."""
    summary = runner.summary
    bag = runner.run_dir / "mission.bag"
    if not bag.exists():
        return
    try:
        summary["arm_distance"] = arm_distances(bag, tuple(runner.arms), robot_configs=robot_configs)
    except Exception as exc:  # noqa: BLE001 - a figure of the run, not its outcome
        summary["arm_distance"] = {"min_distance_m": None, "error": f"{type(exc).__name__}: {exc}"}
    d = summary["arm_distance"].get("min_distance_m")
    if d is not None:
        runner.log(f"minimum distance between the arms' sphere models: {d * 1000:.0f} mm")


def run_multi_mission(run_dir: pathlib.Path, *, real_time_factor: float = 2.0, gui: bool = False,
                      concurrent: bool = True, arbiter: bool = True, task_timeout: float = 900.0,
                      startup_timeout: float = 240.0,
                      missions: Optional[Dict[str, Sequence]] = None, tick_rate_hz: float = 50.0,
                      log: Callable[[str], None] = print) -> dict:
    """Run the two-arm mission in a private ROS graph; the summary (also run_dir/summary.json)."""
    missions = missions or dict(MISSION_OF)
    runner = CGRASMultiMission(pathlib.Path(run_dir), missions, concurrent=concurrent, task_timeout=task_timeout,
                               startup_timeout=startup_timeout, log=log,
                               settings={"real_time_factor": real_time_factor, "tick_rate_hz": tick_rate_hz,
                                         "arbiter": arbiter},
                               launch_args={"real_time_factor": str(real_time_factor), "gui": str(gui).lower(),
                                            "tick_rate_hz": str(tick_rate_hz), "arbiter": str(arbiter).lower()},
                               launch_note=f"real-time factor {real_time_factor:g}, "
                                           f"{'concurrent' if concurrent else 'one arm after the other'}")
    return runner.run()


def main(argv=None) -> int:
    # 2, not 4 as the single arm: two task servers and commanders share the machine, and the range
    # check's reaction time (config/cgras_scene.yaml range_finder) holds up to a factor of about 3.
    args = multi_arm_arguments(__doc__.splitlines()[0], ROOT / "runs", real_time_factor=2.0).parse_args(argv)
    run_dir = run_dir_of(args)
    print(f"cgras multi-arm mission: output in {run_dir}", flush=True)
    summary = run_multi_mission(run_dir, real_time_factor=args.real_time_factor, gui=args.gui,
                                concurrent=not args.sequential, arbiter=not args.no_arbiter,
                                task_timeout=args.task_timeout,
                                tick_rate_hz=args.tick_rate_hz, log=lambda s: print(s, flush=True))
    print(f"cgras multi-arm mission: {'SUCCEEDED' if summary['succeeded'] else 'FAILED'}; "
          f"{len(summary.get('images', []))} images" + multi_arm_outcome(summary))
    print_errors(summary, "cgras multi-arm mission")
    return 0 if summary["succeeded"] else 1


if __name__ == "__main__":
    sys.exit(main())
