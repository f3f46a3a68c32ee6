"""A cell description's objects as footprints for the end-effector plots.

The description is an ``arm_commander.cell`` CellDescription, read by its attributes (``objects``,
``frame_pose``, each object's ``shape``, ``frame``, ``pose``, ``rgba``): task_trees sees the
commander only through its API, and a cell is data. Boxes, cylinders, spheres and textured quads
have a footprint (the outline of their shape seen from above, in the cell's root frame); meshes
are left out (their extent is not in the description).
"""
from __future__ import annotations

from typing import Any, List

import numpy as np

from task_trees.report.plots import Footprint

__all__ = ["footprints"]


def _outline(shape: Any) -> Any:
    """Corner points (k x 3) of the shape's bounding outline in its own frame; None if unknown."""
    size = getattr(shape, "size", None)
    if size is not None and len(size) in (2, 3):
        sx, sy = float(size[0]) / 2, float(size[1]) / 2
        sz = float(size[2]) / 2 if len(size) == 3 else 0.0
        return np.array([[x, y, z] for z in (-sz, sz) for x, y in ((-sx, -sy), (sx, -sy), (sx, sy), (-sx, sy))])
    radius = getattr(shape, "radius", None)
    if radius is not None:
        half = float(getattr(shape, "length", 2 * radius)) / 2
        a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
        return np.vstack([np.column_stack([ring, np.full(len(a), z)]) for z in (-half, half)])
    return None


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2D points (monotone chain), counter-clockwise."""
    pts = sorted(map(tuple, np.round(points, 9)))
    if len(pts) <= 2:
        return np.asarray(pts)

    def cross(o: Any, a: Any, b: Any) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower: List[Any] = []
    upper: List[Any] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1])


def footprints(cell: Any) -> List[Footprint]:
    """Every object of ``cell`` with a known outline, as (name, polygon, (zmin, zmax), rgba)."""
    out: List[Footprint] = []
    for obj in getattr(cell, "objects", ()):
        outline = _outline(obj.shape)
        if outline is None:
            continue
        T = np.asarray(cell.frame_pose(obj.frame), dtype=float) @ np.asarray(obj.pose, dtype=float)
        world = outline @ T[:3, :3].T + T[:3, 3]
        rgba = tuple(float(v) for v in getattr(obj, "rgba", (0.5, 0.5, 0.5, 1.0)))
        out.append((str(obj.name), _hull(world[:, :2]), (float(world[:, 2].min()), float(world[:, 2].max())),
                    rgba))  # type: ignore[arg-type]
    return out
