"""The robot a bag was recorded with: its joint limits and the end-effector path by FK.

A bag holds no robot description (the parameter server is gone with the run), so the robot config
is found, in this order:

1. the one given (``--robot-config``: a config name of arm_commander's registry or a file);
2. the run's summary.json ``robot_config`` (the mission runner records it: a name or a file);
3. the registry's configs whose planning joints are exactly the bagged joint states' joints and
   whose end-effector link is a frame on the bag's /tf or /tf_static (a UR10 with a camera and one
   with a suction cup have the same joints, not the same tool); when several still match, the
   first by name, and the note says which others.

The end-effector path is the forward kinematics of the bagged joint states with the config's
robot model (Pinocchio, ROS-free): the same model the commander plans with, and independent of
how often /tf was recorded. This module is at the report's edge (with the bag reader) because
task_trees' core sees the commander only through its API.
"""
from __future__ import annotations

import os
import pathlib
from typing import Iterable, List, Optional, Sequence, Tuple

import numpy as np

from task_trees.report.data import JointLimits, ReportDataError, Series

__all__ = ["find_robot_config", "limits_and_path", "MAX_FK_SAMPLES"]

MAX_FK_SAMPLES = 4000   # the path's points: FK of every joint state of a long run is not needed to draw it


def _by_name_or_file(spec: str, base: Optional[pathlib.Path]) -> str:
    from arm_commander.planning import robot_registry
    for candidate in (pathlib.Path(spec), (base / spec) if base else None):
        if candidate is not None and candidate.suffix in (".yaml", ".yml") and candidate.is_file():
            return str(candidate.resolve())
    return robot_registry.find_robot_config(spec)


def find_robot_config(joint_names: Sequence[str], given: str = "", summary: Optional[dict] = None,
                      run_dir: Optional[pathlib.Path] = None, frames: Iterable[str] = ()) -> Tuple[str, str]:
    """(config path, how it was found); ReportDataError when nothing names or matches the joints."""
    from arm_commander.planning import robot_registry
    from arm_commander.planning.robot_config import RobotConfig
    if given:
        return _by_name_or_file(given, run_dir), f"robot config {given!r} (given)"
    recorded = (summary or {}).get("robot_config")
    if isinstance(recorded, str) and recorded:
        return _by_name_or_file(recorded, run_dir), f"robot config {recorded!r} (summary.json robot_config)"
    wanted, on_tf = set(joint_names), set(frames)
    matches: List[str] = []
    for path in sorted({p for paths in robot_registry.robot_config_names().values() for p in paths}):
        try:
            config = RobotConfig.load(path)
        except Exception:  # noqa: S112 - a broken config elsewhere in the registry is not this run's
            continue
        if set(config.joint_names) == wanted and (not on_tf or config.end_effector_link in on_tf):
            matches.append(path)
    if not matches:
        raise ReportDataError(f"no robot config of the registry ({robot_registry.robot_config_dirs()}) has the "
                              f"bagged joints {sorted(wanted)}; give one with --robot-config")
    others = [os.path.basename(p) for p in matches[1:]]
    return matches[0], (f"robot config {os.path.basename(matches[0])} (the registry's config with the bagged joints"
                        + (" and its end-effector link on /tf" if on_tf else "")
                        + (f"; also matching: {others}" if others else "") + ")")


def limits_and_path(positions: Series, config_path: str) -> Tuple[JointLimits, Series, str, str]:
    """The config's joint limits and the end-effector path (x, y, z in the base frame) of
    ``positions`` (at most MAX_FK_SAMPLES evenly spaced samples): (limits, path, link, frame)."""
    from arm_commander.planning.robot_config import RobotConfig
    config = RobotConfig.load(config_path)
    missing = [j for j in config.joint_names if j not in positions.names]
    if missing:
        raise ReportDataError(f"robot config {config_path}: joints {missing} are not in the bagged joint states "
                              f"{list(positions.names)}")
    limits = JointLimits(config.joint_names, np.asarray(config.lower), np.asarray(config.upper),
                         np.asarray(config.velocity_limits), f"{config.robot_name} ({config_path})")
    model = config.robot_model()
    columns = [positions.names.index(j) for j in config.joint_names]
    step = max(1, len(positions) // MAX_FK_SAMPLES)
    idx = np.arange(0, len(positions), step)
    data = model.new_data()
    xyz = []
    keep = []
    for i in idx:
        q = positions.values[i, columns]
        if not np.all(np.isfinite(q)):
            continue
        xyz.append(model.frame_pose(q, data=data)[:3, 3])
        keep.append(i)
    path = Series(positions.t[keep], np.asarray(xyz).reshape(-1, 3), ("x", "y", "z"))
    return limits, path, config.end_effector_link, config.base_frame
