"""The CGRAS behaviours (report section 5.4, table of behaviour classes, and appendix A.2).

Moves at the tank (ConditionalCommanderBehaviour subclasses; each issues one command with
``wait=False`` and returns RUNNING, or FAILURE with the reason when the target cannot be formed;
the base class follows the command to SUCCESS / FAILURE):

* `DoMoveUpDown(z_level_pose)`: straight up or down (cartesian) to a z-level, x, y and
  orientation kept.
* `DoMovePoseAtTank(logical_pose, z_level_pose)`: to a tile's (or an [x, y]) position at a
  z-level with the tile's rotation (planned path).
* `DoMoveXYAtTankFixedYOrientation(logical_pose, z_level_pose)`: to x, y at a z-level keeping the
  current orientation (cartesian).
* `DoRotateAtTankFixedPosition(rotation_pose)`: to a rotation (name, list or function; null =
  current value) keeping the position.

Targets are computed in the tank frame with the scene's current tank pose and sent as complete
world poses, so the moves follow a calibration even before /tf does. Every tank move carries
range-finder collision detection (the behaviour exception pattern, report A.2): while the arm
goes down or moves below the rim, a reading under ``range_finder.min_distance`` plus the stopping
allowance (capped speed x reaction time), or a descent whose planned end would bring the lens
within ``min_distance`` of the surface the beam sees, aborts the command and fails the behaviour
(and the task) with the distance in the message. Moves into and in the tank are capped at
``water_motion.max_cartesian_speed``. The reading comes from the blackboard, never from ROS.

Sensing (ConditionalBehaviour subclasses, non-blocking: RUNNING while the camera future or the
worker thread is busy, each bounded by a timeout):

* `DoCalibrate`: capture at home, detect the AprilTags, estimate the tank pose in a worker
  thread; SUCCESS after updating the scene's tank pose and the commander's tank (cell frame,
  collision objects, custom frame); FAILURE
  with the calibration's reason.
* `DoCapture`: capture an image of the target tile and write PNG + JSON metadata.
* `BroadcastAbort`: writes the abort signal (blackboard) and fails with the reason.
"""
from __future__ import annotations

import json
import math
import os
import time
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, Callable, Optional, Union

import numpy as np
from py_trees.common import Status

from arm_commander.geometry import transforms as tf
from cgras.calibration import CalibrationResult, estimate_tank_pose
from cgras.conditions import CGRASConditions, TaskContext
from cgras.scene import CGRASSceneModel, TileSpec
from task_trees.behaviours import binding
from task_trees.behaviours.base import ConditionalBehaviour, ConditionalCommanderBehaviour, Policy
from task_trees.behaviours.conditions import Condition, ConditionForm

__all__ = ["TankMoveBehaviour", "DoMoveUpDown", "DoMovePoseAtTank", "DoMoveXYAtTankFixedYOrientation",
           "DoRotateAtTankFixedPosition", "DoCalibrate", "DoCapture", "BroadcastAbort", "apply_tank_pose"]

Form = Union[ConditionForm, Condition]


def _value(value: Any) -> Any:
    return binding.evaluate(value)


class TankMoveBehaviour(ConditionalCommanderBehaviour):
    """Common parts of the moves at the tank: current pose in the tank frame, sending a target
    given in the tank frame, and the range-finder check while BUSY."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, range_check: bool = True,
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        self.conditions = conditions
        self.tank_scene: CGRASSceneModel = conditions.scene
        self.context: TaskContext = conditions.context
        self.range_check = range_check
        self._parameters: dict[str, Any] = {}
        self._descending = False
        self._target_z: Optional[float] = None
        self.range_alert: Optional[float] = None

    def describe_parameters(self) -> dict[str, str]:
        return {k: binding.describe(v) for k, v in self._parameters.items()}

    def initialise(self) -> None:
        super().initialise()
        self._descending = False
        self._target_z = None
        self.range_alert = None

    def current_in_tank(self) -> list:
        return self.conditions.ee_xyzrpy_in_tank()

    def send(self, pose_in_tank: list, cartesian: bool) -> Status:
        """Issue the move to `pose_in_tank` (complete xyzrpy, tank frame) as a world pose.

        A move that ends below the rim, or starts below it without going up, is capped at the
        scene's ``water_motion.max_cartesian_speed``: the range check's stopping allowance is
        computed with that speed. Going up out of the tank is not capped (it is the way out)."""
        current = self.current_in_tank()
        self._descending = pose_in_tank[2] < current[2] - 1e-3
        self._target_z = float(pose_in_tank[2])
        rim = self.tank_scene.cell.tank.wall_height
        capped = pose_in_tank[2] < rim or (current[2] < rim and pose_in_tank[2] <= current[2] + 1e-3)
        world = tf.matrix_to_xyzrpy(self.tank_scene.tank_to_world(pose_in_tank)).tolist()
        if capped:
            self._move_with_speed_cap(world, cartesian, self.tank_scene.water_max_speed)
        else:
            self.arm_commander.move_to_pose(world, cartesian=cartesian, wait=False)
        self.feedback_message = (f"moving to {np.round(pose_in_tank, 4).tolist()} (tank frame"
                                 f"{', straight line' if cartesian else ''}"
                                 f"{f', <= {self.tank_scene.water_max_speed:g} m/s' if capped else ''})")
        return Status.RUNNING

    def _move_with_speed_cap(self, world_pose: list, cartesian: bool, cap: float) -> None:
        # The commander copies its settings into the request when the command is issued (inside
        # move_to_pose), so the cap applies to this command only; the previous cap is restored.
        previous = self.arm_commander.get_max_cartesian_speed()
        self.arm_commander.set_max_cartesian_speed(cap if previous is None else min(cap, previous))
        try:
            self.arm_commander.move_to_pose(world_pose, cartesian=cartesian, wait=False)
        finally:
            self.arm_commander.set_max_cartesian_speed(previous)

    def _in_tank(self) -> bool:
        return self.current_in_tank()[2] < self.tank_scene.cell.tank.wall_height

    def range_error(self, moving: bool = True) -> Optional[str]:
        """The behaviour exception of report A.2: too close to a surface below while moving down
        or inside the tank. Moving up is never stopped (it is the way out).

        Two tests on the latest reading d (metres along the beam), either aborts:

        * reactive: d < min_distance + stopping allowance (while moving: the arm still closes in
          at up to the capped speed for the reaction time before it is at rest);
        * predictive, while descending: d - (remaining descent along the beam) < min_distance:
          a flat surface the beam sees now would end closer than min_distance at the planned
          end of the descent, so the descent stops as soon as the beam sees the obstacle.
        """
        if not self.range_check:
            return None
        distance = self.context.range_reading()
        if distance is None or not self.range_applies():
            return None
        limit = self.tank_scene.range_min_distance
        allowance = self.tank_scene.range_stop_allowance if moving else 0.0
        if distance < limit + allowance:   # -inf (closer than the sensor's minimum range) included
            self.range_alert = distance
            return (f"INTERRUPTED BY RANGE-FINDER COLLISION DETECTION: distance to the surface below "
                    f"{distance:.3f} m is less than {limit:.3f} m"
                    + (f" + {allowance:.3f} m stopping allowance" if allowance else ""))
        predicted = self.predicted_end_distance(distance)
        if moving and predicted is not None and predicted < limit:
            self.range_alert = distance
            return (f"INTERRUPTED BY RANGE-FINDER COLLISION DETECTION: distance to the surface below "
                    f"{distance:.3f} m; the remaining descent would end {predicted:.3f} m from it, "
                    f"less than {limit:.3f} m")
        return None

    def predicted_end_distance(self, distance: float) -> Optional[float]:
        """The reading expected at the end of the descent in progress if the beam keeps hitting
        the same (flat, level) surface: `distance` minus the remaining drop measured along the
        beam. None when not descending, for a beam near horizontal or without a finite reading."""
        if not self._descending or self._target_z is None or not math.isfinite(distance):
            return None
        T = self.conditions.ee_in_tank()
        down = -float(T[2, 2])          # the beam is the tip's z axis: its downward component
        if down < 0.2:
            return None
        remaining = max(0.0, float(T[2, 3]) - self._target_z)
        return distance - remaining / down

    def range_applies(self) -> bool:
        """Whether the check is on: going down, or moving with the tip below the rim."""
        return self._descending or self._in_tank()

    def check_when_busy(self) -> Optional[str]:
        return super().check_when_busy() or self.range_error()

    def update_when_satisfied(self) -> Status:
        status = super().update_when_satisfied()
        if status == Status.SUCCESS and self._descending:
            # A reading that came in after the last busy tick still counts: the arm stopped too close.
            error = self.range_error(moving=False)
            if error:
                return self.fail(error)
        return status


def _xy_of(target: Any, what: str) -> tuple:
    if isinstance(target, TileSpec):
        return tuple(target.origin_position)
    values = binding.float_list(target, (2, 3), what, allow_none=False)
    return values[0], values[1]


class DoMoveUpDown(TankMoveBehaviour):
    """Straight up or down to the z-level `z_level_pose` (a name or a function), keeping x, y and
    the orientation. RUNNING / SUCCESS / FAILURE as the base class; FAILURE for an unknown level."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, z_level_pose: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        if isinstance(z_level_pose, str):
            conditions.scene.lookup_z_level_pose(z_level_pose)   # a typo fails when the tree is built
        self.z_level_pose = z_level_pose
        self._parameters["z_level_pose"] = z_level_pose

    def update_when_ready(self) -> Status:
        level = _value(self.z_level_pose)
        z = self.tank_scene.lookup_z_level_pose(level)
        current = self.current_in_tank()
        return self.send(current[:2] + [z] + current[3:], cartesian=True)

    def range_applies(self) -> bool:
        return self._descending


class DoMovePoseAtTank(TankMoveBehaviour):
    """To the position of `logical_pose` (a TileSpec, [x, y] in the tank frame, or a function
    returning one) at the z-level `z_level_pose`, with `rotation_pose` (default: the tile's
    rotation; required for an [x, y]). A planned (collision-checked) path."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, logical_pose: Any, z_level_pose: Any = "hover",
                 rotation_pose: Any = None, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        self.logical_pose, self.z_level_pose, self.rotation_pose = logical_pose, z_level_pose, rotation_pose
        self._parameters.update(logical_pose=logical_pose, z_level_pose=z_level_pose)
        if rotation_pose is not None:
            self._parameters["rotation_pose"] = rotation_pose

    def update_when_ready(self) -> Status:
        target = _value(self.logical_pose)
        x, y = _xy_of(target, "logical_pose")
        z = self.tank_scene.lookup_z_level_pose(_value(self.z_level_pose))
        rotation = _value(self.rotation_pose)
        if rotation is None:
            if not isinstance(target, TileSpec):
                return self.fail(f"logical_pose {target!r} has no rotation: give rotation_pose")
            rotation = target.ee_rotation
        current = self.current_in_tank()
        rpy = (self.tank_scene.lookup_rotation(rotation, current[3:]) if isinstance(rotation, str)
               else binding.fill_none(binding.float_list(rotation, (3,), "rotation_pose"), current[3:], "rotation_pose"))
        return self.send([x, y, z] + list(rpy), cartesian=False)


class DoMoveXYAtTankFixedYOrientation(TankMoveBehaviour):
    """To the x, y of `logical_pose` (TileSpec, [x, y], or a function) at the z-level
    `z_level_pose`, keeping the current orientation (the yaw of the tile and the tilt): a
    straight line."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, logical_pose: Any, z_level_pose: Any = "hover",
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        self.logical_pose, self.z_level_pose = logical_pose, z_level_pose
        self._parameters.update(logical_pose=logical_pose, z_level_pose=z_level_pose)

    def update_when_ready(self) -> Status:
        x, y = _xy_of(_value(self.logical_pose), "logical_pose")
        z = self.tank_scene.lookup_z_level_pose(_value(self.z_level_pose))
        current = self.current_in_tank()
        return self.send([x, y, z] + current[3:], cartesian=True)


class DoRotateAtTankFixedPosition(TankMoveBehaviour):
    """To the rotation `rotation_pose` (a rotation name, [roll, pitch, yaw] with None, or a
    function returning either; None/null components keep their current values), in the tank
    frame, keeping the tip where it is."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, rotation_pose: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        if isinstance(rotation_pose, str):
            conditions.scene.lookup_rotation(rotation_pose)
        self.rotation_pose = rotation_pose
        self._parameters["rotation_pose"] = rotation_pose

    def update_when_ready(self) -> Status:
        rotation = _value(self.rotation_pose)
        current = self.current_in_tank()
        if isinstance(rotation, str):
            rpy = self.tank_scene.lookup_rotation(rotation, current[3:])
        else:
            rpy = binding.fill_none(binding.float_list(rotation, (3,), "rotation_pose"), current[3:], "rotation_pose")
        return self.send(current[:3] + list(rpy), cartesian=False)


# ====================================================================================== sensing
class _AsyncSensing(ConditionalBehaviour):
    """A camera capture, then work in a worker thread; RUNNING meanwhile, each step bounded."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 camera: Any, context: TaskContext, capture_timeout: float = 10.0, work_timeout: float = 30.0,
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.camera = camera
        self.context = context
        self.capture_timeout = float(capture_timeout)
        self.work_timeout = float(work_timeout)
        self._executor: Optional[ThreadPoolExecutor] = None
        self._capture: Optional[Future] = None
        self._work: Optional[Future] = None
        self._started = 0.0

    def initialise(self) -> None:
        super().initialise()
        self._capture = None
        self._work = None

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            for f in (self._capture, self._work):
                if f is not None:
                    f.cancel()   # a running worker finishes, but its result is ignored
            self._capture = self._work = None

    def shutdown(self) -> None:
        super().shutdown()
        if self._executor is not None:
            self._executor.shutdown(wait=False)
            self._executor = None

    def update_when_satisfied(self) -> Status:
        now = time.monotonic()
        if self._capture is None:
            if self.camera is None:
                return self.fail("no camera: the task manager was built without one")
            self._capture = self.camera.capture()
            self._started = now
            self.feedback_message = "capturing"
            return Status.RUNNING
        if self._work is None:
            if not self._capture.done():
                if now - self._started > self.capture_timeout:
                    self._capture.cancel()
                    return self.fail(f"no image from the camera within {self.capture_timeout:g} s")
                return Status.RUNNING
            try:
                frame = self._capture.result()
            except Exception as exc:  # noqa: BLE001
                return self.fail(f"capture failed: {type(exc).__name__}: {exc}")
            if self._executor is None:
                self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix=f"cgras_{self.name}")
            inputs = self.prepare(frame)
            self._work = self._executor.submit(self.work, frame, inputs)
            self._started = now
            self.feedback_message = "processing the image"
            return Status.RUNNING
        if not self._work.done():
            if now - self._started > self.work_timeout:
                self._work.cancel()
                return self.fail(f"image processing did not finish within {self.work_timeout:g} s")
            return Status.RUNNING
        try:
            result = self._work.result()
        except Exception as exc:  # noqa: BLE001
            return self.fail(f"image processing failed: {type(exc).__name__}: {exc}")
        return self.finish(result)

    # -- hooks ---------------------------------------------------------------------------
    def prepare(self, frame: Any) -> Any:
        """In the tick thread, when the frame arrived: what `work` needs besides the frame."""
        return None

    def work(self, frame: Any, inputs: Any) -> Any:
        """In the worker thread."""
        raise NotImplementedError

    def finish(self, result: Any) -> Status:
        """In the tick thread, with the worker's result."""
        return Status.SUCCESS


#: The commander's cell frame of the tank (cgras.cell.TANK_FRAME).
CELL_TANK_FRAME = "tank"


def apply_tank_pose(arm_commander: Any, scene: CGRASSceneModel) -> str:
    """Give the commander the scene's tank pose: the cell's ``tank`` frame and the tank's
    collision objects (walls, floor, tag plates) of its planning scene, when the commander knows
    the cell, and the app's custom frame `scene.tank_frame` (added or updated), so planning, /tf
    and frame-relative queries follow. Returns a note on what was done."""
    xyzrpy = scene.tank_pose_xyzrpy()
    notes = []
    if CELL_TANK_FRAME in arm_commander.list_cell_frames():
        arm_commander.set_cell_frame_pose(CELL_TANK_FRAME, scene.tank_pose())
        notes.append(f"cell frame '{CELL_TANK_FRAME}' and its collision objects moved")
    frame = scene.tank_frame
    if frame in arm_commander.list_custom_transforms():
        arm_commander.update_custom_transform_pose(frame, xyzrpy[:3], xyzrpy[3:])
        notes.append(f"custom frame '{frame}' updated")
    elif frame != CELL_TANK_FRAME:
        arm_commander.add_custom_transform(frame, xyzrpy[:3], xyzrpy[3:])
        notes.append(f"custom frame '{frame}' added")
    return "; ".join(notes)


class DoCalibrate(_AsyncSensing):
    """Calibrate the tank pose from the AprilTags in one camera image (see cgras.calibration).

    RUNNING while capturing and estimating (worker thread). SUCCESS: the scene's tank pose and the
    commander's tank frame are updated and the CalibrationResult is on the blackboard. FAILURE:
    the reason (no tags, too few, high reprojection error, implausible pose, no image) is recorded
    on the task; the scene keeps its previous tank pose.
    """

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 camera: Any, context: TaskContext, arm_commander: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, camera=camera, context=context, **kwargs)
        self.arm_commander = arm_commander
        self.result: Optional[CalibrationResult] = None

    def prepare(self, frame: Any) -> Any:
        scene = self.context.scene
        return dict(cell=scene.cell, min_tags=scene.calibration_min_tags,
                    max_reprojection_error_px=scene.calibration_max_error_px,
                    nominal_pose=scene.cell.tank_nominal_pose())

    def work(self, frame: Any, inputs: Any) -> CalibrationResult:
        return estimate_tank_pose(frame.rgb, frame.K, frame.camera_pose, inputs.pop("cell"), **inputs)

    def finish(self, result: CalibrationResult) -> Status:
        self.result = result
        self.context.set_calibration(result)
        if not result.success:
            return self.fail(f"calibration failed: {result.reason}")
        scene = self.context.scene
        scene.set_tank_pose(result.tank_pose, source=f"calibration: {result.summary()}")
        try:
            note = apply_tank_pose(self.arm_commander, scene)
        except Exception as exc:  # noqa: BLE001
            return self.fail(f"calibrated ({result.summary()}) but the commander's tank frame could not be "
                             f"updated: {type(exc).__name__}: {exc}")
        self.context.broadcast_abort(None)
        self.feedback_message = f"{result.summary()}; {note}"
        self.logger.info(self.feedback_message)
        return Status.SUCCESS


class DoCapture(_AsyncSensing):
    """Capture an image of the target tile and write it with its metadata to `output_dir`:
    ``<task id>/tile_<x>_<y>.png`` and ``.json`` (tile, end-effector pose in the tank and world
    frames, camera pose, tank pose, K, sim and wall time, task id). RUNNING while capturing and
    writing (worker thread); SUCCESS when both files exist; FAILURE with the reason otherwise."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 camera: Any, context: TaskContext, conditions: CGRASConditions, output_dir: str,
                 tile: Optional[Callable[[], tuple]] = None, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, camera=camera, context=context, **kwargs)
        if not isinstance(output_dir, str) or not output_dir:
            raise ValueError(f"DoCapture '{name}': output_dir must be a directory path, got {output_dir!r}")
        self.conditions = conditions
        self.output_dir = output_dir
        self.tile = tile or context.target_tile
        self.written: list[str] = []

    def describe_parameters(self) -> dict[str, str]:
        return {"output_dir": repr(self.output_dir), "tile": binding.describe(self.tile)}

    def prepare(self, frame: Any) -> Any:
        scene = self.context.scene
        tile = tuple(self.tile())
        ee_world = tf.xyzrpy_to_matrix(self.conditions.arm_commander.pose_in_frame_as_xyzrpy())
        return dict(tile=tile, task_id=self.context.task_id() or "no_task",
                    ee_in_tank=tf.matrix_to_xyzrpy(scene.world_to_tank(ee_world)).tolist(),
                    ee_in_world=tf.matrix_to_xyzrpy(ee_world).tolist(),
                    tank_pose=scene.tank_pose_xyzrpy(), tank_calibrated=scene.is_calibrated,
                    range_finder=self.context.range_reading())

    def work(self, frame: Any, inputs: Any) -> list:
        import cv2
        directory = os.path.join(self.output_dir, inputs["task_id"])
        os.makedirs(directory, exist_ok=True)
        stem = os.path.join(directory, f"tile_{inputs['tile'][0]}_{inputs['tile'][1]}")
        png = stem + ".png"
        if not cv2.imwrite(png, np.ascontiguousarray(frame.rgb[:, :, ::-1])):
            raise OSError(f"could not write {png}")
        metadata = {
            "task_id": inputs["task_id"],
            "tile": {"tile_x": inputs["tile"][0], "tile_y": inputs["tile"][1]},
            "image": os.path.basename(png),
            "stamp": frame.stamp,
            "wall_time": time.time(),
            "ee_pose_in_tank_xyzrpy": inputs["ee_in_tank"],
            "ee_pose_in_world_xyzrpy": inputs["ee_in_world"],
            "camera_frame": frame.frame_id,
            "camera_pose_in_world_xyzrpy": tf.matrix_to_xyzrpy(frame.camera_pose).tolist(),
            "K": np.asarray(frame.K).reshape(-1).tolist(),
            "tank_pose_in_world_xyzrpy": inputs["tank_pose"],
            "tank_calibrated": inputs["tank_calibrated"],
            "range_finder_m": inputs["range_finder"] if inputs["range_finder"] is None
            or math.isfinite(inputs["range_finder"]) else str(inputs["range_finder"]),
        }
        path = stem + ".json"
        tmp = path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as stream:
            json.dump(metadata, stream, indent=2)
        os.replace(tmp, path)
        return [png, path]

    def finish(self, result: list) -> Status:
        self.written.extend(result)
        self.feedback_message = f"wrote {result[0]}"
        return Status.SUCCESS


class BroadcastAbort(ConditionalBehaviour):
    """Broadcast the abort signal: the reason (the latest failure of the task) goes to the
    blackboard key `abort_signal` and the log; returns FAILURE so the task fails with it."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 context: TaskContext, what: str = "calibration failed", **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.context = context
        self.what = what

    def update_when_satisfied(self) -> Status:
        task = self.current_task()
        cause = getattr(task, "last_error", "") or self.what
        reason = f"ABORT SIGNAL BROADCAST: {cause}"
        self.context.broadcast_abort(reason)
        self.logger.error(reason)
        return self.fail(reason)
