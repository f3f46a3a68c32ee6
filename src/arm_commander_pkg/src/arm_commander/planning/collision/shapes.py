"""Shapes of scene objects, the bodies a collision backend is built from, and query results.

* the shape descriptions of scene objects (:class:`Box`, :class:`Sphere`, :class:`Cylinder`,
  :class:`Mesh`): small frozen dataclasses, picklable, validated on construction;
* the body descriptions a backend is built from (:class:`WorldBody`, :class:`AttachedBody`,
  :class:`WorkspaceBounds`);
* the query results (:class:`Contact`, :class:`DistanceResult`).
"""
from __future__ import annotations

import dataclasses
import math
import os
from typing import Sequence, Tuple, Union

import numpy as np

from arm_commander.planning.errors import InvalidInputError
from arm_commander.validation.checks import finite_float
from arm_commander.validation.package_paths import resolve_resource_path

__all__ = ["Box", "Sphere", "Cylinder", "Mesh", "Shape", "validate_shape", "WorldBody", "AttachedBody",
           "WorkspaceBounds", "Contact", "DistanceResult", "bound_body_names"]


# ----------------------------------------------------------------------------------------------
# Shapes
# ----------------------------------------------------------------------------------------------

def _positive(value: object, what: str) -> float:
    number = finite_float(value, what, error=InvalidInputError)
    if number <= 0.0:  # echo the value as given (0.0, -1), which finite_float's bound would reformat
        raise InvalidInputError(f"{what}: {value!r} must be a positive finite number")
    return number


@dataclasses.dataclass(frozen=True)
class Box:
    """A box centred on its frame; ``size`` is the full edge lengths (x, y, z) in metres."""

    size: Tuple[float, float, float]

    def __post_init__(self) -> None:
        size = tuple(self.size) if isinstance(self.size, (list, tuple, np.ndarray)) else None
        if size is None or len(size) != 3:
            raise InvalidInputError(f"box size: {self.size!r} must be 3 edge lengths (x, y, z)")
        object.__setattr__(self, "size", tuple(_positive(s, f"box size {list(size)!r}") for s in size))


@dataclasses.dataclass(frozen=True)
class Sphere:
    """A sphere centred on its frame."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "sphere radius"))


@dataclasses.dataclass(frozen=True)
class Cylinder:
    """A cylinder centred on its frame, axis along the frame's z (the URDF convention)."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "cylinder radius"))
        object.__setattr__(self, "length", _positive(self.length, "cylinder length"))


#: Largest mesh file read (a collision mesh is kilobytes to a few MB; a bigger file is a mistake).
MAX_MESH_BYTES = 256 * 1024 * 1024


@dataclasses.dataclass(frozen=True)
class Mesh:
    """A triangle mesh file (STL, OBJ, DAE: whatever coal's assimp loader reads); ``path`` may be
    a ``file://`` or ``package://<package>/...`` URL.

    ``convex=True`` checks the mesh's convex hull instead of its triangles: conservative, and
    an order of magnitude faster for distance queries. The file is read again wherever the
    scene is rebuilt (worker processes), so ``path`` is stored absolute.
    """

    path: str
    scale: Tuple[float, float, float] = (1.0, 1.0, 1.0)
    convex: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.path, (str, os.PathLike)) or not str(self.path):
            raise InvalidInputError(f"mesh path: {self.path!r} is not a file name")
        # file:// and package://pkg/... (the published API's mesh paths) become file paths here,
        # so every core, the node and the planning worker see the same absolute file.
        path = os.path.abspath(resolve_resource_path(os.fspath(self.path), "mesh path", error=InvalidInputError))
        if not os.path.isfile(path):   # isfile: a regular file (no FIFO, device, directory)
            raise InvalidInputError(f"mesh path: {path!r} does not exist")
        size = os.path.getsize(path)
        if size > MAX_MESH_BYTES:
            raise InvalidInputError(f"mesh path: {path!r} is {size} bytes, over the {MAX_MESH_BYTES} byte limit")
        scale = tuple(self.scale) if isinstance(self.scale, (list, tuple, np.ndarray)) else None
        if scale is None or len(scale) != 3:
            raise InvalidInputError(f"mesh scale: {self.scale!r} must be 3 factors (x, y, z)")
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "scale", tuple(_positive(s, f"mesh scale {list(scale)!r}") for s in scale))
        object.__setattr__(self, "convex", bool(self.convex))


Shape = Union[Box, Sphere, Cylinder, Mesh]
_SHAPE_TYPES = (Box, Sphere, Cylinder, Mesh)


def validate_shape(shape: object, what: str = "shape") -> Shape:
    """Return ``shape`` if it is one of the shape dataclasses, else raise naming it."""
    if not isinstance(shape, _SHAPE_TYPES):
        raise InvalidInputError(f"{what}: {shape!r} is not a Box, Sphere, Cylinder or Mesh")
    return shape  # the dataclasses validated their fields on construction



# ----------------------------------------------------------------------------------------------
# Bodies and results
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class WorldBody:
    """A scene object fixed in the scene frame: name, shape and 4x4 pose."""

    name: str
    shape: Shape
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class AttachedBody:
    """An object carried by a robot link.

    ``link_pose`` is the object's pose in the link frame; ``allowed_links`` are the links it may
    touch (its parent link and the touch links).
    """

    name: str
    shape: Shape
    link: str
    link_pose: np.ndarray
    allowed_links: Tuple[str, ...]


@dataclasses.dataclass(frozen=True)
class WorkspaceBounds:
    """An axis-aligned box of the scene frame that every moving body has to stay inside."""

    minimum: Tuple[float, float, float]
    maximum: Tuple[float, float, float]

    def __post_init__(self) -> None:
        lo = np.asarray(self.minimum, dtype=float).reshape(-1)
        hi = np.asarray(self.maximum, dtype=float).reshape(-1)
        if lo.shape != (3,) or hi.shape != (3,):
            raise InvalidInputError(
                f"workspace bounds: minimum {self.minimum!r} and maximum {self.maximum!r} must be 3 values each")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise InvalidInputError(
                f"workspace bounds: minimum {lo.tolist()} / maximum {hi.tolist()} must be finite")
        bad = [axis for axis, a, b in zip("xyz", lo, hi, strict=False) if a >= b]
        if bad:
            raise InvalidInputError(
                f"workspace bounds: minimum {lo.tolist()} is not below maximum {hi.tolist()} on axis {', '.join(bad)}")
        object.__setattr__(self, "minimum", tuple(float(v) for v in lo))
        object.__setattr__(self, "maximum", tuple(float(v) for v in hi))

    def contains(self, point: Sequence[float]) -> bool:
        """Whether a point of the scene frame is inside (or on) the box."""
        p = np.asarray(point, dtype=float)
        return bool(np.all(p >= self.minimum) and np.all(p <= self.maximum))


def bound_body_names() -> Tuple[str, ...]:
    """Names under which the six walls of the workspace bounds appear in collision pairs."""
    return tuple(f"workspace_bounds[{side}]" for side in ("x_min", "x_max", "y_min", "y_max", "z_min", "z_max"))


@dataclasses.dataclass(frozen=True)
class Contact:
    """One contact of a colliding pair (``depth`` > 0 is the penetration depth in metres)."""

    body_a: str
    body_b: str
    position: Tuple[float, float, float]
    normal: Tuple[float, float, float]
    depth: float


@dataclasses.dataclass(frozen=True)
class DistanceResult:
    """Signed distance between the robot (with attached objects) and the nearest world body.

    ``distance`` < 0 means penetration (for shapes where the backend computes it; meshes report
    0 when in contact). ``body_a`` is the robot link or attached object, ``body_b`` the world
    object. ``inf`` with empty names when the scene holds nothing to measure against.
    """

    distance: float
    body_a: str = ""
    body_b: str = ""
    point_a: Tuple[float, float, float] = (math.nan, math.nan, math.nan)
    point_b: Tuple[float, float, float] = (math.nan, math.nan, math.nan)


