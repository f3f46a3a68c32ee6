"""Condition units of the CGRAS tree (report section 5.4, table of primitive predicates).

Each predicate is a few lines over the GeneralCommander (the end-effector's current pose and
joints) and the CGRAS scene (logical regions, levels, rotations, tiles). They are bound methods
of `CGRASConditions`, used in condition forms such as
``[{'_fn': c.in_a_region, 'logical_region': 'work'}, c.below_hover_level]``.

Poses are compared in the tank frame computed with the scene's current tank pose (nominal, or the
calibrated one), so a recalibration changes what "over tile (1, 2)" means without touching
the tree. `TaskContext` gives the predicates and behaviours the current task and its target
(tile, named pose) through the task manager's blackboard namespace.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Optional

import numpy as np
import py_trees
from py_trees.common import Access

from arm_commander.geometry import transforms as tf
from cgras.scene import CGRASSceneModel, angle_difference
from task_trees.manager import blackboard_keys as keys

__all__ = ["TaskContext", "CGRASConditions", "RANGE_FINDER_KEY", "ABORT_SIGNAL_KEY", "CALIBRATION_KEY",
           "parse_tile_parameters"]

RANGE_FINDER_KEY = "range_finder"     # latest range reading [m] (float), written by a listener
ABORT_SIGNAL_KEY = "abort_signal"     # reason text once a calibration failure broadcast the abort
CALIBRATION_KEY = "calibration"       # the latest CalibrationResult


def parse_tile_parameters(parameters: dict, scene: CGRASSceneModel) -> tuple:
    """(tile_x, tile_y) from task parameters {'tile_x': i, 'tile_y': j} or {'tile': [i, j]};
    ValueError naming the value otherwise (unknown keys, non-integers, out of the grid)."""
    allowed = {"tile_x", "tile_y", "tile"}
    unknown = sorted(set(parameters) - allowed)
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown} (known: tile_x, tile_y or tile)")
    if "tile" in parameters:
        if "tile_x" in parameters or "tile_y" in parameters:
            raise ValueError("give either 'tile' or 'tile_x'/'tile_y', not both")
        tile = parameters["tile"]
        if not isinstance(tile, (list, tuple)) or len(tile) != 2:
            raise ValueError(f"tile: expected [tile_x, tile_y], got {tile!r}")
        x, y = tile
    else:
        missing = [k for k in ("tile_x", "tile_y") if k not in parameters]
        if missing:
            raise ValueError(f"missing parameter(s) {missing}: a tile is given as tile_x and tile_y (or tile: [x, y])")
        x, y = parameters["tile_x"], parameters["tile_y"]
    spec = scene.tile(x, y)   # SceneLookupError (a KeyError) naming the index and the grid
    return spec.index


class TaskContext:
    """The current task of a task manager (its blackboard namespace) and what it targets.

    CaptureAllTask walks its tiles with a cursor kept here per task id (tasks arriving from a
    ROS goal are plain `Task` objects, so the cursor cannot live on the task)."""

    def __init__(self, namespace: str, scene: CGRASSceneModel) -> None:
        self.namespace = namespace
        self.scene = scene
        self._client = py_trees.blackboard.Client(name=f"cgras_context{namespace.replace('/', '_')}",
                                                  namespace=namespace)
        self._client.register_key(key=keys.TASK, access=Access.READ)
        self._client.register_key(key=RANGE_FINDER_KEY, access=Access.WRITE)
        self._client.register_key(key=ABORT_SIGNAL_KEY, access=Access.WRITE)
        self._client.register_key(key=CALIBRATION_KEY, access=Access.WRITE)
        self._lock = threading.Lock()
        self._cursor: dict[str, int] = {}

    # -- the task -------------------------------------------------------------------------
    def task(self) -> Any:
        try:
            return self._client.get(keys.TASK)
        except KeyError:
            return None

    def task_id(self) -> str:
        task = self.task()
        return "" if task is None else task.id

    def parameters(self) -> dict:
        task = self.task()
        return {} if task is None else dict(task.parameters)

    def named_pose_of_task(self) -> str:
        """The named pose a MoveNamedPoseTask asks for."""
        return str(self.parameters().get("named_pose"))

    def target_tile(self) -> tuple:
        """(tile_x, tile_y) the current task works on: CaptureTask's parameter, or the tile at
        CaptureAllTask's cursor."""
        task = self.task()
        if task is None:
            raise LookupError("no current task: no target tile")
        if task.name == "CaptureAllTask":
            order = self.capture_order()
            index = min(self.cursor(), len(order) - 1)
            return order[index]
        return parse_tile_parameters(dict(task.parameters), self.scene)

    def target_tile_spec(self):
        return self.scene.tile(*self.target_tile())

    # -- CaptureAllTask's cursor ------------------------------------------------------------
    def cursor(self) -> int:
        with self._lock:
            return self._cursor.get(self.task_id(), 0)

    def reset_cursor(self) -> None:
        with self._lock:
            self._cursor = {self.task_id(): 0}

    def advance_cursor(self) -> int:
        with self._lock:
            tid = self.task_id()
            self._cursor[tid] = self._cursor.get(tid, 0) + 1
            return self._cursor[tid]

    def capture_order(self) -> list:
        """The tiles of the current CaptureAllTask in order: its ``tiles`` parameter, else the
        scene's ``capture_tiles`` (the validator has checked the parameter)."""
        tiles = self.parameters().get("tiles")
        return self.scene.capture_order(tiles)

    def all_tiles_done(self) -> bool:
        return self.cursor() >= len(self.capture_order())

    # -- blackboard keys of the application -------------------------------------------------
    def range_reading(self) -> Optional[float]:
        """The latest range-finder distance [m] (None before the first)."""
        return self.range_sample()[0]

    def range_sample(self) -> tuple:
        """(distance [m], robot time of the measurement [s]) of the latest reading; (None, None)
        before the first, stamp None when the writer did not know it."""
        try:
            value = self._client.get(RANGE_FINDER_KEY)
        except KeyError:
            return None, None
        distance = getattr(value, "distance", value)
        stamp = getattr(value, "stamp", None)
        return (None if distance is None else float(distance)), (None if stamp is None else float(stamp))

    def write_range(self, distance: float) -> None:
        self._client.set(RANGE_FINDER_KEY, float(distance))

    def abort_signal(self) -> Optional[str]:
        try:
            return self._client.get(ABORT_SIGNAL_KEY)
        except KeyError:
            return None

    def broadcast_abort(self, reason: Optional[str]) -> None:
        self._client.set(ABORT_SIGNAL_KEY, reason)

    def set_calibration(self, result: Any) -> None:
        self._client.set(CALIBRATION_KEY, result)

    def calibration(self) -> Any:
        try:
            return self._client.get(CALIBRATION_KEY)
        except KeyError:
            return None

    def release(self) -> None:
        self._client.unregister(clear=False)


class CGRASConditions:
    """The primitive predicates (report 5.4) over a commander, the scene and the task context."""

    def __init__(self, arm_commander: Any, scene: CGRASSceneModel, context: TaskContext) -> None:
        self.arm_commander = arm_commander
        self.scene = scene
        self.context = context

    # -- the current pose -----------------------------------------------------------------
    def ee_in_tank(self) -> np.ndarray:
        """T_tank_ee: the end-effector's current pose in the tank frame (scene's tank pose)."""
        world = tf.xyzrpy_to_matrix(self.arm_commander.pose_in_frame_as_xyzrpy())
        return self.scene.world_to_tank(world)

    def ee_xyzrpy_in_tank(self) -> list:
        return [float(v) for v in tf.matrix_to_xyzrpy(self.ee_in_tank())]

    # -- the predicates -------------------------------------------------------------------
    def task_is_timeout(self, duration: float) -> bool:
        """The current task has been running for more than `duration` seconds."""
        task = self.context.task()
        since = None if task is None else task.submitted_monotonic
        return since is not None and time.monotonic() - since > float(duration)

    def in_a_region(self, logical_region: str) -> bool:
        """The end-effector tip is inside the scene region (a box in the tank frame)."""
        return self.scene.in_region(self.ee_in_tank()[:3, 3].tolist(), logical_region)

    def at_hover_level(self) -> bool:
        """The tip is at the hover height (within the z-level tolerance)."""
        z = self.ee_in_tank()[2, 3]
        return abs(z - self.scene.lookup_z_level_pose("hover")) <= self.scene.tolerance("z_level")

    def below_hover_level(self) -> bool:
        """The tip is lower than the hover height (by more than the tolerance): e.g. in the water."""
        z = self.ee_in_tank()[2, 3]
        return z < self.scene.lookup_z_level_pose("hover") - self.scene.tolerance("z_level")

    def wrong_orientation(self) -> bool:
        """The end-effector's yaw (tank frame) is not the rotation of the target tile."""
        target_yaw = self.scene.lookup_rotation(self.context.target_tile_spec().ee_rotation)[2]
        return abs(angle_difference(self.ee_xyzrpy_in_tank()[5], target_yaw)) > self.scene.tolerance("angle")

    def wrong_xy_at_tank(self) -> bool:
        """The tip is not over the target tile's origin (x, y in the tank frame)."""
        origin = self.context.target_tile_spec().origin_position
        xy = self.ee_in_tank()[:2, 3]
        return float(np.hypot(xy[0] - origin[0], xy[1] - origin[1])) > self.scene.tolerance("xy")

    def at_angle(self, rotation_pose: str) -> bool:
        """The end-effector is at the rotation (null components: any value)."""
        current = self.ee_xyzrpy_in_tank()[3:]
        target = self.scene.lookup_rotation(rotation_pose, current_rpy=current)
        angle = tf.rotation_angle(tf.rpy_to_matrix(current), tf.rpy_to_matrix(target))
        return angle <= self.scene.tolerance("angle")

    def at_a_named_pose(self, named_pose: str) -> bool:
        """Every joint is within the joint tolerance of the named pose."""
        target = self.scene.named_pose(named_pose)
        current = self.arm_commander.current_joint_positions_as_list()
        return max(abs(a - b) for a, b in zip(current, target, strict=False)) <= self.scene.tolerance("joint")

    def is_tilted(self) -> bool:
        """The end-effector is at the scene's tilt rotation (delta)."""
        return self.at_angle(self.scene.tilt_rotation)

    def tank_calibrated(self) -> bool:
        return self.scene.is_calibrated

    def all_tiles_done(self) -> bool:
        return self.context.all_tiles_done()
