"""Visual markers of a task scene, ROS-free (what `task_trees.ros.scene_to_rviz` publishes).

Each function returns `MarkerSpec`s (the fields of a visualization_msgs/Marker, as plain data):

* `region_markers`: a 2-D region (published order [min_x, min_y, max_x, max_y]) as a thin
  plane, a 3-D one as a cube;
* `position_markers`: a full position as a sphere, one null component as a line along that
  axis, two nulls as a plane;
* `rotation_markers`: an arrow (x axis of the rotation);
* `link_markers`: the collision object of a scene link (box, sphere, mesh).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

DEFAULT_RGBA = (1.0, 0.0, 1.0, 0.2)
PLANE_THICKNESS = 0.005
LINE_WIDTH = 0.01
HALF_EXTENT = 1.0       # half length of the line / plane of a partial position (m)


@dataclass
class MarkerSpec:
    """A marker: type is 'cube', 'sphere', 'arrow', 'line', 'mesh'; pose xyzrpy in `frame`."""

    ns: str
    id: int
    type: str
    frame: str
    xyzrpy: list
    scale: list
    rgba: tuple = DEFAULT_RGBA
    points: list = field(default_factory=list)    # line ends
    mesh: Optional[str] = None


def _rgba(rgba: Sequence[float]) -> tuple:
    values = tuple(float(v) for v in rgba)
    if len(values) != 4 or not all(0.0 <= v <= 1.0 for v in values):
        raise ValueError(f"rgba: expected 4 numbers in [0, 1], got {list(rgba)!r}")
    return values


def _mapping(name: str, value: Any, length_ok) -> dict:
    """A single value becomes {name: value}; a mapping is taken as it is."""
    if isinstance(value, dict):
        return value
    if length_ok(value):
        return {name: value}
    raise ValueError(f"{name}: expected a value or a mapping of values, got {value!r}")


def region_markers(key: str, value: Any, frame: str, rgba: Sequence[float] = DEFAULT_RGBA,
                   z_offset: float = 0.0) -> list[MarkerSpec]:
    """Markers of one region or a mapping of regions (published order)."""
    colour = _rgba(rgba)
    out = []
    items = _mapping(key, value, lambda v: isinstance(v, (list, tuple)) and len(v) in (4, 6))
    for i, (name, box) in enumerate(items.items()):
        if not isinstance(box, (list, tuple)) or len(box) not in (4, 6):
            raise ValueError(f"{key}.{name}: a region is [min_x, min_y, max_x, max_y] or a 3-D box, got {box!r}")
        half = len(box) // 2
        lo, hi = [float(v) for v in box[:half]], [float(v) for v in box[half:]]
        centre = [(a + b) / 2 for a, b in zip(lo, hi, strict=True)]
        size = [b - a for a, b in zip(lo, hi, strict=True)]
        if half == 2:
            centre, size = centre + [z_offset], size + [PLANE_THICKNESS]
        out.append(MarkerSpec(f"{key}.{name}", i, "cube", frame, centre + [0.0, 0.0, 0.0], size, colour))
    return out


def position_markers(key: str, value: Any, frame: str, rgba: Sequence[float] = (1.0, 0.0, 0.0, 0.8),
                     radius: float = 0.02) -> list[MarkerSpec]:
    """Markers of one position or a mapping of positions (None components: lines, planes)."""
    colour = _rgba(rgba)
    out = []
    items = _mapping(key, value, lambda v: isinstance(v, (list, tuple)) and len(v) == 3)
    for i, (name, xyz) in enumerate(items.items()):
        if not isinstance(xyz, (list, tuple)) or len(xyz) != 3 or all(v is None for v in xyz):
            raise ValueError(f"{key}.{name}: a position is [x, y, z] with at most two nulls, got {xyz!r}")
        nulls = [k for k, v in enumerate(xyz) if v is None]
        ns = f"{key}.{name}"
        if not nulls:
            out.append(MarkerSpec(ns, i, "sphere", frame, [float(v) for v in xyz] + [0.0] * 3, [2 * radius] * 3,
                                  colour))
        elif len(nulls) == 1:
            a = [0.0 if v is None else float(v) for v in xyz]
            b = list(a)
            a[nulls[0]], b[nulls[0]] = -HALF_EXTENT, HALF_EXTENT
            out.append(MarkerSpec(ns, i, "line", frame, [0.0] * 6, [LINE_WIDTH, 0.0, 0.0], colour, points=[a, b]))
        else:
            axis = next(k for k, v in enumerate(xyz) if v is not None)
            centre = [0.0, 0.0, 0.0]
            centre[axis] = float(xyz[axis])
            size = [2 * HALF_EXTENT] * 3
            size[axis] = PLANE_THICKNESS
            out.append(MarkerSpec(ns, i, "cube", frame, centre + [0.0] * 3, size, colour))
    return out


def rotation_markers(key: str, value: Any, frame: str, rgba: Sequence[float] = (1.0, 0.0, 0.0, 0.8),
                     arrow_length: float = 0.5) -> list[MarkerSpec]:
    """Arrows of one rotation or a mapping of rotations (full ones; partial ones are an error)."""
    colour = _rgba(rgba)
    items = _mapping(key, value, lambda v: isinstance(v, (list, tuple)) and len(v) == 3)
    out = []
    for i, (name, rpy) in enumerate(items.items()):
        if not isinstance(rpy, (list, tuple)) or len(rpy) != 3 or any(v is None for v in rpy):
            raise ValueError(f"{key}.{name}: an arrow needs a full rotation [roll, pitch, yaw], got {rpy!r}")
        out.append(MarkerSpec(f"{key}.{name}", i, "arrow", frame, [0.0] * 3 + [float(v) for v in rpy],
                              [float(arrow_length), 0.02, 0.02], colour))
    return out


def link_markers(scene: Any, scene_name: str, rgba: Sequence[float] = (1.0, 0.0, 0.0, 0.8),
                 base_frame: str = "world") -> list[MarkerSpec]:
    """The collision object of a scene's link (a TaskScene); [] for a frame-type scene."""
    obj = scene.objects.get(scene_name)
    if obj is None:
        if scene_name in getattr(scene, "frames", {}):
            return []
        raise ValueError(f"{scene_name}: the scene has no link of that name (links: {', '.join(scene.objects)})")
    colour = _rgba(rgba)
    frame = obj.frame or base_frame
    pose = list(obj.xyz) + list(obj.rpy)
    ns = f"object.{scene_name}"
    if obj.type == "box":
        return [MarkerSpec(ns, 0, "cube", frame, pose, list(obj.size), colour)]
    if obj.type == "sphere":
        return [MarkerSpec(ns, 0, "sphere", frame, pose, [2 * obj.radius] * 3, colour)]
    if obj.type == "cylinder":
        return [MarkerSpec(ns, 0, "cylinder", frame, pose, [2 * obj.radius, 2 * obj.radius, obj.height], colour)]
    mesh = obj.file if "://" in obj.file else f"file://{obj.file}"
    return [MarkerSpec(ns, 0, "mesh", frame, pose, list(obj.scale), colour, mesh=mesh)]
