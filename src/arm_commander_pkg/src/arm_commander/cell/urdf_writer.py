"""Writes the static CGRAS cell (floor, stand, tank, tiles, AprilTags, water) as a URDF.

The URDF is for robot_state_publisher and rviz: every tile and tag becomes a fixed frame
(``tank``, ``tile_<x>_<y>``, ``apriltag_<id>``) under the cell's root frame, so their poses are on
/tf_static. The robot and its pedestal are in urdf/ur10_cgras.urdf, which shares the root frame
name (``world``) but no other link.

By default the tank is placed at its *nominal* pose (what planning believes); the simulator's
true pose is available with ``use_true_pose=True``. With ``texture_dir`` the tiles and tag
plates reference the textured OBJ meshes (``file://`` URIs, which rviz resolves); without it
they are plain coloured boxes.

Command line::

    python -m arm_commander.cell.urdf_writer config/cgras_cell.yaml build/cgras_cell.urdf \
        [--true-pose] [--texture-dir build/textures]
"""
from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from arm_commander.cell.model import Cell, load_cell
from arm_commander.cell.textures import generate_cell_textures, tile_colour
from arm_commander.geometry.transforms import make_transform, matrix_to_xyzrpy

__all__ = ["cell_urdf_string", "write_cell_urdf", "main"]

# Box stand-in for a tile when no textures are requested: thin enough to read as a print.
_TILE_THICKNESS = 0.002


def _fmt(values) -> str:
    # + 0.0 turns -0.0 into 0.0, so the file never shows "-0".
    return " ".join(f"{float(v) + 0.0:.9g}" for v in values)


def _origin(parent: ET.Element, T: np.ndarray) -> None:
    pose = matrix_to_xyzrpy(T)
    ET.SubElement(parent, "origin", xyz=_fmt(pose[:3]), rpy=_fmt(pose[3:]))


def _box(parent: ET.Element, size) -> None:
    ET.SubElement(ET.SubElement(parent, "geometry"), "box", size=_fmt(size))


def _mesh(parent: ET.Element, path: Path) -> None:
    ET.SubElement(ET.SubElement(parent, "geometry"), "mesh", filename=f"file://{path.resolve()}")


def _material(parent: ET.Element, name: str, rgba) -> None:
    ET.SubElement(ET.SubElement(parent, "material", name=name), "color", rgba=_fmt(rgba))


def _link(robot: ET.Element, name: str) -> ET.Element:
    return ET.SubElement(robot, "link", name=name)


def _fixed_joint(robot: ET.Element, parent: str, child: str, T: np.ndarray) -> None:
    joint = ET.SubElement(robot, "joint", name=f"{parent}_to_{child}", type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _origin(joint, T)


def _box_part(link: ET.Element, T: np.ndarray, size, material: str, rgba, collision: bool = True) -> None:
    visual = ET.SubElement(link, "visual")
    _origin(visual, T)
    _box(visual, size)
    _material(visual, material, rgba)
    if collision:
        col = ET.SubElement(link, "collision")
        _origin(col, T)
        _box(col, size)


def cell_urdf_string(cell: Cell, use_true_pose: bool = False, texture_dir: Optional[str | Path] = None) -> str:
    """The cell's URDF as a string (see the module docstring for frames and options)."""
    textures = generate_cell_textures(cell, texture_dir) if texture_dir is not None else None
    tank = cell.tank
    robot = ET.Element("robot", name="cgras_cell")
    robot.append(ET.Comment(f" generated from {cell.source} by arm_commander.cell.urdf_writer; "
                            f"tank at its {'true' if use_true_pose else 'nominal'} pose "))
    root = cell.frame
    _link(robot, root)

    floor = _link(robot, "floor")
    _box_part(floor, make_transform((0, 0, -cell.floor.size[2] / 2)), cell.floor.size, "floor", cell.floor.rgba)
    _fixed_joint(robot, root, "floor", np.eye(4))

    ox, oy = tank.outer_size
    ix, iy = tank.inner_size
    wt, wh, ft = tank.wall_thickness, tank.wall_height, tank.floor_thickness
    tank_link = _link(robot, "tank")
    parts = [((0, 0, -ft / 2), (ox, oy, ft)),
             ((+(ix + wt) / 2, 0, wh / 2), (wt, oy, wh)), ((-(ix + wt) / 2, 0, wh / 2), (wt, oy, wh)),
             ((0, +(iy + wt) / 2, wh / 2), (ix, wt, wh)), ((0, -(iy + wt) / 2, wh / 2), (ix, wt, wh))]
    for centre, size in parts:
        _box_part(tank_link, make_transform(centre), size, "tank", tank.rgba)
    _fixed_joint(robot, root, "tank", cell.tank_pose(use_true_pose))

    stand = _link(robot, "tank_stand")
    _box_part(stand, make_transform((0, 0, -tank.stand.height / 2)), (ox, oy, tank.stand.height),
              "tank_stand", tank.stand.rgba)
    _fixed_joint(robot, "tank", "tank_stand", make_transform((0, 0, -ft)))

    water = _link(robot, "water_surface")
    _box_part(water, np.eye(4), (ix, iy, 0.0005), "water", tank.water_rgba, collision=False)
    _fixed_joint(robot, "tank", "water_surface", make_transform((0, 0, tank.water_depth)))

    grid = tank.tiles
    for tx, ty in grid.indices():
        name = f"tile_{tx}_{ty}"
        link = _link(robot, name)
        if textures is not None:
            visual = ET.SubElement(link, "visual")
            _origin(visual, make_transform((0, 0, 0.001)))
            _mesh(visual, textures.tile_obj[(tx, ty)])
        else:
            rgba = (*tile_colour(tx * grid.cols + ty, grid.rows * grid.cols), 1.0)
            _box_part(link, make_transform((0, 0, _TILE_THICKNESS / 2)), (grid.size, grid.size, _TILE_THICKNESS),
                      name, rgba, collision=False)
        _fixed_joint(robot, "tank", name, tank.tile_centre(tx, ty))

    tags = tank.apriltags
    plate = (tags.plate_size, tags.plate_size, tags.plate_thickness)
    below = make_transform((0, 0, -tags.plate_thickness / 2))
    for marker in tags.markers:
        name = f"apriltag_{marker.id}"
        link = _link(robot, name)
        if textures is not None:
            visual = ET.SubElement(link, "visual")
            _origin(visual, np.eye(4))
            _mesh(visual, textures.apriltag_obj[marker.id])
            col = ET.SubElement(link, "collision")
            _origin(col, below)
            _box(col, plate)
        else:
            _box_part(link, below, plate, "apriltag_plate", (1, 1, 1, 1))
        _fixed_joint(robot, "tank", name, tank.marker_pose(marker.id))

    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_cell_urdf(cell: Cell, path: str | Path, use_true_pose: bool = False,
                    texture_dir: Optional[str | Path] = None) -> Path:
    """Writes the cell's URDF to `path` (parent directories created) and returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(cell_urdf_string(cell, use_true_pose=use_true_pose, texture_dir=texture_dir))
    return path


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command-line entry: CONFIG OUTPUT [--true-pose] [--texture-dir DIR]."""
    parser = argparse.ArgumentParser(description="Write the static CGRAS cell as a URDF.")
    parser.add_argument("config", help="cell config YAML, e.g. config/cgras_cell.yaml")
    parser.add_argument("output", help="URDF file to write")
    parser.add_argument("--true-pose", action="store_true", help="place the tank at its true (simulated) pose")
    parser.add_argument("--texture-dir", help="generate textured meshes here and reference them")
    args = parser.parse_args(argv)
    out = write_cell_urdf(load_cell(args.config), args.output, use_true_pose=args.true_pose,
                          texture_dir=args.texture_dir)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
