"""The end-effector camera: a pinhole model (CameraInfo K / P) and PyBullet rendering.

The image is rendered with ER_TINY_RENDERER (works in DIRECT mode, no GPU) from the link
`frame`, a REP-103 optical frame: z forward, x right, y down in the image. The tiny renderer
draws translucent surfaces opaque, so the water surface is hidden from the camera and water is
applied as a tint instead: each pixel fades towards the water colour by 1 - exp(-k * L), L
being the length of its line of sight that runs under water inside the tank.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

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


@dataclass(frozen=True)
class WaterVolume:
    """Water in the tank: a box of inner_size x water_depth on the tank floor (tank frame z=0)."""

    world_from_tank: np.ndarray     # 4x4
    inner_size: Tuple[float, float]
    depth: float
    rgb: Tuple[float, float, float]  # 0..1
    attenuation_per_m: float


class Camera:
    """Renders RGB images from a robot link."""

    def __init__(self, world: SimWorld, frame: str, model: PinholeModel,
                 water: Optional[WaterVolume] = None):
        world.link_pose(frame)  # KeyError naming the link now rather than at the first capture
        self.world = world
        self.frame = frame
        self.model = model
        self.water = water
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
        origin, rotation = w.link_pose(self.frame)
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
        if self.water is None or self.water.attenuation_per_m <= 0:
            return np.ascontiguousarray(rgb)
        depth_buffer = np.reshape(np.asarray(depth, dtype=np.float64), (m.height, m.width))
        return self._tint(rgb, depth_buffer, origin, rotation)

    def _tint(self, rgb, depth_buffer, origin, rotation) -> np.ndarray:
        m, water = self.model, self.water
        # OpenGL depth buffer -> distance along the optical axis.
        z = m.far * m.near / (m.far - (m.far - m.near) * depth_buffer)
        points_optical = self._rays * z[..., None]
        tank_from_world = np.linalg.inv(water.world_from_tank)
        rot = tank_from_world[:3, :3] @ rotation
        cam = tank_from_world[:3, :3] @ origin + tank_from_world[:3, 3]
        points = points_optical @ rot.T + cam                      # in the tank frame
        length = np.linalg.norm(points - cam, axis=-1)
        half_x, half_y = water.inner_size[0] / 2, water.inner_size[1] / 2
        inside = (np.abs(points[..., 0]) <= half_x) & (np.abs(points[..., 1]) <= half_y)
        below = points[..., 2] < water.depth
        rise = points[..., 2] - cam[2]
        safe_rise = np.where(np.abs(rise) > 1e-12, rise, 1e-12)
        cam_in_water = abs(cam[0]) <= half_x and abs(cam[1]) <= half_y and 0.0 <= cam[2] < water.depth
        if cam_in_water:
            # From the lens to the point, or to where the sight line leaves through the surface.
            fraction = np.where(below, 1.0, np.clip((water.depth - cam[2]) / safe_rise, 0.0, 1.0))
        else:
            # Only the part below the surface of a sight line ending in the water counts.
            fraction = np.where(inside & below & (rise < 0),
                                np.clip((points[..., 2] - water.depth) / safe_rise, 0.0, 1.0), 0.0)
        path = length * fraction
        alpha = (1.0 - np.exp(-water.attenuation_per_m * path))[..., None]
        colour = np.asarray(water.rgb, dtype=np.float64) * 255.0
        tinted = rgb.astype(np.float64) * (1.0 - alpha) + colour * alpha
        return np.clip(np.rint(tinted), 0, 255).astype(np.uint8)
