"""The CGRAS tasks (report sections 2.1 and 3) and the validation of their parameters.

Task names are the class names, so a client may submit either an instance of these classes or a
plain `Task(name, parameters)` (as the ROS task server does):

=================  =====================================  ==========================================
task               parameters                             does
=================  =====================================  ==========================================
CalibrateTask      none                                   home, capture, detect, estimate, update
MoveNamedPoseTask  named_pose: 'home' or 'stow'           rise out of the water, home, the pose
CaptureTask        tile_x, tile_y (or tile: [x, y])       converge over the tile, tilt, submerge,
                                                          capture
CaptureAllTask     none, or tiles: [[x, y], ...]          the given tiles in that order, else the
                                                          scene's capture_tiles, else every tile
                                                          (serpentine per rotation)
=================  =====================================  ==========================================

Validators run before anything moves: a bad parameter makes the task INVALID with the reason
(unknown keys, wrong types, a tile outside the grid, an unknown named pose, capture before the
tank is calibrated).
"""
from __future__ import annotations

from typing import Any, Callable, Mapping, Optional

from cgras.conditions import parse_tile_parameters
from cgras.scene import CGRASSceneModel
from task_trees.manager.task import Task

__all__ = ["CalibrateTask", "MoveNamedPoseTask", "CaptureTask", "CaptureAllTask", "TASK_NAMES",
           "RESET_POSES", "validator_for"]

RESET_POSES = ("home", "stow")


class CalibrateTask(Task):
    """Calibrate the tank pose from the AprilTags (no parameters)."""

    def __init__(self) -> None:
        super().__init__(parameters={})


class MoveNamedPoseTask(Task):
    """Reset the arm to a named pose ('home' or 'stow') from anywhere, under water included."""

    def __init__(self, named_pose: str) -> None:
        super().__init__(parameters={"named_pose": named_pose})


class CaptureTask(Task):
    """Capture an underwater image of tile (tile_x, tile_y)."""

    def __init__(self, tile_x: Any, tile_y: Any) -> None:
        super().__init__(parameters={"tile_x": tile_x, "tile_y": tile_y})


class CaptureAllTask(Task):
    """Capture the scene's capture tiles (or `tiles`, [[tile_x, tile_y], ...]) in capture order."""

    def __init__(self, tiles: Any = None) -> None:
        super().__init__(parameters={} if tiles is None else {"tiles": tiles})


TASK_NAMES = ("CalibrateTask", "MoveNamedPoseTask", "CaptureTask", "CaptureAllTask")


def _no_parameters(task_name: str) -> Callable[[Mapping[str, Any]], Optional[str]]:
    def validate(parameters: Mapping[str, Any]) -> Optional[str]:
        if parameters:
            return f"{task_name} takes no parameters, got {sorted(parameters)}"
        return None
    return validate


def _calibrated(scene: CGRASSceneModel) -> Optional[str]:
    if not scene.is_calibrated:
        return ("image capture refused: the tank pose is not calibrated (it is still "
                f"{scene.tank_pose_record().source}); run CalibrateTask first")
    return None


def validator_for(task_name: str, scene: CGRASSceneModel, *,
                  require_calibration: bool = True) -> Callable[[Mapping[str, Any]], Optional[str]]:
    """The parameter validator of a task: None if valid, else the reason (or it raises)."""
    if task_name == "CalibrateTask":
        return _no_parameters(task_name)
    if task_name == "CaptureAllTask":
        def validate_all(parameters: Mapping[str, Any]) -> Optional[str]:
            unknown = sorted(set(parameters) - {"tiles"})
            if unknown:
                return f"unknown parameter(s) {unknown} (known: tiles)"
            if "tiles" in parameters:
                try:
                    scene.parse_tile_list(parameters["tiles"])
                except (ValueError, KeyError) as exc:
                    return f"tiles: {str(exc).strip(chr(34))}"
            return _calibrated(scene) if require_calibration else None
        return validate_all
    if task_name == "CaptureTask":
        def validate_capture(parameters: Mapping[str, Any]) -> Optional[str]:
            parse_tile_parameters(dict(parameters), scene)   # raises naming the bad value
            return _calibrated(scene) if require_calibration else None
        return validate_capture
    if task_name == "MoveNamedPoseTask":
        def validate_move(parameters: Mapping[str, Any]) -> Optional[str]:
            unknown = sorted(set(parameters) - {"named_pose"})
            if unknown:
                return f"unknown parameter(s) {unknown} (known: named_pose)"
            pose = parameters.get("named_pose")
            if not isinstance(pose, str):
                return f"named_pose: expected one of {', '.join(RESET_POSES)}, got {pose!r}"
            if pose not in RESET_POSES or not scene.has_named_pose(pose):
                return f"named_pose: unknown named pose {pose!r} (known: {', '.join(RESET_POSES)})"
            return None
        return validate_move
    raise ValueError(f"no CGRAS task named {task_name!r} (known: {', '.join(TASK_NAMES)})")
