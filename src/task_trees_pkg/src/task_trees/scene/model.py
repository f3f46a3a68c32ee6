"""The task scene model: logical poses, regions and objects of an application (report 2.9, 5.8).

The task scene configuration file (YAML) maps the logical things behaviour trees speak of to
physical values. Recognised top-level sections::

    named_poses:  {home: [j1, ..., jn]}                    joint values
    regions:      {work: [xmin, xmax, ymin, ymax]}         2-D, or 3-D [.., zmin, zmax]
    positions:    {hover: [null, null, 1.2]}               null = the current value at use time
    rotations:    {alpha: [-3.14, 0, 0], delta: [-2.8, 0, null]}
    poses:        {above_box: [0.7, 0, 1.2, 3.14, 0, null]}    xyzrpy, null allowed
    frames:       {fixture: {parent: world, xyz: [..], rpy: [..]}}
    objects:      {table: {type: box, size: [x, y, z], xyz: [..], rpy: [..], frame: world},
                   ball: {type: sphere, radius: r, xyz: [..]},
                   post: {type: cylinder, radius: r, height: h, xyz: [..]},
                   part: {type: mesh, file: part.stl, scale: [1, 1, 1], xyz: [..]}}

Any other key is an application key, queryable with `query_config('a.b.c', default=...)`.
Loading validates everything; an error names the file, the key path and the problem, e.g.
``config/x.yaml: regions.work: expected [xmin, xmax, ymin, ymax] or a 3-D box [...], got [1, 2]``.
Applications subclass the model (override `validate()`, call super) to add their logical entities.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Optional, Sequence, Type, TypeVar, cast

from arm_commander.validation.checks import is_number
from arm_commander.validation.config_loader import read_yaml_file

_MISSING = object()
_Model = TypeVar("_Model", bound="TaskSceneModel")
RESERVED_SECTIONS = ("named_poses", "regions", "positions", "rotations", "poses", "frames", "objects")
OBJECT_TYPES = ("box", "sphere", "cylinder", "mesh")


class SceneConfigError(ValueError):
    """A task scene configuration that does not validate; the message names file, key path, problem."""


class SceneLookupError(KeyError):
    """A logical name or configuration key that the scene does not define."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


@dataclass(frozen=True)
class Region:
    """An axis-aligned region; 2-D regions ignore z."""

    name: str
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    zmin: Optional[float] = None
    zmax: Optional[float] = None

    @property
    def is_3d(self) -> bool:
        return self.zmin is not None

    def contains(self, xyz: Sequence[float]) -> bool:
        """True if the point (x, y[, z]) is inside, bounds included. A 3-D region needs z."""
        if len(xyz) < 2 or (self.is_3d and len(xyz) < 3):
            raise ValueError(f"region '{self.name}': point {list(xyz)!r} needs "
                             f"{'3' if self.is_3d else '2'} coordinates")
        x, y = float(xyz[0]), float(xyz[1])
        inside = self.xmin <= x <= self.xmax and self.ymin <= y <= self.ymax
        if inside and self.is_3d:
            z = float(xyz[2])
            inside = self.zmin <= z <= self.zmax  # type: ignore[operator]
        return inside


@dataclass(frozen=True)
class FrameSpec:
    """A custom frame of reference: its pose in the parent frame."""

    name: str
    parent: Optional[str]
    xyz: tuple
    rpy: tuple


@dataclass(frozen=True)
class ObjectSpec:
    """A collision object for the commander's planning scene."""

    name: str
    type: str
    xyz: tuple
    rpy: tuple
    frame: Optional[str]
    size: Optional[tuple] = None      # box
    radius: Optional[float] = None    # sphere, cylinder
    height: Optional[float] = None    # cylinder
    file: Optional[str] = None        # mesh
    scale: tuple = (1.0, 1.0, 1.0)    # mesh


def _is_number(x: Any) -> bool:
    """A finite real number (the validation kernel's notion; bools are not numbers)."""
    return is_number(x) and math.isfinite(float(x))


class TaskSceneModel:
    """The validated task scene. Lookups of logical names raise SceneLookupError naming the
    known names; `query_config` returns a default for missing keys when one is given."""

    def __init__(self, data: Optional[Mapping[str, Any]] = None, source: str = "<scene>") -> None:
        if data is None:
            data = {}
        self.source = source
        if not isinstance(data, Mapping):
            raise SceneConfigError(f"{source}: expected a mapping at the top level, got {type(data).__name__}")
        self._data: dict[str, Any] = dict(data)
        # Relative mesh paths are relative to the scene file; a scene built from a dict uses the cwd.
        self._base_dir = os.getcwd() if source.startswith("<") else os.path.dirname(os.path.abspath(source))
        self.named_poses: dict[str, tuple] = {}
        self.regions: dict[str, Region] = {}
        self.positions: dict[str, tuple] = {}
        self.rotations: dict[str, tuple] = {}
        self.poses: dict[str, tuple] = {}
        self.frames: dict[str, FrameSpec] = {}
        self.objects: dict[str, ObjectSpec] = {}
        self.validate()

    @classmethod
    def load(cls: Type[_Model], path: str, **options: Any) -> _Model:
        """Read and validate a YAML task scene file; `options` go to the constructor (a
        subclass's extra arguments). A file in the published task_trees format (top-level
        `scenes`) read through TaskSceneModel itself comes back as a
        `task_trees.scene.published_format.TaskScene`."""
        data = cls.read_file(path)
        if cls is TaskSceneModel and isinstance(data, Mapping) and "scenes" in data:
            from task_trees.scene.published_format import TaskScene  # the subclass imports this module
            return cast(_Model, TaskScene(data=data, source=path, **options))
        return cls(data, source=path, **options)

    @staticmethod
    def read_file(path: str) -> Any:
        """The parsed YAML of a task scene file ({} for an empty one); SceneConfigError naming
        the path for a missing, unreadable, oversized or malformed file."""
        data = read_yaml_file(path, error=SceneConfigError, what="task scene file")
        return {} if data is None else data

    # -- validation --------------------------------------------------------------------------
    def error(self, key_path: str, problem: str) -> SceneConfigError:
        return SceneConfigError(f"{self.source}: {key_path}: {problem}")

    def validate(self) -> None:
        """Validate the recognised sections. Subclasses validate their keys and call super()."""
        if "scenes" in self._data and not getattr(self, "accepts_published_format", False):
            raise self.error("scenes", "this is a task scene in the published task_trees format (top-level "
                                       "'scenes'), which this model does not read: load it with "
                                       "TaskSceneModel.load(path) or task_trees.scene.published_format.TaskScene")
        self.named_poses = {n: tuple(self._numbers(v, f"named_poses.{n}", None, allow_null=False))
                            for n, v in self._section("named_poses").items()}
        self.regions = {n: self._region(n, v) for n, v in self._section("regions").items()}
        self.positions = {n: tuple(self._numbers(v, f"positions.{n}", (3,), allow_null=True))
                          for n, v in self._section("positions").items()}
        self.rotations = {n: tuple(self._numbers(v, f"rotations.{n}", (3,), allow_null=True))
                          for n, v in self._section("rotations").items()}
        self.poses = {n: tuple(self._numbers(v, f"poses.{n}", (6,), allow_null=True))
                      for n, v in self._section("poses").items()}
        self.frames = {n: self._frame(n, v) for n, v in self._section("frames").items()}
        self.frames_in_order()   # rejects cycles
        self.objects = {n: self._object(n, v) for n, v in self._section("objects").items()}

    def _section(self, name: str) -> dict[str, Any]:
        value = self._data.get(name)
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            raise self.error(name, f"expected a mapping of names, got {value!r}")
        for key in value:
            if not isinstance(key, str) or not key:
                raise self.error(f"{name}.{key}", "names must be non-empty strings")
        return dict(value)

    def _numbers(self, value: Any, path: str, lengths: Optional[Iterable[int]], *, allow_null: bool) -> list:
        lengths = tuple(lengths) if lengths is not None else None
        if not isinstance(value, (list, tuple)) or (lengths is not None and len(value) not in lengths) or not value:
            want = f"a list of {' or '.join(map(str, lengths))} numbers" if lengths else "a non-empty list of numbers"
            raise self.error(path, f"expected {want}, got {value!r}")
        out: list[Optional[float]] = []
        for i, x in enumerate(value):
            if x is None and allow_null:
                out.append(None)
            elif _is_number(x):
                out.append(float(x))
            else:
                allowed = "a number or null" if allow_null else "a number"
                raise self.error(f"{path}[{i}]", f"expected {allowed}, got {x!r}")
        return out

    def _region(self, name: str, value: Any) -> Region:
        path = f"regions.{name}"
        if not isinstance(value, (list, tuple)) or len(value) not in (4, 6) or not all(_is_number(v) for v in value):
            raise self.error(path, f"expected [xmin, xmax, ymin, ymax] or a 3-D box "
                                   f"[xmin, xmax, ymin, ymax, zmin, zmax] of numbers, got {value!r}")
        v = [float(x) for x in value]
        for axis, (lo, hi) in zip("xyz", zip(v[0::2], v[1::2], strict=False), strict=False):
            if lo > hi:
                raise self.error(path, f"{axis}min {lo:g} is greater than {axis}max {hi:g}")
        return Region(name, *v) if len(v) == 6 else Region(name, v[0], v[1], v[2], v[3])

    def _pose_fields(self, spec: Mapping[str, Any], path: str) -> tuple[tuple, tuple]:
        xyz = tuple(self._numbers(spec.get("xyz", [0, 0, 0]), f"{path}.xyz", (3,), allow_null=False))
        rpy = tuple(self._numbers(spec.get("rpy", [0, 0, 0]), f"{path}.rpy", (3,), allow_null=False))
        return xyz, rpy

    def _check_keys(self, spec: Mapping[str, Any], path: str, allowed: Iterable[str]) -> None:
        allowed = tuple(allowed)
        for key in spec:
            if key not in allowed:
                raise self.error(f"{path}.{key}", f"unknown key (known: {', '.join(allowed)})")

    def _frame(self, name: str, spec: Any) -> FrameSpec:
        path = f"frames.{name}"
        if not isinstance(spec, Mapping):
            raise self.error(path, f"expected a mapping with parent, xyz, rpy, got {spec!r}")
        self._check_keys(spec, path, ("parent", "xyz", "rpy"))
        parent = spec.get("parent")
        if parent is not None and not isinstance(parent, str):
            raise self.error(f"{path}.parent", f"expected a frame name, got {parent!r}")
        if parent == name:
            raise self.error(f"{path}.parent", "a frame cannot be its own parent")
        xyz, rpy = self._pose_fields(spec, path)
        return FrameSpec(name, parent, xyz, rpy)

    def frames_in_order(self) -> list[FrameSpec]:
        """Frames ordered parents first (a parent outside the file is the commander's)."""
        ordered: list[FrameSpec] = []
        state: dict[str, str] = {}

        def visit(name: str, chain: list[str]) -> None:
            if state.get(name) == "done":
                return
            if state.get(name) == "visiting":
                raise self.error(f"frames.{name}.parent", f"cycle of parents: {' -> '.join(chain + [name])}")
            state[name] = "visiting"
            parent = self.frames[name].parent
            if parent in self.frames:
                visit(parent, chain + [name])
            state[name] = "done"
            ordered.append(self.frames[name])

        for frame_name in self.frames:
            visit(frame_name, [])
        return ordered

    def _object(self, name: str, spec: Any) -> ObjectSpec:
        path = f"objects.{name}"
        if not isinstance(spec, Mapping):
            raise self.error(path, f"expected a mapping with type and geometry, got {spec!r}")
        kind = spec.get("type")
        if kind not in OBJECT_TYPES:
            raise self.error(f"{path}.type", f"expected one of {', '.join(OBJECT_TYPES)}, got {kind!r}")
        common = ("type", "xyz", "rpy", "frame")
        extra = {"box": ("size",), "sphere": ("radius",), "cylinder": ("radius", "height"),
                 "mesh": ("file", "scale")}[kind]
        self._check_keys(spec, path, common + extra)
        xyz, rpy = self._pose_fields(spec, path)
        frame = spec.get("frame")
        if frame is not None and not isinstance(frame, str):
            raise self.error(f"{path}.frame", f"expected a frame name, got {frame!r}")
        fields: dict[str, Any] = {}
        if kind == "box":
            size = self._numbers(spec.get("size"), f"{path}.size", (3,), allow_null=False)
            if any(s <= 0 for s in size):
                raise self.error(f"{path}.size", f"dimensions must be > 0, got {spec.get('size')!r}")
            fields["size"] = tuple(size)
        if kind in ("sphere", "cylinder"):
            fields["radius"] = self._positive(spec.get("radius"), f"{path}.radius")
        if kind == "cylinder":
            fields["height"] = self._positive(spec.get("height"), f"{path}.height")
        if kind == "mesh":
            file = spec.get("file")
            if not isinstance(file, str) or not file:
                raise self.error(f"{path}.file", f"expected a mesh file path, got {file!r}")
            resolved = file if os.path.isabs(file) else os.path.join(self._base_dir, file)
            if not os.path.isfile(resolved):
                raise self.error(f"{path}.file", f"mesh file not found: {resolved}")
            fields["file"] = resolved
            scale = spec.get("scale", [1, 1, 1])
            fields["scale"] = tuple(self._numbers(scale, f"{path}.scale", (3,), allow_null=False))
        return ObjectSpec(name, kind, xyz, rpy, frame, **fields)

    def _positive(self, value: Any, path: str) -> float:
        if not _is_number(value) or float(value) <= 0:
            raise self.error(path, f"expected a number > 0, got {value!r}")
        return float(value)

    # -- queries -----------------------------------------------------------------------------
    def _unknown(self, kind: str, name: Any, known: Iterable[str]) -> SceneLookupError:
        return SceneLookupError(f"{self.source}: unknown {kind} {name!r} (known: {', '.join(sorted(known)) or 'none'})")

    def query_config(self, key_path: str, default: Any = _MISSING) -> Any:
        """The value at a dotted key path ('fixture.slots.rows'; list items by index: 'slots.0.x').
        Returns `default` if a key is missing, or raises SceneLookupError when no default is given."""
        if not isinstance(key_path, str) or not key_path:
            raise ValueError(f"query_config: key path must be a non-empty string, got {key_path!r}")
        node: Any = self._data
        walked: list[str] = []
        for part in key_path.split("."):
            walked.append(part)
            if isinstance(node, Mapping) and part in node:
                node = node[part]
            elif isinstance(node, (list, tuple)) and part.lstrip("-").isdigit() and -len(node) <= int(part) < len(node):
                node = node[int(part)]
            else:
                if default is not _MISSING:
                    return default
                raise SceneLookupError(f"{self.source}: no key {'.'.join(walked)!r} (looking up {key_path!r})")
        return node

    def has_named_pose(self, name: str) -> bool:
        return name in self.named_poses

    def named_pose(self, name: str) -> list[float]:
        """Joint values of a named pose (a new list)."""
        if name not in self.named_poses:
            raise self._unknown("named pose", name, self.named_poses)
        return list(self.named_poses[name])

    def region(self, name: str) -> Region:
        if name not in self.regions:
            raise self._unknown("region", name, self.regions)
        return self.regions[name]

    def in_region(self, xyz: Sequence[float], name: str) -> bool:
        """True if the point is inside the named region (2-D regions test x and y only)."""
        return self.region(name).contains(xyz)

    def position(self, name: str) -> list[Optional[float]]:
        """[x, y, z] of a logical position; None components mean the current value at use time."""
        if name not in self.positions:
            raise self._unknown("position", name, self.positions)
        return list(self.positions[name])

    def rotation(self, name: str) -> list[Optional[float]]:
        """[roll, pitch, yaw] of a logical rotation; None components mean the current value."""
        if name not in self.rotations:
            raise self._unknown("rotation", name, self.rotations)
        return list(self.rotations[name])

    def pose(self, name: str) -> list[Optional[float]]:
        """xyzrpy of a logical pose; None components mean the current value."""
        if name not in self.poses:
            raise self._unknown("pose", name, self.poses)
        return list(self.poses[name])

    def application_keys(self) -> list[str]:
        """Top-level keys that are not recognised sections (the application's own)."""
        return [k for k in self._data if k not in RESERVED_SECTIONS]

    # -- the commander -----------------------------------------------------------------------
    def apply_to_commander(self, commander: Any) -> list[str]:
        """Add the frames (parents first) and objects to the commander's scene. Returns the names
        added, in order. Raises AttributeError naming the commander method that is missing."""
        added: list[str] = []
        for frame in self.frames_in_order():
            _method(commander, "add_custom_transform")(frame.name, list(frame.xyz), list(frame.rpy), frame.parent)
            added.append(frame.name)
        for obj in self.objects.values():
            xyz, rpy = list(obj.xyz), list(obj.rpy)
            if obj.type == "box":
                assert obj.size is not None  # validated: a box has a size
                _method(commander, "add_box_to_scene")(obj.name, list(obj.size), xyz, rpy, obj.frame)
            elif obj.type == "sphere":
                _method(commander, "add_sphere_to_scene")(obj.name, obj.radius, xyz, obj.frame)
            elif obj.type == "cylinder":
                _method(commander, "add_cylinder_to_scene")(obj.name, obj.radius, obj.height, xyz, rpy, obj.frame)
            else:
                _method(commander, "add_object_to_scene")(obj.name, obj.file, list(obj.scale), xyz, rpy, obj.frame)
            added.append(obj.name)
        return added


def _method(commander: Any, name: str) -> Any:
    method = getattr(commander, name, None)
    if not callable(method):
        raise AttributeError(f"the commander {type(commander).__name__} has no {name}() to apply the task scene")
    return method
