"""The YAML format of a cell description, and how nodes name the cell they use.

    root: world                       # the world / planning frame
    frames:                           # parents before children; parent defaults to the root
      - {name: fixture, pose: [0.8, 0.0, 0.4, 0, 0, 0]}
      - {name: plate, parent: fixture, pose: [0, 0, 0.1, 0, 0, 0], true_offset: [0.01, 0, 0, 0, 0, 0]}
    objects:                          # exactly one shape key each; frame defaults to the root
      - {name: table, frame: fixture, box: [0.6, 0.6, 0.02], rgba: [0.4, 0.4, 0.4, 1]}
      - {name: ball, sphere: {radius: 0.05}, pose: [1, 0, 0.05, 0, 0, 0]}
      - {name: post, cylinder: {radius: 0.02, length: 0.3}, visual: false}
      - {name: part, mesh: {path: meshes/part.stl, scale: [0.001, 0.001, 0.001]}}
      - {name: label, frame: plate, textured_quad: {size: [0.1, 0.1], texture: label.png}}
      - {name: cover, textured_mesh: {path: cover.obj, texture: cover.png}, collision: false}
    sim_plugins: []                   # module:attr simulator plug-ins the cell needs
    extras: {}                        # application data, passed through

Poses are [x, y, z, roll, pitch, yaw] or [x, y, z, qx, qy, qz, qw] in the parent frame (the
object's frame for objects). Relative file paths are relative to the YAML file. Errors name the
file and the key path, e.g. ``cell.yaml: objects[1].frame: unknown frame 'fixtur' ...``.

:func:`resolve_cell` turns a node parameter into a description: empty = no cell, a
``module:function`` factory (called with the argument, if any) or a cell YAML path.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

from arm_commander.cell.description import (
    DEFAULT_RGBA,
    Box,
    CellDescription,
    CellObject,
    Cylinder,
    Frame,
    Mesh,
    Shape,
    Sphere,
    TexturedMesh,
    TexturedQuad,
)
from arm_commander.validation.config_loader import ConfigError, from_mapping, read_yaml_file, spec
from arm_commander.validation.imports import import_spec, is_import_spec

__all__ = ["CellDescriptionError", "load_cell_description", "description_from_mapping", "resolve_cell"]


class CellDescriptionError(ConfigError):
    """A cell description that cannot be used; the message names the file and key path."""


Pose = Tuple[float, ...]
_IDENTITY: Pose = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _check_pose_length(pose: Optional[Pose], key: str) -> None:
    if pose is not None and len(pose) not in (6, 7):
        raise ValueError(f"{key}: expected 6 numbers [x, y, z, roll, pitch, yaw] or 7 [x, y, z, qx, qy, qz, qw], "
                         f"got {len(pose)}")


@dataclass(frozen=True)
class _FrameSpec:
    name: str = spec(non_empty=True)
    parent: Optional[str] = None
    pose: Pose = _IDENTITY
    true_offset: Optional[Pose] = None

    def check(self) -> None:
        _check_pose_length(self.pose, "pose")
        _check_pose_length(self.true_offset, "true_offset")


@dataclass(frozen=True)
class _SphereSpec:
    radius: float = spec(positive=True)


@dataclass(frozen=True)
class _CylinderSpec:
    radius: float = spec(positive=True)
    length: float = spec(positive=True)


@dataclass(frozen=True)
class _MeshSpec:
    path: str = spec(non_empty=True)
    scale: Tuple[float, float, float] = spec((1.0, 1.0, 1.0), positive=True)


@dataclass(frozen=True)
class _QuadSpec:
    size: Tuple[float, float] = spec(positive=True)
    texture: str = spec(non_empty=True)


@dataclass(frozen=True)
class _TexturedMeshSpec:
    path: str = spec(non_empty=True)
    texture: str = spec(non_empty=True)
    scale: Tuple[float, float, float] = spec((1.0, 1.0, 1.0), positive=True)


_SHAPE_KEYS = ("box", "sphere", "cylinder", "mesh", "textured_quad", "textured_mesh")


@dataclass(frozen=True)
class _ObjectSpec:
    name: str = spec(non_empty=True)
    frame: Optional[str] = None
    pose: Pose = _IDENTITY
    box: Optional[Tuple[float, float, float]] = spec(None, positive=True)
    sphere: Optional[_SphereSpec] = None
    cylinder: Optional[_CylinderSpec] = None
    mesh: Optional[_MeshSpec] = None
    textured_quad: Optional[_QuadSpec] = None
    textured_mesh: Optional[_TexturedMeshSpec] = None
    collision: Optional[bool] = None
    visual: bool = True
    rgba: Tuple[float, float, float, float] = spec(DEFAULT_RGBA, unit_interval=True)

    def check(self) -> None:
        _check_pose_length(self.pose, "pose")
        given = [k for k in _SHAPE_KEYS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"expected exactly one shape key of {list(_SHAPE_KEYS)}, got {given or 'none'}")


@dataclass(frozen=True)
class _CellSpec:
    root: str = spec(non_empty=True)
    frames: List[_FrameSpec] = spec(default_factory=list)
    objects: List[_ObjectSpec] = spec(default_factory=list)
    sim_plugins: List[str] = spec(default_factory=list)
    extras: Dict[str, Any] = spec(default_factory=dict)


def _file(path: str, base: Optional[Path], where: str, fail) -> str:
    full = Path(path) if base is None or os.path.isabs(path) else base / path
    if not full.is_file():
        raise fail(where, f"no such file: {full}")
    return str(full.resolve())


def _shape(obj: _ObjectSpec, where: str, base: Optional[Path], fail) -> Shape:
    if obj.box is not None:
        return Box(obj.box)
    if obj.sphere is not None:
        return Sphere(obj.sphere.radius)
    if obj.cylinder is not None:
        return Cylinder(obj.cylinder.radius, obj.cylinder.length)
    if obj.mesh is not None:
        return Mesh(_file(obj.mesh.path, base, f"{where}.mesh.path", fail), obj.mesh.scale)
    if obj.textured_quad is not None:
        q = obj.textured_quad
        return TexturedQuad(q.size, _file(q.texture, base, f"{where}.textured_quad.texture", fail))
    m = obj.textured_mesh
    assert m is not None  # check() guarantees one shape
    return TexturedMesh(_file(m.path, base, f"{where}.textured_mesh.path", fail),
                        _file(m.texture, base, f"{where}.textured_mesh.texture", fail), m.scale)


def _frames(cell: _CellSpec, fail) -> List[Frame]:
    known = {cell.root}
    frames = []
    for i, f in enumerate(cell.frames):
        if f.name in known:
            raise fail(f"frames[{i}].name", f"duplicate frame name {f.name!r}")
        parent = f.parent or cell.root
        if parent not in known:
            raise fail(f"frames[{i}].parent", f"unknown frame {parent!r}: parents must be the root or an "
                                              f"earlier frame (known: {sorted(known)})")
        known.add(f.name)
        frames.append(Frame(f.name, parent, f.pose, f.true_offset))
    return frames


def _objects(cell: _CellSpec, known: set, base: Optional[Path], fail) -> List[CellObject]:
    names: set = set()
    out = []
    for i, o in enumerate(cell.objects):
        where = f"objects[{i}]"
        if o.name in names:
            raise fail(f"{where}.name", f"duplicate object name {o.name!r}")
        names.add(o.name)
        frame = o.frame or cell.root
        if frame not in known:
            raise fail(f"{where}.frame", f"unknown frame {frame!r} (known: {sorted(known)})")
        shape = _shape(o, where, base, fail)
        collision = o.collision if o.collision is not None else not isinstance(shape, TexturedQuad)
        try:
            out.append(CellObject(o.name, shape, frame, o.pose, collision=collision, visual=o.visual, rgba=o.rgba))
        except ValueError as exc:
            raise fail(where, str(exc)) from None
    return out


def description_from_mapping(data: Any, source: str = "<dict>", base_dir: Union[str, Path, None] = None
                             ) -> CellDescription:
    """A description from parsed YAML; relative paths are relative to ``base_dir`` (default cwd)."""
    def fail(path: str, message: str) -> CellDescriptionError:
        return CellDescriptionError(f"{source}: {path}: {message}")

    cell = from_mapping(_CellSpec, data, source=source, error=CellDescriptionError)
    base = Path(base_dir) if base_dir is not None else None
    frames = _frames(cell, fail)
    objects = _objects(cell, {cell.root, *(f.name for f in frames)}, base, fail)
    for i, plugin in enumerate(cell.sim_plugins):
        if not is_import_spec(plugin):
            raise fail(f"sim_plugins[{i}]", f"expected 'package.module:attribute', got {plugin!r}")
    return CellDescription(cell.root, tuple(frames), tuple(objects), tuple(cell.sim_plugins), dict(cell.extras),
                           source)


def load_cell_description(path: Union[str, Path]) -> CellDescription:
    """Reads a cell description YAML (see the module docstring); CellDescriptionError naming the file."""
    data = read_yaml_file(path, error=CellDescriptionError, what="cell description")
    return description_from_mapping(data, str(path), Path(path).resolve().parent)


def resolve_cell(cell: Any, arg: str = "") -> Optional[CellDescription]:
    """The description a node parameter names.

    ``cell`` is None or "" (no cell), a CellDescription (returned), a ``module:function``
    factory (called with ``arg`` when it is not empty, else without arguments; it must return a
    CellDescription), or the path of a cell description YAML. Errors are CellDescriptionError.
    """
    if cell is None or cell == "":
        return None
    if isinstance(cell, CellDescription):
        return cell
    if not isinstance(cell, (str, os.PathLike)):
        raise CellDescriptionError(f"cell: expected a description, a 'module:function' factory or a YAML path, "
                                   f"got {type(cell).__name__}")
    text = os.fspath(cell)
    if is_import_spec(text) and not os.path.exists(text):
        factory = import_spec(text, "cell factory", error=CellDescriptionError)
        try:
            result = factory(arg) if arg else factory()
        except (ValueError, OSError) as exc:
            raise CellDescriptionError(f"cell factory {text!r}({arg!r}): {exc}") from None
        if not isinstance(result, CellDescription):
            raise CellDescriptionError(f"cell factory {text!r} returned {type(result).__name__}, "
                                       "not a CellDescription")
        return result
    return load_cell_description(text)
