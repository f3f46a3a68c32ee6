"""Sensor interfaces of the CGRAS behaviours: the end-effector camera and the range finder.

* `Camera`: ``capture()`` returns at once a `concurrent.futures.Future` of a `CameraFrame`
  (RGB image, intrinsics K, the camera's world pose at capture, time). Behaviours poll the future
  on their ticks, so a capture never blocks the tree. `SimDriverCamera` implements it in-process
  over the PyBullet SimDriver; the ROS implementation (a CaptureImage service client + TF) lives
  in a `ros_` module of the ROS edge.
* The range finder: behaviours read the latest distance from the blackboard key
  ``<manager namespace>/range_finder`` (metres). Whoever hears the sensor writes it: a ROS
  subscriber at the edge, or in-process `RangeFinderBlackboardWriter.on_range`, a
  DriverListener-compatible callback of the SimDriver.
"""
from __future__ import annotations

import math
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any, Callable, NamedTuple, Optional, Protocol, runtime_checkable

import numpy as np
import py_trees
from py_trees.common import Access

from arm_commander.geometry import transforms as tf
from cgras.conditions import RANGE_FINDER_KEY

__all__ = ["CameraFrame", "Camera", "SimDriverCamera", "commander_link_pose", "RangeFinderBlackboardWriter",
           "RangeReading"]

CAMERA_FRAME = "camera_optical_frame"


@dataclass(frozen=True)
class CameraFrame:
    """One image of the end-effector camera.

    rgb: (H, W, 3) uint8. K: 3x3 intrinsics (undistorted image). camera_pose: T_world_camera of
    the optical frame (REP-103: z forward, x right, y down) when the image was taken.
    stamp: robot/sim time [s]. frame_id: the optical frame's name.
    """

    rgb: np.ndarray = field(repr=False)
    K: np.ndarray
    camera_pose: np.ndarray
    stamp: float
    frame_id: str = CAMERA_FRAME


@runtime_checkable
class Camera(Protocol):
    """A camera whose capture never blocks: the Future completes with a CameraFrame (or an
    exception saying why there is no image)."""

    def capture(self) -> "Future[CameraFrame]":
        ...


def commander_link_pose(arm_commander: Any, link: str = CAMERA_FRAME) -> np.ndarray:
    """T_world_link from the commander's forward kinematics of the current joint state."""
    return tf.xyzrpy_to_matrix(arm_commander.pose_in_frame_as_xyzrpy(link_name=link))


class SimDriverCamera:
    """`Camera` over an in-process `arm_commander.sim.driver.SimDriver` (anything whose
    ``capture()`` returns a Future of a CapturedImage with ``rgb``, ``model.K()``, ``time`` and
    ``frame``). The camera pose comes from `camera_pose_fn()` (e.g. `commander_link_pose` over
    the GeneralCommander: forward kinematics at capture time), evaluated when the frame arrives."""

    def __init__(self, driver: Any, camera_pose_fn: Callable[[], np.ndarray]) -> None:
        if not callable(getattr(driver, "capture", None)):
            raise TypeError(f"SimDriverCamera: {driver!r} has no capture()")
        self.driver = driver
        self.camera_pose_fn = camera_pose_fn

    def capture(self) -> "Future[CameraFrame]":
        result: Future = Future()
        source = self.driver.capture()

        def done(f: Future) -> None:
            try:
                image = f.result()
                frame = CameraFrame(np.asarray(image.rgb), np.asarray(image.model.K(), dtype=float).reshape(3, 3),
                                    np.asarray(self.camera_pose_fn(), dtype=float), float(image.time),
                                    str(image.frame))
            except Exception as exc:  # noqa: BLE001 - delivered to the waiting behaviour
                result.set_exception(exc)
            else:
                result.set_result(frame)
        source.add_done_callback(done)
        return result


class RangeReading(NamedTuple):
    """A range-finder reading on the blackboard: the distance [m] and the robot time [s] of its
    measurement (None: unknown), so that it is compared with the arm's pose of the same instant."""

    distance: float
    stamp: Optional[float] = None


class RangeFinderBlackboardWriter:
    """Writes range readings to ``<namespace>/range_finder`` (the key the behaviours read).

    Its ``on_range(time, distance)`` has the SimDriver listener's signature, so an in-process
    core can forward its driver's readings; a ROS subscriber calls ``write(distance)``."""

    def __init__(self, namespace: str) -> None:
        self.namespace = namespace
        self._client = py_trees.blackboard.Client(name=f"range_finder_writer{namespace.replace('/', '_')}",
                                                  namespace=namespace)
        self._client.register_key(key=RANGE_FINDER_KEY, access=Access.WRITE)
        self.count = 0

    def write(self, distance: float, stamp: Optional[float] = None) -> None:
        """Write a reading and the robot time it was taken at (None: unknown), as a RangeReading."""
        self._client.set(RANGE_FINDER_KEY, RangeReading(float(distance), None if stamp is None else float(stamp)))
        self.count += 1

    def on_range(self, time: float, distance: float) -> None:  # noqa: A002 (DriverListener signature)
        self.write(distance if not math.isnan(distance) else math.inf, time)
