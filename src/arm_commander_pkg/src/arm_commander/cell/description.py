"""The generic work-cell description: named frames in a tree and the objects hanging on them.

A :class:`CellDescription` is what an application gives the platform about its static cell.
The simulator builds its PyBullet world from it (``arm_commander.sim.cell_bodies``), the
commander builds its baseline planning scene from its collision objects
(:mod:`arm_commander.cell.planning_scene`), and a URDF of it can be written for rviz and
robot_state_publisher (:mod:`arm_commander.cell.urdf_writer`).

* The **root** frame is the world / planning frame; every other :class:`Frame` has a parent
  (the root or an earlier frame) and a pose in it, so the frames form a tree. A frame may carry
  a ``true_offset``: where the simulator's reality differs from the nominal pose, expressed in
  the nominal frame (``T_parent_true = pose @ true_offset``); planning never sees it, which
  gives calibration something to find.
* Each :class:`CellObject` hangs on one frame with a pose in it, has a shape, ``collision`` /
  ``visual`` flags and a colour. Shapes: :class:`Box`, :class:`Sphere`, :class:`Cylinder`,
  :class:`Mesh` (a file), and, for what cameras must see, :class:`TexturedQuad` (an image on a
  flat rectangle) and :class:`TexturedMesh` (a mesh with UVs plus its image). Moving a frame
  moves every object of its subtree rigidly.
* ``sim_plugins`` names simulator plug-ins (``module:attr``) the cell needs (application-only
  effects, see ``arm_commander.sim.plugins``); ``extras`` carries application data the
  platform passes through untouched (plug-ins read it).

Build one in code with :class:`arm_commander.cell.builder.CellBuilder` or from YAML with
:func:`arm_commander.cell.loader.load_cell_description`.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Tuple, Union

import numpy as np

from arm_commander.geometry.poses import pose_matrix
from arm_commander.validation.checks import check_name, finite_float, finite_vector

__all__ = ["Box", "Sphere", "Cylinder", "Mesh", "TexturedQuad", "TexturedMesh", "Shape", "Frame",
           "CellObject", "CellDescription", "DEFAULT_RGBA", "TEXTURED_SHAPES"]

RGBA = Tuple[float, float, float, float]
#: Colour of an object that names none.
DEFAULT_RGBA: RGBA = (0.7, 0.7, 0.7, 1.0)


def _positive_tuple(value: Any, length: int, name: str) -> Tuple[float, ...]:
    vec = finite_vector(value, length, name)
    if not all(v > 0 for v in vec):
        raise ValueError(f"{name}: expected {length} positive numbers, got {list(vec)}")
    return tuple(float(v) for v in vec)


def _existing_file(value: Any, name: str) -> str:
    if not isinstance(value, (str, os.PathLike)) or not str(value):
        raise ValueError(f"{name}: expected a file path, got {value!r}")
    path = os.path.abspath(os.fspath(value))
    if not os.path.isfile(path):
        raise ValueError(f"{name}: no such file: {path}")
    return path


@dataclass(frozen=True)
class Box:
    """A box centred on its pose; ``size`` is the full edge lengths (x, y, z) in metres."""

    size: Tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", _positive_tuple(self.size, 3, "box size"))


@dataclass(frozen=True)
class Sphere:
    """A sphere centred on its pose."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", finite_float(self.radius, "sphere radius", positive=True))


@dataclass(frozen=True)
class Cylinder:
    """A cylinder centred on its pose, axis along z (the URDF convention)."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", finite_float(self.radius, "cylinder radius", positive=True))
        object.__setattr__(self, "length", finite_float(self.length, "cylinder length", positive=True))


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh file (OBJ, STL, DAE), scaled per axis; the path is stored absolute."""

    path: str
    scale: Tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", _existing_file(self.path, "mesh path"))
        object.__setattr__(self, "scale", _positive_tuple(self.scale, 3, "mesh scale"))


@dataclass(frozen=True)
class TexturedQuad:
    """An image on a flat rectangle ``size`` (x, y) centred on its pose, normal +z.

    Image right is +x and image top +y: seen from above (looking down -z) it reads as drawn.
    It has no thickness, so it is visual only. ``texture`` is a PNG (or any image PyBullet reads).
    """

    size: Tuple[float, float]
    texture: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", _positive_tuple(self.size, 2, "textured quad size"))
        object.__setattr__(self, "texture", _existing_file(self.texture, "textured quad texture"))


@dataclass(frozen=True)
class TexturedMesh:
    """A mesh with texture coordinates (an OBJ with ``vt`` lines) and the image mapped onto it."""

    path: str
    texture: str
    scale: Tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", _existing_file(self.path, "textured mesh path"))
        object.__setattr__(self, "texture", _existing_file(self.texture, "textured mesh texture"))
        object.__setattr__(self, "scale", _positive_tuple(self.scale, 3, "textured mesh scale"))


Shape = Union[Box, Sphere, Cylinder, Mesh, TexturedQuad, TexturedMesh]
_SHAPES = (Box, Sphere, Cylinder, Mesh, TexturedQuad, TexturedMesh)
#: Shapes that carry an image.
TEXTURED_SHAPES = (TexturedQuad, TexturedMesh)


def _check_rgba(value: Any, name: str) -> RGBA:
    vec = finite_vector(value, 4, name)
    if not all(0.0 <= v <= 1.0 for v in vec):
        raise ValueError(f"{name}: expected 4 numbers in [0, 1], got {list(vec)}")
    return tuple(float(v) for v in vec)  # type: ignore[return-value]


@dataclass(frozen=True, eq=False)
class Frame:
    """A named frame: its parent's name and its pose (4x4, or any pose format) in the parent."""

    name: str
    parent: str
    pose: Any = field(default_factory=lambda: np.eye(4))
    true_offset: Any = None

    def __post_init__(self) -> None:
        check_name(self.name, "frame name")
        check_name(self.parent, f"parent of frame {self.name!r}")
        object.__setattr__(self, "pose", pose_matrix(self.pose, f"frame {self.name!r} pose"))
        if self.true_offset is not None:
            object.__setattr__(self, "true_offset",
                               pose_matrix(self.true_offset, f"frame {self.name!r} true_offset"))

    def pose_in_parent(self, true_pose: bool = False) -> np.ndarray:
        """T_parent_frame, nominal or (with ``true_pose``) with the true offset applied."""
        if true_pose and self.true_offset is not None:
            return self.pose @ self.true_offset
        return self.pose.copy()


@dataclass(frozen=True, eq=False)
class CellObject:
    """One object of the cell: a shape at ``pose`` in ``frame`` (see the module docstring)."""

    name: str
    shape: Shape
    frame: str
    pose: Any = field(default_factory=lambda: np.eye(4))
    collision: bool = True
    visual: bool = True
    rgba: RGBA = DEFAULT_RGBA

    def __post_init__(self) -> None:
        check_name(self.name, "object name")
        if not isinstance(self.shape, _SHAPES):
            raise ValueError(f"object {self.name!r}: shape must be one of "
                             f"{[s.__name__ for s in _SHAPES]}, got {type(self.shape).__name__}")
        check_name(self.frame, f"frame of object {self.name!r}")
        object.__setattr__(self, "pose", pose_matrix(self.pose, f"object {self.name!r} pose"))
        object.__setattr__(self, "rgba", _check_rgba(self.rgba, f"object {self.name!r} rgba"))
        object.__setattr__(self, "collision", bool(self.collision))
        object.__setattr__(self, "visual", bool(self.visual))
        if self.collision and isinstance(self.shape, TexturedQuad):
            raise ValueError(f"object {self.name!r}: a textured quad has no thickness; it cannot be a collision object")
        if not (self.collision or self.visual):
            raise ValueError(f"object {self.name!r}: neither collision nor visual; it would not exist anywhere")


@dataclass(frozen=True, eq=False)
class CellDescription:
    """Frames, objects, simulator plug-ins and application extras of one cell."""

    root: str
    frames: Tuple[Frame, ...] = ()
    objects: Tuple[CellObject, ...] = ()
    sim_plugins: Tuple[str, ...] = ()
    extras: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<python>"

    def __post_init__(self) -> None:
        check_name(self.root, "root frame")
        object.__setattr__(self, "frames", tuple(self.frames))
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "sim_plugins", tuple(self.sim_plugins))
        known = {self.root}
        for frame in self.frames:
            if frame.name in known:
                raise ValueError(f"{self.source}: duplicate frame name {frame.name!r}")
            if frame.parent not in known:
                raise ValueError(f"{self.source}: frame {frame.name!r}: parent {frame.parent!r} is not the root "
                                 f"or an earlier frame (known: {sorted(known)})")
            known.add(frame.name)
        names: set = set()
        for obj in self.objects:
            if obj.name in names:
                raise ValueError(f"{self.source}: duplicate object name {obj.name!r}")
            if obj.frame not in known:
                raise ValueError(f"{self.source}: object {obj.name!r}: unknown frame {obj.frame!r} "
                                 f"(known: {sorted(known)})")
            names.add(obj.name)

    # ------------------------------------------------------------------ frames
    def frame_names(self) -> Tuple[str, ...]:
        """Every frame but the root, parents before children."""
        return tuple(f.name for f in self.frames)

    def frame(self, name: str) -> Frame:
        """The frame ``name`` (not the root); KeyError listing the known frames."""
        for f in self.frames:
            if f.name == name:
                return f
        raise KeyError(f"{self.source}: no frame {name!r} (frames: {list(self.frame_names())})")

    def frame_pose(self, name: str, true_pose: bool = False) -> np.ndarray:
        """T_root_frame (identity for the root), nominal or true."""
        T = np.eye(4)
        while name != self.root:
            f = self.frame(name)
            T = f.pose_in_parent(true_pose) @ T
            name = f.parent
        return T

    def subtree(self, name: str) -> Tuple[str, ...]:
        """``name`` and every frame below it."""
        if name != self.root:
            self.frame(name)
        out = [name]
        for f in self.frames:  # parents come first, so one pass finds every descendant
            if f.parent in out:
                out.append(f.name)
        return tuple(out)

    # ------------------------------------------------------------------ objects
    def object(self, name: str) -> CellObject:
        """The object ``name``; KeyError listing the known objects."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(f"{self.source}: no object {name!r} (objects: {[o.name for o in self.objects]})")

    def object_pose(self, name: str, true_pose: bool = False) -> np.ndarray:
        """T_root_object, nominal or true."""
        obj = self.object(name)
        return self.frame_pose(obj.frame, true_pose) @ obj.pose

    def objects_on(self, frame: str) -> Tuple[CellObject, ...]:
        """The objects hanging on ``frame`` or on a frame below it (they move with it)."""
        below = set(self.subtree(frame))
        return tuple(o for o in self.objects if o.frame in below)

    def collision_objects(self) -> Tuple[CellObject, ...]:
        """The objects with collision geometry."""
        return tuple(o for o in self.objects if o.collision)

    # ------------------------------------------------------------------ derived descriptions
    def with_frame_pose(self, name: str, pose: Any) -> "CellDescription":
        """A copy with frame ``name`` at ``pose`` in its parent (its true offset kept)."""
        f = self.frame(name)
        frames = tuple(dataclasses.replace(x, pose=pose) if x is f else x for x in self.frames)
        return dataclasses.replace(self, frames=frames)

    def summary(self) -> Dict[str, List[str]]:
        """Frame and object names, for messages."""
        return {"frames": [self.root, *self.frame_names()], "objects": [o.name for o in self.objects]}
