"""Static description of the work cell (ROS-free): pose math, the cell config, textures, URDF.

Modules:

- `transforms`  xyzrpy / quaternion [x, y, z, w] / 4x4 transform helpers (numpy only)
- `cell`        `load_cell(path) -> Cell`: config/cgras_cell.yaml validated into dataclasses
- `textures`    AprilTag and tile PNGs, textured OBJ meshes, cached in a caller-given directory
- `cell_urdf`   `write_cell_urdf(cell, path)`: the static cell as a URDF (robot_state_publisher, rviz)

The PyBullet bodies of the cell are built by `arm_commander.sim.cell_bodies.build_cell`.
"""
from arm_commander.cell.model import (
                   AprilTagMarker,
                   AprilTags,
                   Cell,
                   CellConfigError,
                   Floor,
                   Pedestal,
                   Stand,
                   Tank,
                   TileGrid,
                   cell_from_dict,
                   load_cell,
)

__all__ = ["AprilTagMarker", "AprilTags", "Cell", "CellConfigError", "Floor", "Pedestal", "Stand",
           "Tank", "TileGrid", "cell_from_dict", "load_cell"]
