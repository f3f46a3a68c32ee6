"""The generic work-cell description (ROS-free) and what is made of it.

Modules:

- `description`     frames in a tree, objects (primitives, meshes, textured quads/meshes) on them
- `builder`         `CellBuilder`: a description in code
- `loader`          the YAML format, `load_cell_description(path)`, `resolve_cell(spec, arg)`
- `textures`        PNG writing and textured OBJ meshes (cached in a caller-given directory)
- `urdf_writer`     `write_cell_urdf(cell, path)`: the cell as a URDF (robot_state_publisher, rviz)
- `planning_scene`  the cell's collision objects and frames for the commander's planning scene

The PyBullet bodies of a cell are built by `arm_commander.sim.cell_bodies.build_cell`.
"""
from arm_commander.cell.builder import CellBuilder
from arm_commander.cell.description import (
    Box,
    CellDescription,
    CellObject,
    Cylinder,
    Frame,
    Mesh,
    Sphere,
    TexturedMesh,
    TexturedQuad,
)
from arm_commander.cell.loader import (
    CellDescriptionError,
    description_from_mapping,
    load_cell_description,
    resolve_cell,
)

__all__ = ["Box", "CellBuilder", "CellDescription", "CellDescriptionError", "CellObject", "Cylinder", "Frame",
           "Mesh", "Sphere", "TexturedMesh", "TexturedQuad", "description_from_mapping",
           "load_cell_description", "resolve_cell"]
