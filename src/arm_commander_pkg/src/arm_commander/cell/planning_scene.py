"""A cell description as collision objects of the planning scene (the commander's baseline).

Planning knows the cell at its *nominal* frame poses (a frame's ``true_offset`` is the
simulator's secret that calibration has to find). Only objects with ``collision`` become scene
objects; visual-only ones (images, markers) are the simulator's and rviz's business. Every frame
of the description is returned for the frame tree, with the objects that hang on it or on a
frame below it: they follow the frame rigidly when calibration moves it
(``MoveGroup.set_cell_frame_pose``).
"""
from __future__ import annotations

from typing import Dict, List, Tuple

import numpy as np

from arm_commander.cell import description as d
from arm_commander.planning import collision as c

__all__ = ["add_cell_to_scene", "cell_objects", "scene_shape"]


def scene_shape(shape: d.Shape) -> c.Shape:
    """The planning-scene shape of a description shape (a textured mesh collides as its mesh)."""
    if isinstance(shape, d.Box):
        return c.Box(shape.size)
    if isinstance(shape, d.Sphere):
        return c.Sphere(shape.radius)
    if isinstance(shape, d.Cylinder):
        return c.Cylinder(shape.radius, shape.length)
    if isinstance(shape, (d.Mesh, d.TexturedMesh)):
        return c.Mesh(shape.path, shape.scale)
    raise ValueError(f"{type(shape).__name__} has no collision geometry")


def cell_objects(cell: d.CellDescription) -> List[Tuple[str, c.Shape, np.ndarray]]:
    """(name, shape, nominal pose in the root frame) of every collision object of the cell."""
    return [(o.name, scene_shape(o.shape), cell.object_pose(o.name)) for o in cell.collision_objects()]


def add_cell_to_scene(scene, cell: d.CellDescription
                      ) -> Tuple[Tuple[str, ...], Dict[str, Tuple[str, np.ndarray]], Dict[str, Tuple[str, ...]]]:
    """Add the cell's collision objects to ``scene`` (whose frame must be the cell's root).

    Returns their names, the cell's frames (name -> (parent, nominal pose in the parent), parents
    first) and, per frame, the collision objects that move with it.
    """
    if scene.frame != cell.root:
        raise ValueError(f"cell {cell.source}: root frame {cell.root!r} differs from the planning frame "
                         f"{scene.frame!r}")
    names = []
    for name, shape, pose in cell_objects(cell):
        scene.add_object(name, shape, pose)
        names.append(name)
    frames = {f.name: (f.parent, f.pose_in_parent()) for f in cell.frames}
    members = {f.name: tuple(o.name for o in cell.objects_on(f.name) if o.collision) for f in cell.frames}
    return tuple(names), frames, members
