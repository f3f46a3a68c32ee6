"""Typed, validated description of the CGRAS cell (config/cgras_cell.yaml): floor, pedestal, tank.

The tank frame has its origin at the centre of the inner floor's top surface, x along the tank's
length (``inner_size[0]``), z up. Tiles lie on the inner floor (z = 0 in the tank frame), AprilTag
plates rest on the rim corners (their underside at z = wall_height).

The config holds the tank's *nominal* pose (what planning believes) and a ``true_offset`` that
only the simulator applies: ``T_world_tank_true = T_world_tank_nominal @ T_offset``, i.e. the
offset is expressed in the nominal tank frame.

    cell = load_cell("config/cgras_cell.yaml")
    cell.tile_centre(1, 2)                 # 4x4 pose of tile (1, 2) in the tank frame
    cell.tile_centre_in_world(1, 2)        # ... in the world, nominal tank pose
    cell.tank_true_pose()                  # 4x4 true pose of the tank in the world

Errors name the file, the key path and the bad value, e.g.
``config/cgras_cell.yaml: tank.inner_size: expected 2 positive numbers, got [0.5]``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np
import yaml

from arm_commander.geometry.transforms import compose, make_transform, xyzrpy_to_matrix

__all__ = [
    "CellConfigError", "Floor", "Pedestal", "Stand", "TileGrid", "AprilTagMarker", "AprilTags",
    "Tank", "Cell", "load_cell", "cell_from_dict", "APRILTAG_FAMILIES",
]

# Families we can render and detect (cv2.aruco); value = number of distinct ids.
APRILTAG_FAMILIES = {"tag36h11": 587}

RGBA = tuple[float, float, float, float]
Pose6 = tuple[float, float, float, float, float, float]

# Touching surfaces in the config (tank on stand) may disagree by rounding only.
_CONTACT_TOL = 1e-6


class CellConfigError(ValueError):
    """The cell configuration is missing a key, has a bad value, or is not valid YAML."""


# --------------------------------------------------------------------------------------------
# Dataclasses


@dataclass(frozen=True)
class Floor:
    """The room floor: a slab whose top surface is the world plane z = 0."""

    size: tuple[float, float, float]
    rgba: RGBA


@dataclass(frozen=True)
class Pedestal:
    """The column a UR10 stands on; base_link sits on its top face (see urdf/ur10_camera.urdf).
    `name` is the arm's (``robot_pedestals`` of a multi-arm cell; "" for the single arm)."""

    size: tuple[float, float, float]
    xy: tuple[float, float]
    name: str = ""

    @property
    def top_z(self) -> float:
        """World height of the top face (the floor is at z = 0)."""
        return self.size[2]


@dataclass(frozen=True)
class Stand:
    """The table under the tank: from the room floor to the tank's underside, tank footprint."""

    height: float
    rgba: RGBA


@dataclass(frozen=True)
class TileGrid:
    """Square tiles on the tank floor in a rows x cols grid; tile_x runs along the tank x axis."""

    rows: int
    cols: int
    pitch: tuple[float, float]
    size: float
    first_centre: tuple[float, float]

    def indices(self) -> list[tuple[int, int]]:
        """All (tile_x, tile_y) pairs, tile_x major."""
        return [(x, y) for x in range(self.rows) for y in range(self.cols)]

    def check_index(self, tile_x: int, tile_y: int) -> None:
        """Raises ValueError unless (tile_x, tile_y) is a tile of this grid."""
        for name, value, count in (("tile_x", tile_x, self.rows), ("tile_y", tile_y, self.cols)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < count:
                raise ValueError(
                    f"tile ({tile_x!r}, {tile_y!r}): {name} must be an integer in 0..{count - 1} "
                    f"(grid of {self.rows} x {self.cols} tiles)")

    def centre_xy(self, tile_x: int, tile_y: int) -> tuple[float, float]:
        """Centre of tile (tile_x, tile_y) in the tank frame (on the floor, z = 0)."""
        self.check_index(tile_x, tile_y)
        return (self.first_centre[0] + tile_x * self.pitch[0],
                self.first_centre[1] + tile_y * self.pitch[1])


@dataclass(frozen=True)
class AprilTagMarker:
    """One tag: its id and the centre of its plate in the tank frame (x, y)."""

    id: int
    xy: tuple[float, float]


@dataclass(frozen=True)
class AprilTags:
    """AprilTags printed on square white plates that rest on the tank rim.

    ``size`` is the edge of the tag's outer black square; ``plate_size`` the edge of the white
    plate, so the white quiet zone around the tag is (plate_size - size) / 2 wide.
    """

    family: str
    size: float
    plate_size: float
    plate_thickness: float
    markers: tuple[AprilTagMarker, ...]

    def marker(self, tag_id: int) -> AprilTagMarker:
        """The marker with id `tag_id`; ValueError if there is none."""
        for m in self.markers:
            if m.id == tag_id:
                return m
        raise ValueError(f"no AprilTag with id {tag_id!r} (ids: {[m.id for m in self.markers]})")

    @property
    def ids(self) -> list[int]:
        """Marker ids in config order."""
        return [m.id for m in self.markers]


@dataclass(frozen=True)
class Tank:
    """The water tank: an open box of inner size x, y on a stand, with tiles and AprilTags."""

    nominal_pose: Pose6
    true_offset: Pose6
    inner_size: tuple[float, float]
    wall_height: float
    wall_thickness: float
    floor_thickness: float
    water_depth: float
    rgba: RGBA
    water_rgba: RGBA
    stand: Stand
    tiles: TileGrid
    apriltags: AprilTags

    @property
    def outer_size(self) -> tuple[float, float]:
        """Outer x, y extent of the walls."""
        return (self.inner_size[0] + 2 * self.wall_thickness, self.inner_size[1] + 2 * self.wall_thickness)

    def nominal_matrix(self) -> np.ndarray:
        """T_world_tank at the nominal pose (what planning believes before calibration)."""
        return xyzrpy_to_matrix(self.nominal_pose)

    def offset_matrix(self) -> np.ndarray:
        """T_nominal_true: the true tank frame expressed in the nominal tank frame."""
        return xyzrpy_to_matrix(self.true_offset)

    def true_matrix(self) -> np.ndarray:
        """T_world_tank at the true pose: nominal composed with the offset in the tank frame."""
        return compose(self.nominal_matrix(), self.offset_matrix())

    def pose_matrix(self, use_true_pose: bool) -> np.ndarray:
        """True or nominal T_world_tank."""
        return self.true_matrix() if use_true_pose else self.nominal_matrix()

    def tile_centre(self, tile_x: int, tile_y: int) -> np.ndarray:
        """T_tank_tile: centre of the tile's top face (z = 0), axes parallel to the tank's."""
        x, y = self.tiles.centre_xy(tile_x, tile_y)
        return make_transform((x, y, 0.0))

    def marker_pose(self, tag_id: int) -> np.ndarray:
        """T_tank_marker: centre of the printed (top) face of the tag's plate, tank axes.

        The tag image is printed with its top edge towards the tank's +y and its right edge
        towards +x, so seen from above (z down the optical axis) it reads upright.
        """
        m = self.apriltags.marker(tag_id)
        return make_transform((m.xy[0], m.xy[1], self.wall_height + self.apriltags.plate_thickness))


@dataclass(frozen=True)
class Cell:
    """The whole static cell; `source` names where it was read from (for messages)."""

    frame: str
    floor: Floor
    pedestal: Pedestal
    tank: Tank
    source: str = "<dict>"
    #: Every arm's pedestal: (pedestal,) for a single-arm cell (``robot_pedestal``), one per arm
    #: for a multi-arm cell (``robot_pedestals``; `pedestal` is then the first).
    pedestals: tuple[Pedestal, ...] = ()

    def pedestal_of(self, name: str) -> Pedestal:
        """The pedestal of arm `name`; ValueError naming the known arms otherwise."""
        for p in self.pedestals:
            if p.name == name:
                return p
        raise ValueError(f"{self.source}: no pedestal for arm {name!r} (known: {[p.name for p in self.pedestals]})")

    def tank_nominal_pose(self) -> np.ndarray:
        """T_world_tank, nominal."""
        return self.tank.nominal_matrix()

    def tank_true_pose(self) -> np.ndarray:
        """T_world_tank, true (nominal composed with true_offset in the tank frame)."""
        return self.tank.true_matrix()

    def tank_pose(self, use_true_pose: bool = False) -> np.ndarray:
        """T_world_tank, true or nominal."""
        return self.tank.pose_matrix(use_true_pose)

    def tile_centre(self, tile_x: int, tile_y: int) -> np.ndarray:
        """T_tank_tile of tile (tile_x, tile_y): centre of its top face, in the tank frame."""
        return self.tank.tile_centre(tile_x, tile_y)

    def tile_centre_in_world(self, tile_x: int, tile_y: int, use_true_pose: bool = False) -> np.ndarray:
        """T_world_tile of tile (tile_x, tile_y) for the true or the nominal tank pose."""
        return self.tank_pose(use_true_pose) @ self.tile_centre(tile_x, tile_y)

    def marker_pose_in_world(self, tag_id: int, use_true_pose: bool = False) -> np.ndarray:
        """T_world_marker of AprilTag `tag_id` for the true or the nominal tank pose."""
        return self.tank_pose(use_true_pose) @ self.tank.marker_pose(tag_id)

    def water_surface_z(self, use_true_pose: bool = False) -> float:
        """World height of the water surface at the tank's centre."""
        return float((self.tank_pose(use_true_pose) @ np.array([0.0, 0.0, self.tank.water_depth, 1.0]))[2])


# --------------------------------------------------------------------------------------------
# Loading and validation


class _Section:
    """A mapping in the config plus where it is (file, dotted key path), for error messages."""

    def __init__(self, data: Any, source: str, path: str):
        self.source = source
        self.path = path
        if not isinstance(data, Mapping):
            raise self.error(path, f"expected a mapping, got {data!r}")
        self.data = data
        self.used: set[str] = set()

    def key_path(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, path: str, message: str) -> CellConfigError:
        return CellConfigError(f"{self.source}: {path or '<top level>'}: {message}")

    def raw(self, key: str, default: Any = ...) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is not ...:
                return default
            raise self.error(self.key_path(key), "missing key")
        return self.data[key]

    def section(self, key: str) -> "_Section":
        return _Section(self.raw(key), self.source, self.key_path(key))

    def number(self, key: str, *, positive: bool = False, non_negative: bool = False, default: Any = ...) -> float:
        value = self.raw(key, default)
        kind = "a positive number" if positive else "a non-negative number" if non_negative else "a number"
        if not _is_number(value) or (positive and value <= 0) or (non_negative and value < 0):
            raise self.error(self.key_path(key), f"expected {kind}, got {value!r}")
        return float(value)

    def integer(self, key: str, *, minimum: Optional[int] = None) -> int:
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, int) or (minimum is not None and value < minimum):
            kind = "an integer" if minimum is None else f"an integer >= {minimum}"
            raise self.error(self.key_path(key), f"expected {kind}, got {value!r}")
        return value

    def numbers(self, key: str, count: int, *, positive: bool = False, unit_interval: bool = False,
                default: Any = ...) -> tuple[float, ...]:
        value = self.raw(key, default)
        kind = "positive numbers" if positive else "numbers in [0, 1]" if unit_interval else "numbers"
        ok = isinstance(value, (list, tuple)) and len(value) == count and all(_is_number(v) for v in value)
        if ok and positive:
            ok = all(v > 0 for v in value)
        if ok and unit_interval:
            ok = all(0 <= v <= 1 for v in value)
        if not ok:
            raise self.error(self.key_path(key), f"expected {count} {kind}, got {value!r}")
        return tuple(float(v) for v in value)

    def string(self, key: str) -> str:
        value = self.raw(key)
        if not isinstance(value, str) or not value:
            raise self.error(self.key_path(key), f"expected a non-empty string, got {value!r}")
        return value

    def check_no_unknown_keys(self) -> None:
        unknown = sorted(str(k) for k in self.data if k not in self.used)
        if unknown:
            raise self.error(self.path, f"unknown key(s) {unknown} (known: {sorted(self.used)})")


def _is_number(value: Any) -> bool:
    # YAML booleans are ints in Python; a size of `true` is a typo, not 1.
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _pose(section: _Section, key: str) -> Pose6:
    return section.numbers(key, 6)  # type: ignore[return-value]


def _read_tiles(sec: _Section) -> TileGrid:
    tiles = TileGrid(
        rows=sec.integer("rows", minimum=1),
        cols=sec.integer("cols", minimum=1),
        pitch=sec.numbers("pitch", 2, positive=True),  # type: ignore[arg-type]
        size=sec.number("size", positive=True),
        first_centre=sec.numbers("first_centre", 2),  # type: ignore[arg-type]
    )
    sec.check_no_unknown_keys()
    if tiles.size > min(tiles.pitch) + _CONTACT_TOL:
        raise sec.error(sec.key_path("size"),
                        f"tiles of size {tiles.size} overlap at pitch {list(tiles.pitch)}")
    return tiles


def _read_apriltags(sec: _Section) -> AprilTags:
    family = sec.string("family")
    if family not in APRILTAG_FAMILIES:
        raise sec.error(sec.key_path("family"),
                        f"unsupported AprilTag family {family!r} (supported: {sorted(APRILTAG_FAMILIES)})")
    size = sec.number("size", positive=True)
    plate_size = sec.number("plate_size", positive=True)
    if plate_size <= size:
        raise sec.error(sec.key_path("plate_size"),
                        f"plate ({plate_size}) must be larger than the tag ({size}) to leave a white quiet zone")
    plate_thickness = sec.number("plate_thickness", positive=True, default=0.005)
    raw_markers = sec.raw("markers")
    if not isinstance(raw_markers, list) or not raw_markers:
        raise sec.error(sec.key_path("markers"), f"expected a non-empty list, got {raw_markers!r}")
    markers = []
    seen: set[int] = set()
    for i, raw in enumerate(raw_markers):
        m = _Section(raw, sec.source, f"{sec.key_path('markers')}[{i}]")
        tag_id = m.integer("id", minimum=0)
        if tag_id >= APRILTAG_FAMILIES[family]:
            raise m.error(m.key_path("id"), f"id {tag_id} outside {family} (0..{APRILTAG_FAMILIES[family] - 1})")
        if tag_id in seen:
            raise m.error(m.key_path("id"), f"duplicate AprilTag id {tag_id}")
        seen.add(tag_id)
        markers.append(AprilTagMarker(id=tag_id, xy=m.numbers("xy", 2)))  # type: ignore[arg-type]
        m.check_no_unknown_keys()
    sec.check_no_unknown_keys()
    return AprilTags(family=family, size=size, plate_size=plate_size, plate_thickness=plate_thickness,
                     markers=tuple(markers))


def _read_tank(sec: _Section) -> Tank:
    nominal_pose = _pose(sec, "nominal_pose")
    true_offset = _pose(sec, "true_offset")
    inner_size = sec.numbers("inner_size", 2, positive=True)
    wall_height = sec.number("wall_height", positive=True)
    wall_thickness = sec.number("wall_thickness", positive=True)
    floor_thickness = sec.number("floor_thickness", positive=True)
    water_depth = sec.number("water_depth", positive=True)
    if water_depth > wall_height:
        raise sec.error(sec.key_path("water_depth"),
                        f"water depth {water_depth} exceeds the wall height {wall_height}")
    rgba = sec.numbers("rgba", 4, unit_interval=True)
    water_rgba = sec.numbers("water_rgba", 4, unit_interval=True)

    stand_sec = sec.section("stand")
    stand = Stand(height=stand_sec.number("height", positive=True),
                  rgba=stand_sec.numbers("rgba", 4, unit_interval=True))  # type: ignore[arg-type]
    stand_sec.check_no_unknown_keys()
    # The stand carries the tank: the inner floor's top is one floor thickness above the stand.
    expected_z = stand.height + floor_thickness
    if abs(nominal_pose[2] - expected_z) > _CONTACT_TOL:
        raise sec.error(sec.key_path("nominal_pose"),
                        f"z = {nominal_pose[2]} but the tank floor top must be at stand.height + "
                        f"floor_thickness = {expected_z:g} for the tank to rest on its stand")

    tiles_sec = sec.section("tiles")
    tiles = _read_tiles(tiles_sec)
    half = tiles.size / 2
    for (tx, ty) in ((0, 0), (tiles.rows - 1, tiles.cols - 1)):
        cx, cy = tiles.centre_xy(tx, ty)
        for axis, c in ((0, cx), (1, cy)):
            if abs(c) + half > inner_size[axis] / 2 + _CONTACT_TOL:
                raise tiles_sec.error(tiles_sec.path,
                                      f"tile ({tx}, {ty}) reaches {abs(c) + half:g} from the centre along "
                                      f"{'xy'[axis]}, outside the tank's inner half-size {inner_size[axis] / 2:g}")
    apriltags = _read_apriltags(sec.section("apriltags"))
    sec.check_no_unknown_keys()
    return Tank(nominal_pose=nominal_pose, true_offset=true_offset, inner_size=inner_size,  # type: ignore[arg-type]
                wall_height=wall_height, wall_thickness=wall_thickness, floor_thickness=floor_thickness,
                water_depth=water_depth, rgba=rgba, water_rgba=water_rgba,  # type: ignore[arg-type]
                stand=stand, tiles=tiles, apriltags=apriltags)


def cell_from_dict(data: Any, source: str = "<dict>") -> Cell:
    """Validates a parsed cell config (the YAML's top-level mapping) into a Cell.

    `source` names the origin in error messages. Raises CellConfigError naming the key path and
    the bad value; unknown keys are errors too (they are usually typos).
    """
    top = _Section(data, source, "")
    frame = top.string("frame")
    floor_sec = top.section("floor")
    floor = Floor(size=floor_sec.numbers("size", 3, positive=True),  # type: ignore[arg-type]
                  rgba=floor_sec.numbers("rgba", 4, unit_interval=True, default=[0.55, 0.55, 0.52, 1.0]))  # type: ignore[arg-type]
    floor_sec.check_no_unknown_keys()
    pedestals = _read_pedestals(top)
    tank = _read_tank(top.section("tank"))
    top.check_no_unknown_keys()
    return Cell(frame=frame, floor=floor, pedestal=pedestals[0], tank=tank, source=source, pedestals=pedestals)


def _read_pedestal(sec: _Section, name: str) -> Pedestal:
    pedestal = Pedestal(size=sec.numbers("size", 3, positive=True),  # type: ignore[arg-type]
                        xy=sec.numbers("xy", 2), name=name)  # type: ignore[arg-type]
    sec.check_no_unknown_keys()
    return pedestal


def _read_pedestals(top: _Section) -> tuple[Pedestal, ...]:
    """``robot_pedestal`` (one arm) or ``robot_pedestals`` (a list of {name, size, xy}), not both."""
    if ("robot_pedestal" in top.data) == ("robot_pedestals" in top.data):
        raise top.error("robot_pedestal", "give either robot_pedestal (one arm) or robot_pedestals "
                                          "(a list, one per arm), exactly one of them")
    if "robot_pedestal" in top.data:
        return (_read_pedestal(top.section("robot_pedestal"), ""),)
    raw = top.raw("robot_pedestals")
    if not isinstance(raw, list) or not raw:
        raise top.error("robot_pedestals", f"expected a non-empty list of {{name, size, xy}}, got {raw!r}")
    pedestals: list[Pedestal] = []
    for i, entry in enumerate(raw):
        sec = _Section(entry, top.source, f"robot_pedestals[{i}]")
        name = sec.string("name")
        if any(p.name == name for p in pedestals):
            raise sec.error(sec.key_path("name"), f"duplicate arm name {name!r}")
        pedestals.append(_read_pedestal(sec, name))
    return tuple(pedestals)


def load_cell(path: str | Path) -> Cell:
    """Reads and validates a cell config YAML file (e.g. config/cgras_cell.yaml).

    Raises CellConfigError if the file cannot be read, is not valid YAML, or fails validation;
    messages start with the path as given.
    """
    source = str(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise CellConfigError(f"{source}: cannot read cell config: {exc.strerror or exc}") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CellConfigError(f"{source}: malformed YAML: {exc}") from exc
    return cell_from_dict(data, source)
