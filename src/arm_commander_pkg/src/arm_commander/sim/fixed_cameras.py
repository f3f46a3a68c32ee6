"""Fixed cameras of the cell (not on the arm): an overhead camera looking at a work surface.

A cell description names them in its extras under ``cameras`` (the platform reads this key;
the rest of the extras is the application's)::

    cameras:
      overhead:
        parent: world                     # a frame of the cell (or its root)
        pose: [0.0, -0.7, 1.6, 3.1416, 0.0, -1.5708]   # the optical frame in the parent
        optical_frame: overhead_camera_optical_frame    # default <name>_optical_frame
        width: 640
        height: 480
        vertical_fov_deg: 60.0
        near: 0.05
        far: 4.0
        rate: 10.0                        # frames a second published by the driver node

The optical frame follows REP-103 (z forward, x right, y down in the image). The simulator
renders from the parent frame's pose in the built world (true pose, following
`SimDriver.move_cell_frame`) times ``pose``; the driver node puts parent -> optical frame on /tf.
"""
from __future__ import annotations

from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from arm_commander.geometry.poses import pose_matrix
from arm_commander.sim.camera import Camera, PinholeModel
from arm_commander.sim.listener import CapturedImage
from arm_commander.validation.config_loader import ConfigError, from_mapping, spec

__all__ = ["FixedCameraSpec", "fixed_camera_specs", "build_fixed_cameras", "render_into", "CAMERAS_EXTRA"]

#: The key of the cell description's extras the platform reads fixed cameras from.
CAMERAS_EXTRA = "cameras"


@dataclass(frozen=True)
class FixedCameraSpec:
    """One fixed camera (see the module docstring); ``name`` is its key under ``cameras``."""

    pose: Tuple[float, float, float, float, float, float]
    parent: str = ""
    optical_frame: str = ""
    width: int = spec(640, positive=True)
    height: int = spec(480, positive=True)
    vertical_fov_deg: float = spec(60.0, positive=True, maximum=179.0)
    near: float = spec(0.05, positive=True)
    far: float = spec(5.0, positive=True)
    rate: float = spec(10.0, non_negative=True, maximum=100.0)
    name: str = ""

    def check(self) -> None:
        if not self.far > self.near:
            raise ValueError(f"far: must exceed near ({self.near}), got {self.far!r}")

    @property
    def model(self) -> PinholeModel:
        """The camera's pinhole model."""
        return PinholeModel(self.width, self.height, self.vertical_fov_deg, self.near, self.far)

    def pose_in_parent(self) -> np.ndarray:
        """T_parent_optical (4x4)."""
        return pose_matrix(list(self.pose), f"camera {self.name!r} pose")


def fixed_camera_specs(cell: Optional[Any]) -> Dict[str, FixedCameraSpec]:
    """The fixed cameras of a cell description (none without a cell or a ``cameras`` extra);
    ConfigError naming the cell's source and the key for a bad entry or an unknown parent."""
    if cell is None:
        return {}
    raw = dict(getattr(cell, "extras", {}) or {}).get(CAMERAS_EXTRA) or {}
    source = getattr(cell, "source", "<cell>")
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: extras.{CAMERAS_EXTRA}: expected a mapping of camera name -> camera, "
                          f"got {type(raw).__name__}")
    known = {cell.root, *cell.frame_names()}
    cameras: Dict[str, FixedCameraSpec] = {}
    for name, entry in raw.items():
        where = f"extras.{CAMERAS_EXTRA}.{name}"
        if not isinstance(entry, dict):
            raise ConfigError(f"{source}: {where}: expected a mapping, got {type(entry).__name__}")
        cam = from_mapping(FixedCameraSpec, {**entry, "name": str(name)}, source=source, path=where)
        parent = cam.parent or cell.root
        if parent not in known:
            raise ConfigError(f"{source}: {where}.parent: unknown frame {parent!r} (frames: {sorted(known)})")
        try:
            cam.pose_in_parent()
        except ValueError as exc:
            raise ConfigError(f"{source}: {where}.pose: {exc}") from None
        cameras[str(name)] = FixedCameraSpec(cam.pose, parent, cam.optical_frame or f"{name}_optical_frame",
                                             cam.width, cam.height, cam.vertical_fov_deg, cam.near, cam.far,
                                             cam.rate, str(name))
    return cameras


def build_fixed_cameras(world: Any, bodies: Any, specs: Dict[str, FixedCameraSpec],
                        post_processors: Any = ()) -> Dict[str, Camera]:
    """A Camera per spec rendering from its parent frame's pose in the built world (``bodies``:
    the CellBodies, whose frame poses follow moved frames) times the spec's pose."""
    cameras: Dict[str, Camera] = {}
    for name, cam in specs.items():
        offset = cam.pose_in_parent()

        def pose(parent: str = cam.parent, offset: np.ndarray = offset) -> Tuple[np.ndarray, np.ndarray]:
            T = bodies.frame_pose(parent) @ offset
            return T[:3, 3].copy(), T[:3, :3].copy()
        cameras[name] = Camera(world, cam.optical_frame, cam.model, post_processors, pose=pose)
    return cameras


def render_into(future: Future, time: float, camera: Camera) -> None:
    """Render one frame of ``camera`` (simulation thread) into ``future`` as a CapturedImage."""
    if future.set_running_or_notify_cancel():
        try:
            future.set_result(CapturedImage(time, camera.render(), camera.model, camera.frame))
        except Exception as exc:  # the caller's future carries the failure
            future.set_exception(exc)
