"""Scene objects <-> arm_commander_pkg/SceneObject: the shape table the commander node and its
clients share, and the message of a planning-library shape at a pose."""
from __future__ import annotations

from typing import Optional

import numpy as np
from arm_commander_pkg.msg import SceneObject
from geometry_msgs.msg import PoseStamped

from arm_commander.planning.collision import Box, Cylinder, Sphere
from arm_commander.ros.convert import pose_from_matrix

__all__ = ["SHAPE_TYPES", "TYPE_OF_SHAPE", "scene_object_msg"]

#: SceneObject.type -> shape name (as in SceneObjectInfo.shape), and back.
SHAPE_TYPES = {SceneObject.BOX: "box", SceneObject.SPHERE: "sphere", SceneObject.CYLINDER: "cylinder",
               SceneObject.MESH: "mesh"}
TYPE_OF_SHAPE = {v: k for k, v in SHAPE_TYPES.items()}


def scene_object_msg(name: str, shape, pose: np.ndarray, frame: Optional[str], rgba=None) -> SceneObject:
    """The SceneObject of a Box / Sphere / Cylinder / Mesh at ``pose`` (4x4) in ``frame``
    (None: the planning frame), drawn in ``rgba`` (None: the default)."""
    obj = SceneObject(name=name, rgba=list(rgba or ()))
    if isinstance(shape, Box):
        obj.type, obj.dimensions = SceneObject.BOX, list(shape.size)
    elif isinstance(shape, Sphere):
        obj.type, obj.dimensions = SceneObject.SPHERE, [shape.radius]
    elif isinstance(shape, Cylinder):
        obj.type, obj.dimensions = SceneObject.CYLINDER, [shape.radius, shape.length]
    else:
        obj.type, obj.mesh_path = SceneObject.MESH, shape.path
        obj.mesh_scale, obj.convex = list(shape.scale), shape.convex
    obj.pose = PoseStamped(pose=pose_from_matrix(pose))
    obj.pose.header.frame_id = frame or ""
    return obj
