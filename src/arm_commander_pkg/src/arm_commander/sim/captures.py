"""Camera captures of the SimDriver (a mixin): the arm camera and the cell's fixed cameras.

Each capture is queued for the simulation thread, which renders at its next step; the caller
gets a Future of a CapturedImage stamped with the sim time of that step.
"""
from __future__ import annotations

from concurrent.futures import Future
from typing import Any, Dict, Optional

from arm_commander.sim.camera import Camera
from arm_commander.sim.fixed_cameras import FixedCameraSpec, render_into
from arm_commander.sim.listener import CapturedImage
from arm_commander.validation.checks import short_repr

__all__ = ["CameraCaptures"]


class CameraCaptures:
    """The capture calls of `SimDriver` (thread-safe, never blocking)."""

    # Set by the driver's constructor.
    camera: Optional[Camera]
    fixed_cameras: Dict[str, Camera]
    _fixed_specs: Dict[str, FixedCameraSpec]
    _requests: Any
    config: Any
    time: float

    def capture(self) -> "Future[CapturedImage]":
        """Render one camera frame at the next step (the Future fails if there is no camera)."""
        future: Future = Future()
        if self.camera is None:
            future.set_exception(RuntimeError(f"no camera: camera.frame {self.config.camera.frame!r} "
                                              "is empty or not a link of the robot"))
            return future

        camera = self.camera
        self._requests.put(lambda: render_into(future, self.time, camera))
        return future

    def fixed_camera_specs(self) -> Dict[str, FixedCameraSpec]:
        """The cell's fixed cameras by name (`arm_commander.sim.fixed_cameras`)."""
        return dict(self._fixed_specs)

    def capture_camera(self, name: str) -> "Future[CapturedImage]":
        """Render one frame of the cell's fixed camera ``name`` at the next step (the Future
        fails with a KeyError naming the known cameras for an unknown name)."""
        future: Future = Future()
        camera = self.fixed_cameras.get(name) if isinstance(name, str) else None
        if camera is None:
            known = sorted(self.fixed_cameras)
            future.set_exception(KeyError(f"no fixed camera {short_repr(name)} (cameras: {known})"))
            return future
        self._requests.put(lambda: render_into(future, self.time, camera))
        return future
