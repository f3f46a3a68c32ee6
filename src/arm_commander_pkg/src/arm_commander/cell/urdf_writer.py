"""Writes a cell description as a URDF (for robot_state_publisher and rviz).

Every frame of the description becomes a link under its parent, every object a link of its own
hanging on its frame by a fixed joint (so each is a frame on /tf_static), with a ``visual``
(when the object is visual) and a ``collision`` (when it collides) element. Textured quads
become textured OBJ meshes written into ``mesh_dir`` (``file://`` URIs, which rviz resolves);
without ``mesh_dir`` they are thin boxes of the object's colour. The root link is the
description's root, so a robot URDF with the same root name can share the tree.

By default frames are at their *nominal* poses (what planning believes); ``use_true_pose=True``
applies the true offsets (the simulator's view).

Command line (CELL is a cell YAML or a ``module:function`` factory, ARG its argument)::

    python -m arm_commander.cell.urdf_writer CELL OUTPUT [--arg ARG] [--true-pose] [--mesh-dir DIR]
"""
from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from arm_commander.cell import description as d
from arm_commander.cell.loader import resolve_cell
from arm_commander.cell.textures import textured_quad_mesh
from arm_commander.geometry.transforms import make_transform, matrix_to_xyzrpy

__all__ = ["cell_urdf_string", "write_cell_urdf", "main", "QUAD_THICKNESS"]

#: Thickness of the box that stands in for a textured quad when no meshes are written.
QUAD_THICKNESS = 0.002


def _fmt(values) -> str:
    # + 0.0 turns -0.0 into 0.0, so the file never shows "-0".
    return " ".join(f"{float(v) + 0.0:.9g}" for v in values)


def _origin(parent: ET.Element, T: np.ndarray) -> None:
    pose = matrix_to_xyzrpy(T)
    ET.SubElement(parent, "origin", xyz=_fmt(pose[:3]), rpy=_fmt(pose[3:]))


def _fixed_joint(robot: ET.Element, parent: str, child: str, T: np.ndarray) -> None:
    joint = ET.SubElement(robot, "joint", name=f"{parent}_to_{child}", type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _origin(joint, T)


def _geometry(parent: ET.Element, shape: d.Shape, mesh_dir: Optional[Path]) -> np.ndarray:
    """Writes the geometry element; returns the extra offset of the geometry in the object."""
    geometry = ET.SubElement(parent, "geometry")
    if isinstance(shape, d.Box):
        ET.SubElement(geometry, "box", size=_fmt(shape.size))
    elif isinstance(shape, d.Sphere):
        ET.SubElement(geometry, "sphere", radius=_fmt([shape.radius]))
    elif isinstance(shape, d.Cylinder):
        ET.SubElement(geometry, "cylinder", radius=_fmt([shape.radius]), length=_fmt([shape.length]))
    elif isinstance(shape, (d.Mesh, d.TexturedMesh)):
        ET.SubElement(geometry, "mesh", filename=f"file://{Path(shape.path).resolve()}", scale=_fmt(shape.scale))
    elif mesh_dir is not None:
        obj = textured_quad_mesh(mesh_dir, shape.size, shape.texture)
        ET.SubElement(geometry, "mesh", filename=f"file://{obj.resolve()}")
    else:
        ET.SubElement(geometry, "box", size=_fmt((*shape.size, QUAD_THICKNESS)))
        return make_transform((0.0, 0.0, -QUAD_THICKNESS / 2))
    return np.eye(4)


def _object_link(robot: ET.Element, obj: d.CellObject, mesh_dir: Optional[Path]) -> None:
    link = ET.SubElement(robot, "link", name=obj.name)
    if obj.visual:
        visual = ET.SubElement(link, "visual")
        origin = ET.SubElement(visual, "origin")
        offset = _geometry(visual, obj.shape, mesh_dir)
        pose = matrix_to_xyzrpy(offset)
        origin.set("xyz", _fmt(pose[:3]))
        origin.set("rpy", _fmt(pose[3:]))
        ET.SubElement(ET.SubElement(visual, "material", name=f"{obj.name}_material"), "color", rgba=_fmt(obj.rgba))
    if obj.collision:
        collision = ET.SubElement(link, "collision")
        _origin(collision, np.eye(4))
        _geometry(collision, obj.shape, None)
    _fixed_joint(robot, obj.frame, obj.name, obj.pose)


def cell_urdf_string(cell: d.CellDescription, use_true_pose: bool = False,
                     mesh_dir: Optional[str | Path] = None, name: str = "cell") -> str:
    """The cell's URDF as a string (see the module docstring for links and options)."""
    meshes = Path(mesh_dir) if mesh_dir is not None else None
    robot = ET.Element("robot", name=name)
    robot.append(ET.Comment(f" generated from {cell.source} by arm_commander.cell.urdf_writer; "
                            f"frames at their {'true' if use_true_pose else 'nominal'} poses "))
    ET.SubElement(robot, "link", name=cell.root)
    for frame in cell.frames:
        ET.SubElement(robot, "link", name=frame.name)
        _fixed_joint(robot, frame.parent, frame.name, frame.pose_in_parent(use_true_pose))
    for obj in cell.objects:
        _object_link(robot, obj, meshes)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_cell_urdf(cell: d.CellDescription, path: str | Path, use_true_pose: bool = False,
                    mesh_dir: Optional[str | Path] = None, name: str = "cell") -> Path:
    """Writes the cell's URDF (robot ``name``) to ``path`` (parent directories created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(cell_urdf_string(cell, use_true_pose=use_true_pose, mesh_dir=mesh_dir, name=name))
    return path


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command-line entry: CELL OUTPUT [--arg ARG] [--true-pose] [--mesh-dir DIR]."""
    parser = argparse.ArgumentParser(description="Write a cell description as a URDF.")
    parser.add_argument("cell", help="cell description YAML, or a module:function factory")
    parser.add_argument("output", help="URDF file to write")
    parser.add_argument("--arg", default="", help="argument of the factory")
    parser.add_argument("--true-pose", action="store_true", help="apply the frames' true offsets")
    parser.add_argument("--mesh-dir", help="write textured quad meshes here and reference them")
    args = parser.parse_args(argv)
    cell = resolve_cell(args.cell, args.arg)
    if cell is None:
        parser.error("no cell given")
    out = write_cell_urdf(cell, args.output, use_true_pose=args.true_pose, mesh_dir=args.mesh_dir)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
