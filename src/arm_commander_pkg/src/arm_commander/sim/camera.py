"""The cameras: a pinhole model (CameraInfo K / P) and PyBullet rendering.

The image is rendered with ER_TINY_RENDERER (works in DIRECT mode, no GPU) from the link
`frame` (the end-effector camera) or from a pose a function gives (a fixed camera of the cell,
`arm_commander.sim.fixed_cameras`), a REP-103 optical frame: z forward, x right, y down in the
image. Application effects on the image (sim plug-ins, see `arm_commander.sim.plugins`) get the rendered frame with its
depth buffer and return the processed image.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from arm_commander.sim.plugins import RenderedImage
from arm_commander.sim.world import SimWorld


@dataclass(frozen=True)
class PinholeModel:
    """Ideal pinhole camera: square pixels, principal point at the image centre, no distortion."""

    width: int
    height: int
    vertical_fov_deg: float
    near: float
    far: float

    @property
    def fy(self) -> float:
        return (self.height / 2.0) / math.tan(math.radians(self.vertical_fov_deg) / 2.0)

    @property
    def fx(self) -> float:
        return self.fy

    @property
    def cx(self) -> float:
        # OpenCV/ROS pixel coordinates put pixel centres on integers: the optical axis, at the
        # middle of the image plane, is at (width - 1) / 2.
        return (self.width - 1) / 2.0

    @property
    def cy(self) -> float:
        return (self.height - 1) / 2.0

    def K(self) -> Tuple[float, ...]:
        """Row-major 3x3 intrinsic matrix (sensor_msgs/CameraInfo.K)."""
        return (self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)

    def P(self) -> Tuple[float, ...]:
        """Row-major 3x4 projection matrix of a monocular camera (CameraInfo.P)."""
        return (self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0)

    def project(self, point_in_optical_frame: Sequence[float]) -> Tuple[float, float]:
        """Pixel (u, v) of a point given in the optical frame (z > 0)."""
        x, y, z = point_in_optical_frame
        return self.fx * x / z + self.cx, self.fy * y / z + self.cy


class Camera:
    """Renders RGB images from a robot link or a given optical-frame pose."""

    def __init__(self, world: SimWorld, frame: str, model: PinholeModel,
                 post_processors: Sequence[Callable[[RenderedImage], np.ndarray]] = (),
                 pose: Optional[Callable[[], Tuple[np.ndarray, np.ndarray]]] = None):
        """``post_processors``: functions from a RenderedImage to the processed RGB, in order.
        ``pose``: a function giving the optical frame's world (position, rotation) at render
        time; by default the pose of the robot link ``frame``."""
        if pose is None:
            world.link_pose(frame)  # KeyError naming the link now rather than at the first capture
        self._pose = pose if pose is not None else (lambda: world.link_pose(frame))
        self.world = world
        self.frame = frame
        self.model = model
        self.post_processors = tuple(post_processors)
        m = model
        self._projection = world.client.computeProjectionMatrixFOV(
            fov=m.vertical_fov_deg, aspect=m.width / m.height, nearVal=m.near, farVal=m.far)
        u = (np.arange(m.width) - m.cx) / m.fx
        v = (np.arange(m.height) - m.cy) / m.fy
        # Direction of each pixel's ray in the optical frame, scaled to unit optical depth.
        self._rays = np.stack(list(np.meshgrid(u, v)) + [np.ones((m.height, m.width))], axis=-1)

    def render(self) -> np.ndarray:
        """One RGB frame, shape (height, width, 3), uint8."""
        w = self.world
        m = self.model
        origin, rotation = self._pose()
        forward, down = rotation[:, 2], rotation[:, 1]
        view = w.client.computeViewMatrix(origin.tolist(), (origin + forward).tolist(), (-down).tolist())
        for body, link, _ in w.hidden_in_renders:
            w.client.changeVisualShape(body, link, rgbaColor=[0, 0, 0, 0])
        try:
            _, _, rgba, depth, _ = w.client.getCameraImage(
                m.width, m.height, viewMatrix=view, projectionMatrix=self._projection,
                renderer=w.client.ER_TINY_RENDERER, flags=w.client.ER_NO_SEGMENTATION_MASK)
        finally:
            for body, link, colour in w.hidden_in_renders:
                w.client.changeVisualShape(body, link, rgbaColor=list(colour))
        rgb = np.reshape(np.asarray(rgba, dtype=np.uint8), (m.height, m.width, 4))[:, :, :3]
        if not self.post_processors:
            return np.ascontiguousarray(rgb)
        depth_buffer = np.reshape(np.asarray(depth, dtype=np.float64), (m.height, m.width))
        # OpenGL depth buffer -> distance along the optical axis.
        z = m.far * m.near / (m.far - (m.far - m.near) * depth_buffer)
        image = np.ascontiguousarray(rgb)
        for process in self.post_processors:
            image = np.ascontiguousarray(process(RenderedImage(image, z, origin, rotation, self._rays)))
        return image
