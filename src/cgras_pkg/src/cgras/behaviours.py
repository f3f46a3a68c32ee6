"""The CGRAS behaviours (report section 5.4, table of behaviour classes, and appendix A.2).

Moves at the tank (`TankMoveBehaviour` and its four subclasses `DoMoveUpDown`,
`DoMovePoseAtTank`, `DoMoveXYAtTankFixedYOrientation`, `DoRotateAtTankFixedPosition`) are in
:mod:`cgras.tank_moves` and re-exported here.

Sensing (ConditionalBehaviour subclasses, non-blocking: RUNNING while the camera future or the
worker thread is busy, each bounded by a timeout):

* `DoCalibrate`: capture at home, detect the AprilTags, estimate the tank pose in a worker
  thread (and save the image, with an output directory: ``<task id>/calibration.png``); SUCCESS
  after updating the scene's tank pose and the commander's tank (cell frame, collision objects,
  custom frame); FAILURE with the calibration's reason.
* `DoCapture`: capture an image of the target tile and write PNG + JSON metadata.
* `BroadcastAbort`: writes the abort signal (blackboard) and fails with the reason.
"""
from __future__ import annotations

import json
import math
import os
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import replace
from typing import Any, Callable, Optional, Union

import numpy as np
from py_trees.common import Status

from arm_commander.geometry import transforms as tf
from cgras.calibration import CalibrationResult, estimate_tank_pose
from cgras.conditions import CGRASConditions, TaskContext
from cgras.scene import CGRASSceneModel
from cgras.tank_moves import (
    DoMovePoseAtTank,
    DoMoveUpDown,
    DoMoveXYAtTankFixedYOrientation,
    DoRotateAtTankFixedPosition,
    TankMoveBehaviour,
)
from task_trees.behaviours import binding
from task_trees.behaviours.base import ConditionalBehaviour, Policy
from task_trees.behaviours.conditions import Condition, ConditionForm

__all__ = ["TankMoveBehaviour", "DoMoveUpDown", "DoMovePoseAtTank", "DoMoveXYAtTankFixedYOrientation",
           "DoRotateAtTankFixedPosition", "DoCalibrate", "DoCapture", "BroadcastAbort", "apply_tank_pose"]

Form = Union[ConditionForm, Condition]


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
            self._capture.add_done_callback(lambda _f: self.wake_tree())   # tick as soon as it is in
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
            self._work.add_done_callback(lambda _f: self.wake_tree())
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
    on the task; the scene keeps its previous tank pose. With `output_dir`, the image is saved as
    ``<output_dir>/<task id>/calibration.png`` (the result's `image_path`; a failed write only
    leaves the path empty: the calibration does not depend on it).
    """

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 camera: Any, context: TaskContext, arm_commander: Any, output_dir: Optional[str] = None,
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, camera=camera, context=context, **kwargs)
        self.arm_commander = arm_commander
        self.output_dir = output_dir or None
        self.result: Optional[CalibrationResult] = None

    def prepare(self, frame: Any) -> Any:
        scene = self.context.scene
        return dict(cell=scene.cell, min_tags=scene.calibration_min_tags,
                    max_reprojection_error_px=scene.calibration_max_error_px,
                    nominal_pose=scene.cell.tank_nominal_pose(), task_id=self.context.task_id() or "no_task")

    def work(self, frame: Any, inputs: Any) -> CalibrationResult:
        task_id = inputs.pop("task_id")
        result = estimate_tank_pose(frame.rgb, frame.K, frame.camera_pose, inputs.pop("cell"), **inputs)
        path = self._save(frame, task_id) if self.output_dir else ""
        return replace(result, image_path=path) if path else result

    def _save(self, frame: Any, task_id: str) -> str:
        """The calibration image as PNG (worker thread); its path, "" if it could not be written."""
        import cv2
        assert self.output_dir is not None
        path = os.path.join(self.output_dir, task_id, "calibration.png")
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            if cv2.imwrite(path, np.ascontiguousarray(frame.rgb[:, :, ::-1])):
                return path
        except (OSError, cv2.error) as exc:
            self.logger.warning(f"calibration image not saved to {path}: {exc}")
        return ""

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

    #: it neither moves the arm nor changes the scene: the move after it is planned during the
    #: move before it (task_trees.behaviours.plan_ahead)
    plan_ahead_transparent = True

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
