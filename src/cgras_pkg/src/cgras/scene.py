"""The CGRAS task scene: the tank, its tiles, z-levels and end-effector rotations (report 5.8).

`CGRASSceneModel` extends the generic `TaskSceneModel` (named poses, regions, ...) with the
logical entities of the application, read from `config/cgras_scene.yaml`:

* ``cell_config``: the cell description (config/cgras_cell.yaml) the tank comes from: nominal
  pose, inner size, walls, water depth, tile grid and AprilTags. It is the single source of truth;
  this file never repeats the tank's pose.
* ``z_level_poses``: heights of the end-effector tip in the tank frame (``hover``, ``submerged``).
* ``ee_rotation_poses``: [roll, pitch, yaw] in the tank frame, ``null`` = current value at use.
* ``tiles``: the report's list of ``{tile_x, tile_y, origin_position: [x, y], ee_rotation}``.
* ``capture_tiles`` (optional, default every tile): the tiles this arm's CaptureAllTask images,
  in this order (a two-arm cell splits the grid and schedules each arm's share so that the arms
  work apart, config/cgras_scene_arm{1,2}.yaml); ``camera_frame`` (optional,
  default ``camera_optical_frame``): the camera's link in the robot model (``arm2_camera_optical_frame``
  for a prefixed robot).
* ``base_scene`` (optional): a scene file (relative to this one) whose top-level keys this file
  overrides; the per-arm scenes of the two-arm cell are config/cgras_scene.yaml plus what differs.
* ``middle_position``, ``tilt_rotation``, ``tolerances``, ``range_finder`` (``min_distance``,
  ``reaction_time``), ``water_motion`` (``max_cartesian_speed``), ``arm_speed`` (``velocity_scaling``,
  ``acceleration_scaling``: what the CGRAS manager sets on its commander), ``calibration``.

Regions of the scene are boxes of the end-effector tip in the tank frame.

The tank pose starts as the nominal pose of the cell; `set_tank_pose()` (calibration) replaces
it. Reads and writes of the tank pose are thread-safe. Everything logical is expressed in the tank
frame, so behaviours never see world coordinates of the tank.
"""
from __future__ import annotations

import math
import os
import threading
import time
from dataclasses import dataclass
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from arm_commander.geometry import transforms as tf
from cgras.cell_model import Cell, CellConfigError, load_cell
from task_trees.scene.model import SceneConfigError, SceneLookupError, TaskSceneModel

__all__ = ["CGRASSceneModel", "TileSpec", "TankPoseRecord", "DEFAULT_SCENE_PATH", "SceneConfigError",
           "SceneLookupError"]

_REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "..", ".."))
DEFAULT_SCENE_PATH = os.path.join(_REPO, "config", "cgras_scene.yaml")

_TILE_KEYS = ("tile_x", "tile_y", "origin_position", "ee_rotation")
_TOLERANCE_DEFAULTS = {"z_level": 0.015, "xy": 0.01, "angle": 0.035, "joint": 0.02}
HOUSING_RADIUS = 0.05   # m, the camera housing (urdf/ur10_camera.urdf)
DEFAULT_CAMERA_FRAME = "camera_optical_frame"


@dataclass(frozen=True)
class TileSpec:
    """One tile: its grid index, where the end-effector goes to image it (x, y in the tank
    frame) and the name of the end-effector rotation it is imaged with."""

    tile_x: int
    tile_y: int
    origin_position: tuple
    ee_rotation: str

    @property
    def index(self) -> tuple:
        return (self.tile_x, self.tile_y)


@dataclass(frozen=True)
class TankPoseRecord:
    """The tank pose the scene currently uses and where it came from."""

    matrix: np.ndarray          # T_world_tank, 4x4
    source: str                 # "nominal (config/cgras_cell.yaml)" or "calibration ..."
    calibrated: bool
    wall_time: float


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


class CGRASSceneModel(TaskSceneModel):
    """The validated CGRAS scene (see the module docstring). Lookups raise SceneLookupError
    naming the unknown value and the known ones; loading raises SceneConfigError naming the
    file, the key path and the problem."""

    def __init__(self, data: Optional[Mapping[str, Any]] = None, source: str = "<scene>",
                 cell: Optional[Cell] = None) -> None:
        self._given_cell = cell
        self._tank_lock = threading.Lock()
        super().__init__(data, source)

    @classmethod
    def load(cls, path: str = DEFAULT_SCENE_PATH, **options: Any) -> "CGRASSceneModel":
        """Read and validate a CGRAS scene file (default: config/cgras_scene.yaml); `options`:
        `cell` (a Cell instead of the scene's cell_config)."""
        return cls(_with_base_scene(cls.read_file(path), path), source=path, **options)

    # ================================================================ validation
    def validate(self) -> None:
        self.cell = self._load_cell()
        super().validate()
        self.tank_frame = self._name("tank_frame", default="tank")
        self.z_levels = self._z_levels()
        self.ee_rotations = self._ee_rotations()
        # The generic library (DoRotate with a rotation name) resolves names through `rotations`.
        self.rotations = {**self.rotations, **self.ee_rotations}
        self.tilt_rotation = self._name("tilt_rotation", default="delta")
        if self.tilt_rotation not in self.ee_rotations:
            raise self.error("tilt_rotation", f"unknown rotation {self.tilt_rotation!r} "
                                              f"(known: {', '.join(self.ee_rotations)})")
        middle = self._data.get("middle_position", [0.0, 0.0])
        self.middle_xy = tuple(self._numbers(middle, "middle_position", (2,), allow_null=False))
        self.tiles = self._tiles()
        self.capture_tiles = self._capture_tiles()
        self.camera_frame = self._name("camera_frame", default=DEFAULT_CAMERA_FRAME)
        self.tolerances = self._tolerances()
        self.range_min_distance = self._positive_key("range_finder", "min_distance", 0.05)
        self.range_reaction_time = self._positive_key("range_finder", "reaction_time", 0.25)
        self.water_max_speed = self._positive_key("water_motion", "max_cartesian_speed", 0.1)
        # The arm's speed: velocity and acceleration scaling (missing: 0.1, the commanders' default).
        self.arm_speed = tuple(self._positive_key("arm_speed", key, 0.1) for key in ("velocity_scaling",
                                                                                      "acceleration_scaling"))
        if max(self.arm_speed) > 1.0:
            raise self.error("arm_speed", f"scaling factors are in (0, 1], got {list(self.arm_speed)}")
        self.calibration_min_tags = int(self._positive_key("calibration", "min_tags", 3))
        self.calibration_max_error_px = self._positive_key("calibration", "max_reprojection_error_px", 2.0)
        for name in ("work",):
            if name not in self.regions:
                raise self.error("regions", f"region {name!r} is required (a box over the tank, tank frame)")
        for name in ("home", "stow"):
            if name not in self.named_poses:
                raise self.error("named_poses", f"named pose {name!r} is required")
        nominal = self.cell.tank_nominal_pose()
        self._tank = TankPoseRecord(np.array(nominal, dtype=float),
                                    f"nominal ({self.cell_source}: tank.nominal_pose)", False, time.time())

    def _load_cell(self) -> Cell:
        if self._given_cell is not None:
            self.cell_source = "<given cell>"
            return self._given_cell
        ref = self._data.get("cell_config")
        if not isinstance(ref, str) or not ref:
            raise self.error("cell_config", f"expected the path of the cell description "
                                            f"(e.g. cgras_cell.yaml), got {ref!r}")
        base = self._base_dir
        path = ref if os.path.isabs(ref) else os.path.join(base, ref)
        self.cell_source = path
        try:
            return load_cell(path)
        except CellConfigError as exc:
            raise self.error("cell_config", f"cannot load the cell description: {exc}") from None
        except FileNotFoundError:
            raise self.error("cell_config", f"no such cell description file: {path}") from None

    def _name(self, key: str, default: str) -> str:
        value = self._data.get(key, default)
        if not isinstance(value, str) or not value:
            raise self.error(key, f"expected a non-empty name, got {value!r}")
        return value

    def _z_levels(self) -> dict[str, float]:
        section = self._section("z_level_poses")
        tank = self.cell.tank
        levels: dict[str, float] = {}
        for name, value in section.items():
            (z,) = self._numbers([value] if not isinstance(value, (list, tuple)) else value,
                                 f"z_level_poses.{name}", (1,), allow_null=False)
            if z <= 0.0:
                raise self.error(f"z_level_poses.{name}", f"{z:g} m is at or below the tank floor (z = 0)")
            levels[name] = z
        for name in ("hover", "submerged"):
            if name not in levels:
                known = ", ".join(levels) or "none"
                raise self.error("z_level_poses", f"z-level {name!r} is required (known: {known})")
        if levels["hover"] <= tank.wall_height + tank.apriltags.plate_thickness:
            raise self.error("z_level_poses.hover", f"{levels['hover']:g} m does not clear the rim "
                                                    f"({tank.wall_height:g} m + the AprilTag plates)")
        if not levels["submerged"] < tank.water_depth:
            raise self.error("z_level_poses.submerged", f"{levels['submerged']:g} m is not under the water "
                                                        f"surface ({tank.water_depth:g} m)")
        return levels

    def _ee_rotations(self) -> dict[str, tuple]:
        section = self._section("ee_rotation_poses")
        if not section:
            raise self.error("ee_rotation_poses", "at least one end-effector rotation is required")
        return {name: tuple(self._numbers(value, f"ee_rotation_poses.{name}", (3,), allow_null=True))
                for name, value in section.items()}

    def _tiles(self) -> dict[tuple, TileSpec]:
        raw = self._data.get("tiles")
        grid = self.cell.tank.tiles
        if not isinstance(raw, list) or not raw:
            raise self.error("tiles", f"expected a list of tiles {{tile_x, tile_y, origin_position, ee_rotation}}, "
                                      f"got {raw!r}")
        half_x = self.cell.tank.inner_size[0] / 2 - HOUSING_RADIUS
        half_y = self.cell.tank.inner_size[1] / 2 - HOUSING_RADIUS
        tiles: dict[tuple, TileSpec] = {}
        for i, entry in enumerate(raw):
            path = f"tiles[{i}]"
            if not isinstance(entry, Mapping):
                raise self.error(path, f"expected a mapping with {', '.join(_TILE_KEYS)}, got {entry!r}")
            self._check_keys(entry, path, _TILE_KEYS)
            for key in _TILE_KEYS:
                if key not in entry:
                    raise self.error(f"{path}.{key}", "missing")
            tx, ty = entry["tile_x"], entry["tile_y"]
            for key, value, count in (("tile_x", tx, grid.rows), ("tile_y", ty, grid.cols)):
                if not _is_int(value) or not 0 <= value < count:
                    raise self.error(f"{path}.{key}", f"expected an integer in 0..{count - 1} (the cell's grid is "
                                                      f"{grid.rows} x {grid.cols}), got {value!r}")
            if (tx, ty) in tiles:
                raise self.error(path, f"tile ({tx}, {ty}) is defined twice")
            origin = tuple(self._numbers(entry["origin_position"], f"{path}.origin_position", (2,), allow_null=False))
            if abs(origin[0]) > half_x or abs(origin[1]) > half_y:
                raise self.error(f"{path}.origin_position", f"{list(origin)} puts the camera housing (r "
                                                            f"{HOUSING_RADIUS:g}) into a wall: |x| <= {half_x:g} "
                                                            f"and |y| <= {half_y:g} required")
            rotation = entry["ee_rotation"]
            if rotation not in self.ee_rotations:
                raise self.error(f"{path}.ee_rotation", f"unknown rotation {rotation!r} "
                                                        f"(known: {', '.join(self.ee_rotations)})")
            if any(v is None for v in self.ee_rotations[rotation]):
                raise self.error(f"{path}.ee_rotation", f"rotation {rotation!r} has null components; a tile needs "
                                                        f"a complete rotation")
            tiles[(tx, ty)] = TileSpec(int(tx), int(ty), origin, rotation)
        missing = [idx for idx in grid.indices() if idx not in tiles]
        if missing:
            raise self.error("tiles", f"tiles {missing} of the cell's {grid.rows} x {grid.cols} grid are not defined")
        return tiles

    def _capture_tiles(self) -> tuple:
        raw = self._data.get("capture_tiles")
        self.capture_tiles_given = raw is not None
        if raw is None:
            return tuple(self.tile_indices())
        try:
            return self.parse_tile_list(raw)
        except (ValueError, KeyError) as exc:
            raise self.error("capture_tiles", str(exc).strip('"')) from None

    def parse_tile_list(self, raw: Any) -> tuple:
        """A list of tiles [[tile_x, tile_y], ...] as a tuple of indices (no repeats, non-empty);
        ValueError or SceneLookupError naming the bad entry otherwise."""
        if not isinstance(raw, (list, tuple)) or not raw:
            raise ValueError(f"expected a non-empty list of tiles [[tile_x, tile_y], ...], got {raw!r}")
        out: list[tuple] = []
        for i, entry in enumerate(raw):
            if not isinstance(entry, (list, tuple)) or len(entry) != 2:
                raise ValueError(f"tiles[{i}]: expected [tile_x, tile_y], got {entry!r}")
            index = self.tile(*entry).index
            if index in out:
                raise ValueError(f"tiles[{i}]: tile {list(index)} is listed twice")
            out.append(index)
        return tuple(out)

    def _tolerances(self) -> dict[str, float]:
        section = self._data.get("tolerances") or {}
        if not isinstance(section, Mapping):
            raise self.error("tolerances", f"expected a mapping, got {section!r}")
        self._check_keys(section, "tolerances", tuple(_TOLERANCE_DEFAULTS))
        out = dict(_TOLERANCE_DEFAULTS)
        for key, value in section.items():
            out[key] = self._positive(value, f"tolerances.{key}")
        return out

    def _positive_key(self, section_name: str, key: str, default: float) -> float:
        section = self._data.get(section_name) or {}
        if not isinstance(section, Mapping):
            raise self.error(section_name, f"expected a mapping, got {section!r}")
        if key not in section:
            return float(default)
        return self._positive(section[key], f"{section_name}.{key}")

    # ================================================================ lookups
    def lookup_z_level_pose(self, name: str) -> float:
        """Height (m, tank frame) of the end-effector tip at the z-level `name`."""
        if name not in self.z_levels:
            raise self._unknown("z-level pose", name, self.z_levels)
        return self.z_levels[name]

    def lookup_rotation(self, name: str, current_rpy: Optional[Sequence[float]] = None) -> list:
        """[roll, pitch, yaw] (tank frame) of the rotation `name`. Null components are None,
        or, when `current_rpy` is given, the current values (null = current at use time)."""
        if name not in self.ee_rotations:
            raise self._unknown("rotation", name, self.ee_rotations)
        values = list(self.ee_rotations[name])
        if current_rpy is not None:
            values = [float(current_rpy[i]) if v is None else v for i, v in enumerate(values)]
        return values

    def rotation_names(self) -> list[str]:
        return list(self.ee_rotations)

    def tile(self, tile_x: Any, tile_y: Any) -> TileSpec:
        """The tile (tile_x, tile_y); SceneLookupError naming the index and the grid otherwise."""
        rows, cols = self.grid_shape
        for name, value, count in (("tile_x", tile_x, rows), ("tile_y", tile_y, cols)):
            if not _is_int(value) or not 0 <= value < count:
                raise SceneLookupError(f"{self.source}: tile ({tile_x!r}, {tile_y!r}): {name} must be an integer in "
                                       f"0..{count - 1} (grid of {rows} x {cols} tiles)")
        return self.tiles[(int(tile_x), int(tile_y))]

    @property
    def grid_shape(self) -> tuple:
        """(rows, cols) of the tile grid: tile_x in 0..rows-1, tile_y in 0..cols-1."""
        grid = self.cell.tank.tiles
        return grid.rows, grid.cols

    def tile_indices(self) -> list[tuple]:
        return sorted(self.tiles)

    def tile_rotation(self, tile_x: int, tile_y: int) -> list:
        """The complete rotation (tank frame) a tile is imaged with, before the tilt."""
        return self.lookup_rotation(self.tile(tile_x, tile_y).ee_rotation)

    def tile_pose_in_tank(self, tile_x: int, tile_y: int, z_level: str = "hover",
                          rotation: Optional[str] = None) -> list:
        """xyzrpy of the end-effector for a tile at a z-level, in the tank frame. The rotation
        defaults to the tile's own; null components of a named rotation stay None."""
        spec = self.tile(tile_x, tile_y)
        rpy = self.lookup_rotation(rotation or spec.ee_rotation)
        return [spec.origin_position[0], spec.origin_position[1], self.lookup_z_level_pose(z_level)] + rpy

    def tile_centre_in_tank(self, tile_x: int, tile_y: int) -> list:
        """Centre of the tile on the tank floor [x, y, z] (tank frame)."""
        self.tile(tile_x, tile_y)
        return [float(v) for v in self.cell.tile_centre(tile_x, tile_y)[:3, 3]]

    def middle_position(self, z_level: Optional[str] = None) -> list:
        """[x, y, z] of the middle of the tank (tank frame); z is None (current) unless a z-level is named."""
        z = None if z_level is None else self.lookup_z_level_pose(z_level)
        return [self.middle_xy[0], self.middle_xy[1], z]

    def capture_order(self, tiles: Optional[Sequence[Sequence[int]]] = None) -> list[tuple]:
        """The tiles in the order CaptureAllTask images them: `tiles` (a list [[x, y], ...]) or
        the scene's ``capture_tiles`` in the order given (an arm sharing the tank with another
        follows the schedule written for it); without either every tile grouped by rotation (one
        rotation change per group, in the order of first appearance), serpentine within a group
        (along tile_y, reversing direction on each row of tile_x)."""
        if tiles is not None:
            return list(self.parse_tile_list(list(tiles)))
        if self.capture_tiles_given:
            return list(self.capture_tiles)
        groups: dict[str, list[tuple]] = {}
        for index in self.tile_indices():
            groups.setdefault(self.tiles[index].ee_rotation, []).append(index)
        order: list[tuple] = []
        for members in groups.values():
            rows = sorted({x for x, _ in members})
            for k, x in enumerate(rows):
                ys = sorted(y for xx, y in members if xx == x)
                order += [(x, y) for y in (ys if k % 2 == 0 else reversed(ys))]
        return order

    def tolerance(self, name: str) -> float:
        return self.tolerances[name]

    def water_depth(self) -> float:
        return self.cell.tank.water_depth

    @property
    def range_stop_allowance(self) -> float:
        """How much closer (m) the lens may still come after a reading, before the arm is at
        rest: the capped tip speed in the tank times the reaction time (reading period, tick
        period, abort and stop ramp). The range check aborts `min_distance` + this early."""
        return self.water_max_speed * self.range_reaction_time

    # ================================================================ the tank pose
    def tank_pose(self) -> np.ndarray:
        """T_world_tank (a copy) the scene uses now: nominal until a calibration set it."""
        with self._tank_lock:
            return self._tank.matrix.copy()

    def tank_pose_xyzrpy(self) -> list:
        return [float(v) for v in tf.matrix_to_xyzrpy(self.tank_pose())]

    def tank_pose_record(self) -> TankPoseRecord:
        with self._tank_lock:
            return self._tank

    @property
    def is_calibrated(self) -> bool:
        with self._tank_lock:
            return self._tank.calibrated

    def set_tank_pose(self, matrix: Any, source: str = "calibration", calibrated: bool = True) -> None:
        """Replace the tank pose (T_world_tank, 4x4 or xyzrpy), e.g. with a calibration result."""
        values = np.asarray(matrix, dtype=float)
        if values.shape == (6,):
            values = tf.xyzrpy_to_matrix(values.tolist())
        T = tf.compose(np.eye(4), values)  # validates a proper rigid transform
        with self._tank_lock:
            self._tank = TankPoseRecord(T, source, bool(calibrated), time.time())

    def reset_tank_pose(self) -> None:
        """Back to the nominal pose, not calibrated."""
        self.set_tank_pose(self.cell.tank_nominal_pose(), f"nominal ({self.cell_source}: tank.nominal_pose)",
                           calibrated=False)

    def tank_to_world(self, pose_in_tank: Sequence[float]) -> np.ndarray:
        """A pose xyzrpy in the tank frame as a 4x4 world pose (with the current tank pose)."""
        return self.tank_pose() @ tf.xyzrpy_to_matrix(list(pose_in_tank))

    def world_to_tank(self, T_world: np.ndarray) -> np.ndarray:
        """A 4x4 world pose expressed in the tank frame."""
        return tf.invert_transform(self.tank_pose()) @ np.asarray(T_world, dtype=float)

    def marker_corners_in_tank(self) -> dict[int, np.ndarray]:
        """The four corners (4x3, tank frame) of each AprilTag's black square on its plate's top
        face, in OpenCV's ArUco order: top-left, top-right, bottom-right, bottom-left as seen
        looking at the tag (its local +x right, +y up in the tag image = tank -y ... see
        cgras.calibration.marker_object_points for the orientation used)."""
        from cgras.calibration import marker_object_points
        return {m.id: marker_object_points(self.cell, m.id) for m in self.cell.tank.apriltags.markers}


def _with_base_scene(data: Any, path: str) -> Any:
    """`data` over its ``base_scene`` (top-level keys of `data` win); the base's relative
    cell_config is made absolute, so it still names the base's file from here."""
    if not isinstance(data, Mapping) or "base_scene" not in data:
        return data
    ref = data["base_scene"]
    if not isinstance(ref, str) or not ref:
        raise SceneConfigError(f"{path}: base_scene: expected the path of a scene file, got {ref!r}")
    base_path = ref if os.path.isabs(ref) else os.path.join(os.path.dirname(os.path.abspath(path)), ref)
    base = TaskSceneModel.read_file(base_path)
    if not isinstance(base, Mapping) or "base_scene" in base:
        raise SceneConfigError(f"{path}: base_scene: {base_path} must be a scene mapping without a base_scene "
                               f"of its own")
    merged = dict(base)
    cell = merged.get("cell_config")
    if isinstance(cell, str) and cell and not os.path.isabs(cell):
        merged["cell_config"] = os.path.join(os.path.dirname(base_path), cell)
    merged.update({k: v for k, v in data.items() if k != "base_scene"})
    return merged


def angle_difference(a: float, b: float) -> float:
    """Smallest signed difference a - b of two angles, in (-pi, pi]."""
    d = math.fmod(a - b + math.pi, 2 * math.pi)
    if d <= 0:
        d += 2 * math.pi
    return d - math.pi
