"""The CGRAS cell as collision objects of the planning scene (the commander's baseline scene).

Planning knows the cell from ``config/cgras_cell.yaml`` with the tank at its *nominal* pose: the
true offset is the simulator's secret that calibration has to find (see the cell config). The
geometry matches the PyBullet bodies of ``arm_commander.sim.cell_bodies`` part for part: the
floor slab, the stand, the tank floor and its four walls, and the AprilTag plates on the rim.
The robot pedestal is a link of the URDF and needs no object. A ``tank`` frame (the tank frame of
the cell config: centre of the inner floor's top surface) is returned for the frame tree, with the
objects that belong to the tank (all but the floor slab): they follow the frame when calibration
moves it (``MoveGroup.set_cell_frame_pose``).
"""
from __future__ import annotations

from typing import Dict, List, Tuple

import numpy as np

from arm_commander.geometry.transforms import make_transform
from arm_commander.planning.collision import Box

__all__ = ["add_cell_to_scene", "cell_objects", "TANK_FRAME"]

#: Name of the tank frame in the frame tree.
TANK_FRAME = "tank"


def cell_objects(cell) -> List[Tuple[str, Box, np.ndarray]]:
    """(name, box, pose in the cell frame) of every collision part of the cell."""
    out: List[Tuple[str, Box, np.ndarray]] = []
    fx, fy, fz = cell.floor.size
    out.append(("floor", Box((fx, fy, fz)), make_transform((0.0, 0.0, -fz / 2))))
    tank = cell.tank
    T = cell.tank_pose(use_true_pose=False)
    ox, oy = tank.outer_size
    ix, iy = tank.inner_size
    wt, wh, ft = tank.wall_thickness, tank.wall_height, tank.floor_thickness
    out.append(("tank_stand", Box((ox, oy, tank.stand.height)),
                T @ make_transform((0.0, 0.0, -ft - tank.stand.height / 2))))
    parts = [
        ("tank_floor", (0.0, 0.0, -ft / 2), (ox, oy, ft)),
        ("tank_wall_x_pos", (+(ix + wt) / 2, 0.0, wh / 2), (wt, oy, wh)),
        ("tank_wall_x_neg", (-(ix + wt) / 2, 0.0, wh / 2), (wt, oy, wh)),
        ("tank_wall_y_pos", (0.0, +(iy + wt) / 2, wh / 2), (ix, wt, wh)),
        ("tank_wall_y_neg", (0.0, -(iy + wt) / 2, wh / 2), (ix, wt, wh)),
    ]
    for name, centre, size in parts:
        out.append((name, Box(size), T @ make_transform(centre)))
    tags = tank.apriltags
    for marker in tags.markers:
        plate = T @ tank.marker_pose(marker.id) @ make_transform((0.0, 0.0, -tags.plate_thickness / 2))
        out.append((f"apriltag_{marker.id}", Box((tags.plate_size, tags.plate_size, tags.plate_thickness)), plate))
    return out


#: Cell objects that stay where they are when the tank frame moves.
_FIXED_OBJECTS = ("floor",)


def add_cell_to_scene(scene, cell) -> Tuple[Tuple[str, ...], Dict[str, Tuple[str, np.ndarray]],
                                            Dict[str, Tuple[str, ...]]]:
    """Add the cell's objects to ``scene`` (whose frame must be the cell's frame); returns their
    names, the cell's frames (name -> (parent, pose)) for the frame tree and the objects that
    belong to each frame (name -> object names)."""
    if scene.frame != cell.frame:
        raise ValueError(f"cell {cell.source}: frame {cell.frame!r} differs from the planning frame {scene.frame!r}")
    names = []
    for name, box, pose in cell_objects(cell):
        scene.add_object(name, box, pose)
        names.append(name)
    members = {TANK_FRAME: tuple(n for n in names if n not in _FIXED_OBJECTS)}
    return tuple(names), {TANK_FRAME: (scene.frame, cell.tank_pose(use_true_pose=False))}, members
