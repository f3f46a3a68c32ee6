"""Task scene files in the published task_trees format, read into our scene model.

The published format (task_trees `Scene`)::

    scenes:
      root:                                   # mandatory; its keys need no namespace
        named_poses: {stow: [j1, ..., jn]}    # query 'named_poses.stow'
        regions:                              # [min_x, min_y, max_x, max_y] or
          work: [-1.2, -0.6, 1.2, -0.3]       # [min_x, min_y, min_z, max_x, max_y, max_z]
        positions: {default_z: [null, null, 0.5]}
        rotations: {alpha: [3.14, 0, -0.785]}
        any_key: ...                          # application keys: query_config('any_key')
      area_1:                                 # a sub-scene: a namespace and a reference frame
        link: {type: box, dimensions: [x, y, z], xyz: [..], rpy: [..], parent_frame: root}
        rotation: rotations.alpha             # a reference to another key
        positions: {hover: [null, null, 0.4]} # query 'area_1.positions.hover'

Link types: ``box`` (dimensions = size), ``sphere`` (dimensions = radius), ``object`` (a mesh:
``model_file``, dimensions = scale) and ``frame`` (a reference frame only). A parent of ``root``
or null is the world. Everything is validated at load: an error names the file and the key path
(`scenes.shelf.link.type: ...`); nothing loads silently as an empty or partial scene. Regions use
the published component order (min_x, min_y, ..., max_x, ...), not ours.

`TaskScene` is a `TaskSceneModel` (the move library, conditions and `apply_to_commander` take it)
and offers the published query API as well (`query_config`, `exists_config`,
`key_list_under_config_key`, ...). `Scene` is its published name.
"""
from __future__ import annotations

import copy
import os
from collections import namedtuple
from typing import Any, Mapping, Optional

from task_trees.scene.model import _MISSING, FrameSpec, ObjectSpec, Region, TaskSceneModel

LinkConfig = namedtuple("LinkConfig", ["name", "type", "model_file", "dimensions", "xyz", "rpy", "parent_frame"])
LINK_TYPES = ("box", "sphere", "object", "frame")
LINK_KEYS = ("type", "model_file", "dimensions", "xyz", "rpy", "parent_frame", "frame", "name")
ROOT = "root"


class TaskScene(TaskSceneModel):
    """A task scene file in the published format (see the module text).

    ``TaskScene(path)`` reads a file (as the published ``Scene(path)``); ``TaskScene(data=...)``
    takes the parsed mapping. Logical names are the published dotted keys: ``named_poses.stow``,
    ``positions.default_z``, ``area_1.positions.hover``; root names also work without their
    section (``stow``, ``default_z``), as in our own format.
    """

    accepts_published_format = True

    def __init__(self, scene_config_file: Optional[str] = None, *, data: Optional[Mapping[str, Any]] = None,
                 source: Optional[str] = None) -> None:
        if scene_config_file is None and data is None:
            raise ValueError("TaskScene: give the path of a task scene file (the published default, a demo's "
                             "task_scene.yaml, does not exist here)")
        if scene_config_file is not None:
            if data is not None:
                raise ValueError("TaskScene: give a file path or data, not both")
            if not isinstance(scene_config_file, (str, os.PathLike)):
                raise TypeError(f"TaskScene: expected the path of a task scene file, got {scene_config_file!r}")
            source = os.fspath(scene_config_file)
            data = self.read_file(source)
        self.links: dict[str, LinkConfig] = {}
        super().__init__(data, source=source or "<scene>")

    # -- validation --------------------------------------------------------------------------
    def validate(self) -> None:
        """Validate the `scenes` branch and fill our tables (named poses, regions, ...)."""
        for key in self._data:
            if key != "scenes":
                raise self.error(key, "unknown top-level key: a task scene file in the published format has only "
                                      "'scenes' at the top level")
        scenes = self._data.get("scenes")
        if not isinstance(scenes, Mapping) or not scenes:
            raise self.error("scenes", f"expected a mapping of scene names, got {scenes!r}")
        if ROOT not in scenes:
            raise self.error("scenes", f"the mandatory '{ROOT}' scene is missing "
                                       f"(scenes: {', '.join(map(str, scenes))})")
        self.named_poses, self.regions, self.positions, self.rotations = {}, {}, {}, {}
        self.poses, self.frames, self.objects, self.links = {}, {}, {}, {}
        for name, branch in scenes.items():
            path = f"scenes.{name}"
            if not isinstance(name, str) or not name or "." in name:
                raise self.error(path, "scene names must be non-empty strings without dots")
            if branch is None:
                continue
            if not isinstance(branch, Mapping):
                raise self.error(path, f"expected a mapping of the scene's keys, got {branch!r}")
            self._scene_branch(name, branch, path)
        self.frames_in_order()   # rejects cycles of parents

    def _names(self, scene: str, section: str, item: str) -> list[str]:
        """The logical names of an item: 'area.positions.x'; for the root also 'positions.x' and 'x'."""
        if scene == ROOT:
            return [f"{section}.{item}", item]
        return [f"{scene}.{section}.{item}"]

    def _scene_branch(self, scene: str, branch: Mapping[str, Any], path: str) -> None:
        if "link" in branch:
            self._link(scene, branch["link"], f"{path}.link")
        for section, store in (("named_poses", self.named_poses), ("regions", self.regions),
                               ("positions", self.positions), ("rotations", self.rotations)):
            value = branch.get(section)
            if value is None:
                continue
            if not isinstance(value, Mapping):
                raise self.error(f"{path}.{section}", f"expected a mapping of names, got {value!r}")
            for item, spec in value.items():
                item_path = f"{path}.{section}.{item}"
                if not isinstance(item, str) or not item:
                    raise self.error(item_path, "names must be non-empty strings")
                parsed = self._item(section, spec, item_path)
                for logical in self._names(scene, section, item):
                    store.setdefault(logical, parsed)   # a root short name never hides a full one

    def _item(self, section: str, spec: Any, path: str) -> Any:
        if section == "named_poses":
            return tuple(self._numbers(spec, path, None, allow_null=False))
        if section == "regions":
            return self._published_region(spec, path)
        if isinstance(spec, str):   # a reference to another key ('rotations.alpha'): checked below
            target = self.query_config(spec, _MISSING_KEY)
            if target is _MISSING_KEY:
                raise self.error(path, f"refers to {spec!r}, which the scene does not define")
            spec = target
        return tuple(self._numbers(spec, path, (3,), allow_null=True))

    def _published_region(self, value: Any, path: str) -> Region:
        if not isinstance(value, (list, tuple)) or len(value) not in (4, 6):
            raise self.error(path, f"expected [min_x, min_y, max_x, max_y] or [min_x, min_y, min_z, max_x, max_y, "
                                   f"max_z] (the published order), got {value!r}")
        v = self._numbers(value, path, (4, 6), allow_null=False)
        half = len(v) // 2
        lows, highs = v[:half], v[half:]
        order = "[min_x, min_y, max_x, max_y]" if half == 2 else "[min_x, min_y, min_z, max_x, max_y, max_z]"
        for axis, lo, hi in zip("xyz", lows, highs, strict=False):
            if lo > hi:
                raise self.error(path, f"min_{axis} {lo:g} is greater than max_{axis} {hi:g} "
                                       f"(the published order is {order})")
        name = path.rsplit(".", 1)[-1]
        if half == 2:
            return Region(name, lows[0], highs[0], lows[1], highs[1])
        return Region(name, lows[0], highs[0], lows[1], highs[1], lows[2], highs[2])

    def _link(self, scene: str, spec: Any, path: str) -> None:
        if not isinstance(spec, Mapping):
            raise self.error(path, f"expected a mapping with type, xyz, rpy, got {spec!r}")
        self._check_keys(spec, path, LINK_KEYS)
        kind = spec.get("type")
        if kind not in LINK_TYPES:
            raise self.error(f"{path}.type", f"expected one of {', '.join(LINK_TYPES)}, got {kind!r}")
        for key in ("xyz", "rpy"):
            if key not in spec:
                raise self.error(f"{path}.{key}", "missing (a link needs type, xyz and rpy)")
        xyz, rpy = self._pose_fields(spec, path)
        if "parent_frame" in spec and "frame" in spec:
            raise self.error(path, "give parent_frame or frame (the same thing), not both")
        parent = spec.get("parent_frame", spec.get("frame"))
        if parent is not None and not isinstance(parent, str):
            raise self.error(f"{path}.parent_frame", f"expected a frame name or null, got {parent!r}")
        if parent == scene:
            raise self.error(f"{path}.parent_frame", "a scene cannot be its own parent frame")
        parent = None if parent in (None, ROOT) else parent
        dimensions, fields = self._link_geometry(kind, spec, path)
        model_file = fields.get("file")
        self.links[scene] = LinkConfig(scene, kind, model_file, dimensions, list(xyz), list(rpy), parent)
        if kind == "frame":
            self.frames[scene] = FrameSpec(scene, parent, xyz, rpy)
        else:
            our_type = {"box": "box", "sphere": "sphere", "object": "mesh"}[kind]
            self.objects[scene] = ObjectSpec(scene, our_type, xyz, rpy, parent, **fields)

    def _link_geometry(self, kind: str, spec: Mapping[str, Any], path: str) -> tuple[Any, dict]:
        dims = spec.get("dimensions")
        where = f"{path}.dimensions"
        if kind == "frame":
            return dims, {}
        if dims is None:
            raise self.error(where, f"missing (a {kind} link needs dimensions)")
        if kind == "box":
            size = self._numbers(dims, where, (3,), allow_null=False)
            if any(s <= 0 for s in size):
                raise self.error(where, f"dimensions must be > 0, got {dims!r}")
            return list(size), {"size": tuple(size)}
        if kind == "sphere":
            radius = dims[0] if isinstance(dims, (list, tuple)) and len(dims) in (1, 3) else dims
            return dims, {"radius": self._positive(radius, where)}
        scale = [dims] * 3 if not isinstance(dims, (list, tuple)) else dims
        scale = self._numbers(scale, where, (3,), allow_null=False)
        model_file = spec.get("model_file")
        if not isinstance(model_file, str) or not model_file:
            raise self.error(f"{path}.model_file", f"expected a mesh file (path, file:// or package:// URI), "
                                                   f"got {model_file!r}")
        return list(scale), {"file": self._mesh_file(model_file, f"{path}.model_file"), "scale": tuple(scale)}

    def _mesh_file(self, model_file: str, path: str) -> str:
        """A plain or file:// path is resolved against the scene file and must exist; package:// and
        http(s):// URIs are kept for the commander (ROS resolves them)."""
        if model_file.startswith(("package://", "http://", "https://")):
            return model_file
        plain = model_file[len("file://"):] if model_file.startswith("file://") else model_file
        if plain.startswith("localhost/"):
            plain = plain[len("localhost"):]
        resolved = plain if os.path.isabs(plain) else os.path.join(self._base_dir, plain)
        if not os.path.isfile(resolved):
            raise self.error(path, f"mesh file not found: {resolved}")
        return resolved

    # -- the published query API -------------------------------------------------------------
    def _full_path(self, key: str) -> str:
        if not isinstance(key, str) or not key:
            raise ValueError(f"query_config: key must be a non-empty dot-separated string, got {key!r}")
        first = key.split(".", 1)[0]
        scenes = self._data.get("scenes") or {}
        return f"scenes.{key}" if first in scenes else f"scenes.{ROOT}.{key}"

    def query_config(self, key_path: str, default: Any = _MISSING) -> Any:
        """The value at a published key ('named_poses.stow', 'shelf.positions.hover', 'grid.1.x'):
        a first part naming a scene selects it, else the root scene. A missing key raises
        SceneLookupError unless a default is given. Mappings and lists come as copies."""
        value = super().query_config(self._full_path(key_path), default)
        return copy.deepcopy(value) if isinstance(value, (Mapping, list)) else value

    def exists_config(self, key: str) -> bool:
        """True if the key exists and is not null."""
        return self.query_config(key, None) is not None

    def key_list_under_config_key(self, key: str) -> list:
        """The child keys of a mapping key ([] for a list or a value)."""
        value = self.query_config(key)
        return list(value.keys()) if isinstance(value, Mapping) else []

    def len_of_key_list_under_config_key(self, key: str) -> int:
        """The length of a list key (0 for a mapping or a value)."""
        value = self.query_config(key)
        return len(value) if isinstance(value, (list, tuple)) else 0

    def query_position_as_xyz(self, key: str, default: Any = _MISSING) -> Any:
        """The published (older) alias of query_config for positions."""
        return self.query_config(key, default)

    def query_rotation_as_rpy(self, key: str, default: Any = _MISSING) -> Any:
        """The published (older) alias of query_config for rotations."""
        return self.query_config(key, default)

    def list_scene_names(self) -> list[str]:
        return list(self._data["scenes"])

    def get_scene_config_as_dict(self, scene_name: str) -> Optional[dict]:
        """A copy of the scene's branch, or None for an unknown scene."""
        branch = self._data["scenes"].get(scene_name)
        return None if branch is None else copy.deepcopy(dict(branch))

    def _link_copy(self, name: str, frames: bool) -> Optional[LinkConfig]:
        link = self.links.get(name)
        if link is None or (link.type == "frame") != frames:
            return None
        return LinkConfig(*(copy.deepcopy(v) for v in link))

    def get_link_of_scene(self, scene_name: str) -> Optional[LinkConfig]:
        """The link of a scene with a collision object (box, sphere, object), else None."""
        return self._link_copy(scene_name, frames=False)

    def list_frame_names(self) -> list[str]:
        return [n for n, link in self.links.items() if link.type == "frame"]

    def get_frame_config_as_dict(self, frame_name: str) -> Optional[dict]:
        return self.get_scene_config_as_dict(frame_name) if frame_name in self.list_frame_names() else None

    def get_link_of_frame(self, frame_name: str) -> Optional[LinkConfig]:
        """The link of a frame-type scene, else None."""
        return self._link_copy(frame_name, frames=True)

    def list_object_names(self) -> list[str]:
        """Scenes with a collision object (the older published API)."""
        return [n for n, link in self.links.items() if link.type != "frame"]

    def get_object_config(self, object_name: str) -> Optional[LinkConfig]:
        """The older published name of get_link_of_scene."""
        return self.get_link_of_scene(object_name)

    def get_named_poses_of_root_as_dict(self) -> dict[str, list]:
        """{'named_poses.<name>': joint values} of the root scene (new lists)."""
        return {n: list(v) for n, v in self.named_poses.items() if n.startswith("named_poses.")}

    def named_pose_names(self) -> list[str]:
        """The published names of the root's named poses ('named_poses.stow', ...)."""
        return list(self.get_named_poses_of_root_as_dict())

    def apply_named_poses_to_commander(self, commander: Any) -> list[str]:
        """Register the root's named poses with the commander under their published names (as the
        published demos and TaskTreesManager._define_named_poses do). Returns the names."""
        names = self.named_pose_names()
        for name in names:
            commander.add_named_pose(name, list(self.named_poses[name]))
        return names


_MISSING_KEY = object()
Scene = TaskScene   # the published class name
