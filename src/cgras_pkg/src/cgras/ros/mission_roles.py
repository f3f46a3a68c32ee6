"""CGRAS's part of a multi-arm mission: `CGRASArmRole` (a `task_trees.ros.arm_roles.ArmRole`).

For its arm: the observer with the task server's latched calibration topic; ready when the arm
rests at its scene's stow pose (the tree's init branch); after CalibrateTask the calibration's
error against the cell's true tank pose (it must be within tolerance); after the run the arm's
images (``<arm>/images``) and tree picture (``<arm>/tree``), and a check that its CaptureAllTask
imaged every tile of its share (the scene's ``capture_tiles``, or every tile) exactly once.
Used by `cgras.ros.mission_multi` (two CGRAS arms) and `mixed_cell.ros.mission` (one CGRAS arm
beside another application's).
"""
from __future__ import annotations

import pathlib
from typing import Any, List

import numpy as np

from cgras.ros.mission import MissionObserver, calibration_error
from task_trees.ros.arm_roles import ArmRole
from task_trees.ros.mission_runner import ARM_BAG_TOPICS, MissionError

__all__ = ["CGRASArmRole", "BAG_TOPICS"]

#: A CGRAS arm's topics (relative: under its namespace).
BAG_TOPICS = ARM_BAG_TOPICS + ("sim/range_finder", "tank_calibration")


def run_files(run_dir: pathlib.Path, folder: pathlib.Path, pattern: str = "*") -> List[str]:
    """The files under `folder` matching `pattern` (recursively), relative to the run folder."""
    return sorted(p.relative_to(run_dir).as_posix() for p in folder.rglob(pattern) if p.is_file()) \
        if folder.exists() else []


class CGRASArmRole(ArmRole):
    """A CGRAS arm (see the module docstring): its task scene file and the cell config whose
    true tank pose its calibration is scored against."""

    bag_topics = BAG_TOPICS
    report_plugins = ("cgras.report:plugin",)

    def __init__(self, scene_path: pathlib.Path, cell_config: pathlib.Path) -> None:
        from cgras.scene import CGRASSceneModel
        self.scene = CGRASSceneModel.load(str(scene_path))
        self.cell_config = pathlib.Path(cell_config)
        self.stow = np.asarray(self.scene.named_pose("stow"), dtype=float)

    def make_observer(self, runner: Any, arm: str) -> MissionObserver:
        return MissionObserver(f"/{arm}/joint_states", f"/{arm}/ur_hardware_interface/safety_mode",
                               f"/{arm}/scaled_pos_joint_traj_controller/follow_joint_trajectory",
                               calibration=f"/{arm}/tank_calibration")

    def wait_until_ready(self, runner: Any, arm: str) -> None:
        runner.log(f"{arm}: task server up; waiting for the arm to rest at stow (init branch)")
        if not runner.observers[arm].wait_at_rest(self.stow, runner.startup_timeout):
            raise MissionError(f"{arm} did not come to rest at stow within {runner.startup_timeout:g} s")

    def after_task(self, runner: Any, arm: str, entry: dict, goal: Any) -> None:
        if entry["name"] != "CalibrateTask":
            return
        from arm_commander.ros.arm_observer import wait_for
        observer = runner.observers[arm]
        calibrated = wait_for(lambda: bool((observer.calibration or {}).get("calibrated")), 10.0)
        calibration = observer.calibration or {}
        if not calibrated:
            runner.arm_error(arm, "CalibrateTask succeeded but no calibrated tank pose was published")
            return
        part = runner.summary["arms"][arm]
        part["calibration"] = {**calibration_error(np.asarray(calibration["tank_pose_matrix"]), self.cell_config),
                               "tags": calibration.get("tag_ids"),
                               "reprojection_error_px": calibration.get("reprojection_error_px")}
        c = part["calibration"]
        runner.log(f"{arm}: calibration error {c['position_error_m'] * 1000:.2f} mm, "
                   f"{c['rotation_error_deg']:.3f} deg")

    def finish(self, runner: Any, arm: str, tasks_ok: bool) -> None:
        if tasks_ok and not runner.summary["arms"][arm].get("calibration", {}).get("within_tolerance"):
            runner.arm_error(arm, "calibration error out of tolerance (or missing)")

    def collect_outputs(self, runner: Any, arm: str) -> None:
        part = runner.summary["arms"][arm]
        part["images"] = run_files(runner.run_dir, runner.run_dir / arm / "images", "tile_*.png")
        part["calibration_images"] = run_files(runner.run_dir, runner.run_dir / arm / "images", "calibration.png")
        part["tree_picture"] = run_files(runner.run_dir, runner.run_dir / arm / "tree")
        captured = any(t["name"] == "CaptureAllTask" for t in part.get("tasks", []))
        if not (captured and part.get("tasks_ok")):
            return
        expected = sorted(f"tile_{x}_{y}" for x, y in self.scene.capture_order())
        got = sorted(pathlib.Path(f).stem for f in part["images"])
        if got != expected:
            runner.arm_error(arm, f"imaged {got}, not every tile of its share once ({expected})")
