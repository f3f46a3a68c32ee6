"""PyBullet bodies of a cell description: one static body per object.

`build_cell` creates them in a given client and returns their body ids by object name, so the
driver can name contacts ("camera_housing touched table") and plug-ins can find a body.

======================  ==============================================================
object                  body
======================  ==============================================================
Box, Sphere, Cylinder   the primitive; collision and/or visual shape per its flags
Mesh                    the mesh file (PyBullet's convex hull for collision)
TexturedQuad            a textured OBJ written into `mesh_dir`, visual only
TexturedMesh            the OBJ with its image applied (collision: its convex hull)
======================  ==============================================================

`move_frame` moves a frame afterwards (a fixture put somewhere else): every frame below it and
every object hanging on them move rigidly with it.

Frames are placed at their true poses (``T_parent_true = pose @ true_offset``, the simulator's
reality) unless ``use_true_pose`` is False. A visual-only body has no collision shape, so the
range finder's beam passes through it; a collision-only body is drawn fully transparent.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Optional, Tuple

import numpy as np
import pybullet

from arm_commander.cell import description as d
from arm_commander.cell.textures import textured_quad_mesh
from arm_commander.geometry.transforms import matrix_to_pose

__all__ = ["CellBodies", "build_cell", "move_frame"]


@dataclass(frozen=True, eq=False)
class CellBodies:
    """Ids of a cell's bodies in one PyBullet client.

    Attributes:
        client_id: the PyBullet client the bodies live in.
        bodies: body id by object name.
        collision_names: names of the bodies that have collision geometry.
        description: the cell they were built from.
        frame_poses: world pose of every frame (root included) as built (true or nominal).
    """

    client_id: int
    bodies: Dict[str, int]
    collision_names: Tuple[str, ...]
    description: d.CellDescription = field(repr=False)
    frame_poses: Dict[str, np.ndarray] = field(repr=False)

    def body_id(self, name: str) -> int:
        """Body id of `name`; KeyError listing the known names if there is no such body."""
        try:
            return self.bodies[name]
        except KeyError:
            raise KeyError(f"no cell body named {name!r} (known: {sorted(self.bodies)})") from None

    def collision_bodies(self) -> Dict[str, int]:
        """Body id by name of every body a robot can collide with."""
        return {name: self.bodies[name] for name in self.collision_names}

    def name_of(self, body_id: int) -> str:
        """Name of the cell body with id `body_id`; KeyError if it is not a cell body."""
        for name, bid in self.bodies.items():
            if bid == body_id:
                return name
        raise KeyError(f"body id {body_id!r} is not a cell body")

    def frame_pose(self, name: str) -> np.ndarray:
        """World pose of frame `name` as built."""
        try:
            return self.frame_poses[name].copy()
        except KeyError:
            raise KeyError(f"no cell frame {name!r} (known: {sorted(self.frame_poses)})") from None


def _collision_shape(client: int, shape: d.Shape) -> int:
    if isinstance(shape, d.Box):
        return pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[s / 2 for s in shape.size],
                                             physicsClientId=client)
    if isinstance(shape, d.Sphere):
        return pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=shape.radius, physicsClientId=client)
    if isinstance(shape, d.Cylinder):
        return pybullet.createCollisionShape(pybullet.GEOM_CYLINDER, radius=shape.radius, height=shape.length,
                                             physicsClientId=client)
    if isinstance(shape, (d.Mesh, d.TexturedMesh)):
        return pybullet.createCollisionShape(pybullet.GEOM_MESH, fileName=shape.path, meshScale=list(shape.scale),
                                             physicsClientId=client)
    raise ValueError(f"{type(shape).__name__} has no collision geometry")


def _visual_shape(client: int, shape: d.Shape, rgba, mesh_dir: Path) -> int:
    colour = list(rgba)
    if isinstance(shape, d.Box):
        return pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=[s / 2 for s in shape.size],
                                          rgbaColor=colour, physicsClientId=client)
    if isinstance(shape, d.Sphere):
        return pybullet.createVisualShape(pybullet.GEOM_SPHERE, radius=shape.radius, rgbaColor=colour,
                                          physicsClientId=client)
    if isinstance(shape, d.Cylinder):
        return pybullet.createVisualShape(pybullet.GEOM_CYLINDER, radius=shape.radius, length=shape.length,
                                          rgbaColor=colour, physicsClientId=client)
    if isinstance(shape, d.Mesh):
        return pybullet.createVisualShape(pybullet.GEOM_MESH, fileName=shape.path, meshScale=list(shape.scale),
                                          rgbaColor=colour, physicsClientId=client)
    if isinstance(shape, d.TexturedMesh):
        return pybullet.createVisualShape(pybullet.GEOM_MESH, fileName=shape.path, meshScale=list(shape.scale),
                                          physicsClientId=client)
    obj = textured_quad_mesh(mesh_dir, shape.size, shape.texture)
    return pybullet.createVisualShape(pybullet.GEOM_MESH, fileName=str(obj), physicsClientId=client)


def _apply_texture(client: int, body: int, image: str) -> None:
    # The MTL names the texture, but not every PyBullet renderer path honours map_Kd; setting it
    # explicitly makes TinyRenderer and the OpenGL GUI agree.
    texture = pybullet.loadTexture(str(image), physicsClientId=client)
    if texture < 0:
        raise RuntimeError(f"PyBullet client {client}: cannot load texture {image}")
    pybullet.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=client)


def _object_body(client: int, obj: d.CellObject, T_world: np.ndarray, mesh_dir: Path) -> int:
    collision = _collision_shape(client, obj.shape) if obj.collision else -1
    visual = _visual_shape(client, obj.shape, obj.rgba, mesh_dir) if obj.visual else -1
    position, quaternion = matrix_to_pose(T_world)
    body = pybullet.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
                                    basePosition=position.tolist(), baseOrientation=quaternion.tolist(),
                                    physicsClientId=client)
    if body < 0:
        raise RuntimeError(f"PyBullet client {client}: cannot create the body of object {obj.name!r}")
    if obj.visual and isinstance(obj.shape, d.TEXTURED_SHAPES):
        _apply_texture(client, body, obj.shape.texture)
    elif not obj.visual:
        # PyBullet draws a body without a visual shape from its collision shape; alpha 0 is what
        # every renderer skips.
        pybullet.changeVisualShape(body, -1, rgbaColor=[0, 0, 0, 0], physicsClientId=client)
    return body


def build_cell(client_id: int, cell: d.CellDescription, mesh_dir: str | Path, use_true_pose: bool = True,
               root_pose: Optional[np.ndarray] = None) -> CellBodies:
    """Creates the cell's static bodies in PyBullet client `client_id`.

    Args:
        client_id: a connected PyBullet client (DIRECT or GUI).
        cell: the cell description.
        mesh_dir: directory for generated meshes of textured quads (created if missing; files
            are reused across calls).
        use_true_pose: place frames at their true poses (the simulator's reality) rather than
            the nominal ones.
        root_pose: world pose of the description's root (default: identity, the root is the world).
    """
    if not pybullet.isConnected(physicsClientId=client_id):
        raise ValueError(f"PyBullet client {client_id!r} is not connected")
    root = np.eye(4) if root_pose is None else np.asarray(root_pose, dtype=float)
    frames = {cell.root: root}
    for frame in cell.frames:
        frames[frame.name] = frames[frame.parent] @ frame.pose_in_parent(use_true_pose)
    bodies: Dict[str, int] = {}
    for obj in cell.objects:
        bodies[obj.name] = _object_body(client_id, obj, frames[obj.frame] @ obj.pose, Path(mesh_dir))
    collision = tuple(o.name for o in cell.objects if o.collision)
    return CellBodies(client_id, bodies, collision, cell, frames)


def _subtree(cell: d.CellDescription, name: str) -> set:
    """`name` and every frame below it."""
    below = {name}
    for frame in cell.frames:  # a frame comes after its parent in the description
        if frame.parent in below:
            below.add(frame.name)
    return below


def move_frame(bodies: CellBodies, name: str, world_pose: np.ndarray) -> Tuple[str, ...]:
    """Moves frame `name` to `world_pose` (4x4, world frame) in the PyBullet world, with every
    frame below it and every object on those frames; returns the names of the moved objects.

    Raises KeyError naming the known frames for an unknown frame or the root (which is the world).
    """
    cell = bodies.description
    if name == cell.root or name not in bodies.frame_poses:
        known = sorted(f for f in bodies.frame_poses if f != cell.root)
        raise KeyError(f"no movable cell frame {name!r} (known: {known})")
    delta = np.asarray(world_pose, dtype=float) @ np.linalg.inv(bodies.frame_poses[name])
    moved_frames = _subtree(cell, name)
    for frame in moved_frames:
        bodies.frame_poses[frame] = delta @ bodies.frame_poses[frame]
    moved = []
    for obj in cell.objects:
        if obj.frame in moved_frames:
            position, quaternion = matrix_to_pose(bodies.frame_poses[obj.frame] @ obj.pose)
            pybullet.resetBasePositionAndOrientation(bodies.bodies[obj.name], position.tolist(),
                                                     quaternion.tolist(), physicsClientId=bodies.client_id)
            moved.append(obj.name)
    return tuple(moved)
