"""PyBullet bodies of the static CGRAS cell: floor, tank stand, tank, tiles, AprilTags, water.

`build_cell` creates them in a given client from a validated `Cell` (arm_commander.cell)
and returns their body ids by name, so the driver can test robot contacts against each, and the
world height of the water surface (for the range finder and camera tint).

Bodies (all static, mass 0):

==================  ===========  ==============================================================
name                collision    what
==================  ===========  ==============================================================
floor               yes          room floor slab, top face at z = 0
stand               yes          table under the tank, tank footprint, floor to tank underside
tank                yes          inner floor slab + four walls, one compound body
apriltag_<id>       yes          white plate on the rim with the tag printed on its top face
tile_<x>_<y>        no           textured quad 1 mm above the tank's inner floor
water               no           translucent quad at the water surface (see below)
==================  ===========  ==============================================================

The water surface and TinyRenderer: PyBullet's TinyRenderer (the only renderer of a DIRECT
client) draws every colour with alpha > 0 opaque, so a "translucent" surface would hide the
tiles from a camera above the water. The water body is therefore created fully transparent
(alpha 0, which TinyRenderer skips) unless the client has an OpenGL GUI, where it blends
properly; `CellBodies.set_water_visible` switches it explicitly. Camera models that want a
water look apply it to the image (tint, attenuation) rather than relying on this body.

The robot's pedestal is part of the robot URDF (urdf/ur10_cgras.urdf), not built here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
import pybullet

from arm_commander.cell.model import Cell
from arm_commander.cell.textures import CellTextures, generate_cell_textures
from arm_commander.geometry.transforms import make_transform, matrix_to_pose

__all__ = ["CellBodies", "build_cell", "TILE_LIFT", "WATER_SURFACE_THICKNESS"]

# Tiles float this far above the inner floor so the renderer never z-fights the two surfaces.
TILE_LIFT = 0.001
# The water is drawn as a very thin box: a zero-thickness quad would be invisible edge-on and
# some renderers cull its underside, while the camera may look at it from below.
WATER_SURFACE_THICKNESS = 0.0005


@dataclass(frozen=True)
class CellBodies:
    """Ids of the cell's bodies in one PyBullet client.

    Attributes:
        client_id: the PyBullet client the bodies live in.
        bodies: body id by name (see the module docstring for the names).
        collision_names: names of the bodies that have collision geometry.
        tank_pose: T_world_tank the tank was built at (true or nominal pose).
        water_surface_z: world height of the water surface at the tank's centre.
        water_rgba: the configured water colour.
        textures: the texture and mesh files used.
    """

    client_id: int
    bodies: dict[str, int]
    collision_names: tuple[str, ...]
    tank_pose: np.ndarray
    water_surface_z: float
    water_rgba: tuple[float, float, float, float]
    textures: CellTextures = field(repr=False)

    def body_id(self, name: str) -> int:
        """Body id of `name`; KeyError listing the known names if there is no such body."""
        try:
            return self.bodies[name]
        except KeyError:
            raise KeyError(f"no cell body named {name!r} (known: {sorted(self.bodies)})") from None

    def collision_bodies(self) -> dict[str, int]:
        """Body id by name of every body a robot can collide with."""
        return {name: self.bodies[name] for name in self.collision_names}

    def set_water_visible(self, visible: bool, rgba: Sequence[float] | None = None) -> None:
        """Shows the water surface with `rgba` (default: the colour it was built with) or hides it."""
        colour = list(self.water_rgba if rgba is None else rgba)
        if len(colour) != 4:
            raise ValueError(f"water rgba: expected 4 numbers, got {rgba!r}")
        if not visible:
            colour[3] = 0.0
        pybullet.changeVisualShape(self.bodies["water"], -1, rgbaColor=colour, physicsClientId=self.client_id)

    def name_of(self, body_id: int) -> str:
        """Name of the cell body with id `body_id`; KeyError if it is not a cell body."""
        for name, bid in self.bodies.items():
            if bid == body_id:
                return name
        raise KeyError(f"body id {body_id!r} is not a cell body")


def _static_body(client: int, position, orientation, collision: int = -1, visual: int = -1) -> int:
    body = pybullet.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
                                    basePosition=list(position), baseOrientation=list(orientation),
                                    physicsClientId=client)
    if body < 0:
        raise RuntimeError(f"PyBullet client {client}: createMultiBody failed")
    return body


def _textured(client: int, body: int, png: Path) -> None:
    # The MTL already names the texture, but not every PyBullet renderer path honours map_Kd;
    # setting it explicitly makes TinyRenderer and the OpenGL GUI agree.
    texture = pybullet.loadTexture(str(png), physicsClientId=client)
    if texture < 0:
        raise RuntimeError(f"PyBullet client {client}: cannot load texture {png}")
    pybullet.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=client)


def _world_pose(T_world_tank: np.ndarray, T_tank_local: np.ndarray) -> tuple[list[float], list[float]]:
    position, quaternion = matrix_to_pose(T_world_tank @ T_tank_local)
    return position.tolist(), quaternion.tolist()


# Connection methods whose renderer blends alpha (OpenGL); see the module docstring.
_OPENGL_METHODS = {pybullet.GUI, pybullet.GUI_SERVER, pybullet.SHARED_MEMORY_GUI}


def _has_opengl(client: int) -> bool:
    return pybullet.getConnectionInfo(physicsClientId=client).get("connectionMethod") in _OPENGL_METHODS


def build_cell(client_id: int, cell: Cell, texture_dir: str | Path, use_true_pose: bool = True,
               show_water: Optional[bool] = None) -> CellBodies:
    """Creates the cell's static bodies in PyBullet client `client_id`.

    Args:
        client_id: a connected PyBullet client (DIRECT or GUI).
        cell: the validated cell description.
        texture_dir: directory for the generated textures and meshes (created if missing;
            files are reused across calls).
        use_true_pose: build the tank at its true pose (the simulator's reality) rather than
            the nominal one.
        show_water: draw the water surface (True), keep it transparent (False), or decide by
            the client: visible only with an OpenGL GUI (None, the default).

    Returns:
        CellBodies with the body ids by name and the water surface height.
    """
    if not pybullet.isConnected(physicsClientId=client_id):
        raise ValueError(f"PyBullet client {client_id!r} is not connected")
    textures = generate_cell_textures(cell, texture_dir)
    c = client_id
    bodies: dict[str, int] = {}
    collision_names: list[str] = []
    identity = [0.0, 0.0, 0.0, 1.0]

    # Floor: top face at world z = 0.
    half = np.array(cell.floor.size) / 2
    bodies["floor"] = _static_body(
        c, (0.0, 0.0, -half[2]), identity,
        pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half.tolist(), physicsClientId=c),
        pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=half.tolist(), rgbaColor=list(cell.floor.rgba),
                                   physicsClientId=c))
    collision_names.append("floor")

    tank = cell.tank
    T = cell.tank_pose(use_true_pose)
    ox, oy = tank.outer_size
    ix, iy = tank.inner_size
    wt, wh, ft = tank.wall_thickness, tank.wall_height, tank.floor_thickness

    # Stand: in the tank frame, from the tank's underside (z = -ft) down by its height.
    stand_half = [ox / 2, oy / 2, tank.stand.height / 2]
    pos, quat = _world_pose(T, make_transform((0.0, 0.0, -ft - tank.stand.height / 2)))
    bodies["stand"] = _static_body(
        c, pos, quat,
        pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=stand_half, physicsClientId=c),
        pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=stand_half, rgbaColor=list(tank.stand.rgba),
                                   physicsClientId=c))
    collision_names.append("stand")

    # Tank: inner floor slab under z = 0 and four walls up to wall_height; the x walls span the
    # full outer width so the corners are closed.
    parts = [
        ((0.0, 0.0, -ft / 2), (ox / 2, oy / 2, ft / 2)),
        ((+(ix + wt) / 2, 0.0, wh / 2), (wt / 2, oy / 2, wh / 2)),
        ((-(ix + wt) / 2, 0.0, wh / 2), (wt / 2, oy / 2, wh / 2)),
        ((0.0, +(iy + wt) / 2, wh / 2), (ix / 2, wt / 2, wh / 2)),
        ((0.0, -(iy + wt) / 2, wh / 2), (ix / 2, wt / 2, wh / 2)),
    ]
    positions = [list(p) for p, _ in parts]
    halves = [list(h) for _, h in parts]
    pos, quat = _world_pose(T, np.eye(4))
    bodies["tank"] = _static_body(
        c, pos, quat,
        pybullet.createCollisionShapeArray(shapeTypes=[pybullet.GEOM_BOX] * len(parts), halfExtents=halves,
                                           collisionFramePositions=positions, physicsClientId=c),
        pybullet.createVisualShapeArray(shapeTypes=[pybullet.GEOM_BOX] * len(parts), halfExtents=halves,
                                        visualFramePositions=positions, rgbaColors=[list(tank.rgba)] * len(parts),
                                        physicsClientId=c))
    collision_names.append("tank")

    # Tiles: visual only (the robot never touches them without touching the tank floor first).
    for (tx, ty), obj in textures.tile_obj.items():
        T_local = tank.tile_centre(tx, ty) @ make_transform((0.0, 0.0, TILE_LIFT))
        pos, quat = _world_pose(T, T_local)
        name = f"tile_{tx}_{ty}"
        bodies[name] = _static_body(
            c, pos, quat, -1,
            pybullet.createVisualShape(pybullet.GEOM_MESH, fileName=str(obj), physicsClientId=c))
        _textured(c, bodies[name], textures.tile_png[(tx, ty)])

    # AprilTag plates: the mesh origin is the printed top face, the collision box hangs below it.
    tags = tank.apriltags
    plate_half = [tags.plate_size / 2, tags.plate_size / 2, tags.plate_thickness / 2]
    for marker in tags.markers:
        pos, quat = _world_pose(T, tank.marker_pose(marker.id))
        name = f"apriltag_{marker.id}"
        bodies[name] = _static_body(
            c, pos, quat,
            pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=plate_half,
                                          collisionFramePosition=[0.0, 0.0, -tags.plate_thickness / 2],
                                          physicsClientId=c),
            pybullet.createVisualShape(pybullet.GEOM_MESH, fileName=str(textures.apriltag_obj[marker.id]),
                                       physicsClientId=c))
        _textured(c, bodies[name], textures.apriltag_png[marker.id])
        collision_names.append(name)

    # Water surface: visual only, translucent, filling the inner area.
    water_half = [ix / 2, iy / 2, WATER_SURFACE_THICKNESS / 2]
    pos, quat = _world_pose(T, make_transform((0.0, 0.0, tank.water_depth)))
    bodies["water"] = _static_body(
        c, pos, quat, -1,
        pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=water_half, rgbaColor=list(tank.water_rgba),
                                   physicsClientId=c))
    visible = _has_opengl(c) if show_water is None else bool(show_water)

    water_z = float((T @ np.array([0.0, 0.0, tank.water_depth, 1.0]))[2])
    result = CellBodies(client_id=c, bodies=bodies, collision_names=tuple(collision_names), tank_pose=T.copy(),
                        water_surface_z=water_z, water_rgba=tank.water_rgba, textures=textures)
    result.set_water_visible(visible)
    return result
