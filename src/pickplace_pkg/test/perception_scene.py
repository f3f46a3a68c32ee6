"""A PyBullet scene for the perception tests: a dark belt, boxes and cylinders at known poses,
and a fixed overhead camera rendered with `arm_commander.sim.camera.Camera` (TinyRenderer), the
same renderer the sim's cameras use. Objects are placed by the test (exact truth), not simulated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Sequence, Tuple

import numpy as np

from arm_commander.geometry import transforms as tf
from arm_commander.sim.camera import Camera, PinholeModel
from arm_commander.sim.world import SimWorld
from pickplace.perception.config import BeltRegion, DetectorConfig, ObjectType, PerceptionConfig

BELT_Z = 0.80                     # belt top surface
BELT = BeltRegion(z=BELT_Z, x_min=-1.0, x_max=1.0, y_min=-0.25, y_max=0.25)
TYPES = [ObjectType("box", (0.10, 0.06, 0.05)), ObjectType("box", (0.08, 0.08, 0.04)),
         ObjectType("cylinder", (0.07, 0.07, 0.06))]
COLOURS = {"red": (0.8, 0.15, 0.15), "blue": (0.15, 0.25, 0.8), "green": (0.15, 0.65, 0.25),
           "yellow": (0.85, 0.8, 0.15)}
CAMERA_LINK = "overhead_camera_optical_frame"
MODEL = PinholeModel(width=640, height=480, vertical_fov_deg=45.0, near=0.1, far=3.0)


def perception_config(**tracker) -> PerceptionConfig:
    from pickplace.perception.config import TrackerConfig
    return PerceptionConfig(DetectorConfig(belt=BELT, object_types=list(TYPES)), TrackerConfig(**tracker))


def _mast_urdf(xyz: Sequence[float], rpy: Sequence[float]) -> str:
    return f"""<?xml version="1.0"?>
<robot name="camera_mast">
  <link name="world"/>
  <link name="{CAMERA_LINK}"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="{CAMERA_LINK}"/>
    <origin xyz="{' '.join(map(str, xyz))}" rpy="{' '.join(map(str, rpy))}"/></joint>
</robot>"""


@dataclass
class PlacedObject:
    name: str
    shape: str
    size: Tuple[float, float, float]
    body: int
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def top_centre(self) -> np.ndarray:
        return np.array([self.x, self.y, BELT_Z + self.size[2]])


class BeltScene:
    """The belt, its objects and the camera; `render()` gives (rgb, K, T_world_camera)."""

    def __init__(self, camera_xyz=(0.0, 0.0, BELT_Z + 1.0), tilt_deg: float = 0.0, model: PinholeModel = MODEL) -> None:
        # Optical frame looking down, image x along world +x; tilt: a pitch about world y.
        rpy = (math.pi, math.radians(tilt_deg), 0.0)
        self.world = SimWorld(_mast_urdf(camera_xyz, rpy), [], physics_dt=0.01, gravity=(0, 0, 0))
        c = self.world.client
        half = [(BELT.x_max - BELT.x_min) / 2, (BELT.y_max - BELT.y_min) / 2, 0.02]
        belt_shape = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=[0.22, 0.22, 0.24, 1])
        c.createMultiBody(0, -1, belt_shape, [0.0, 0.0, BELT_Z - 0.02])
        self.model = model
        self.camera = Camera(self.world, CAMERA_LINK, model)
        self.objects: Dict[str, PlacedObject] = {}

    def add(self, name: str, shape: str, size: Sequence[float], colour: str, x: float, y: float,
            yaw: float = 0.0) -> PlacedObject:
        c = self.world.client
        rgba = [*COLOURS[colour], 1.0]
        if shape == "box":
            half = [size[0] / 2, size[1] / 2, size[2] / 2]
            visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        else:
            visual = c.createVisualShape(c.GEOM_CYLINDER, radius=size[0] / 2, length=size[2], rgbaColor=rgba)
        body = c.createMultiBody(0, -1, visual, [x, y, BELT_Z + size[2] / 2])
        obj = PlacedObject(name, shape, tuple(float(s) for s in size), body)
        self.objects[name] = obj
        self.place(name, x, y, yaw)
        return obj

    def place(self, name: str, x: float, y: float, yaw: float = 0.0) -> None:
        obj = self.objects[name]
        obj.x, obj.y, obj.yaw = float(x), float(y), float(yaw)
        q = tf.rpy_to_quaternion([0.0, 0.0, yaw])
        self.world.client.resetBasePositionAndOrientation(obj.body, [x, y, BELT_Z + obj.size[2] / 2], q.tolist())

    def remove(self, name: str) -> None:
        self.world.client.removeBody(self.objects.pop(name).body)

    def camera_pose(self) -> np.ndarray:
        origin, rotation = self.world.link_pose(CAMERA_LINK)
        return tf.make_transform(origin, rotation)

    def render(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.camera.render(), np.array(self.model.K()).reshape(3, 3), self.camera_pose()

    def close(self) -> None:
        self.world.close()
