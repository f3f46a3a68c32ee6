"""The format of ``config/pickplace_cell.yaml`` (dataclasses read by the workspace's config loader).

Errors name the file and the key, e.g. ``config/pickplace_cell.yaml: belt.max_speed: expected a
number <= 0.3, got 0.5``. :mod:`pickplace.cell` turns a :class:`PickPlaceCell` into the
platform's generic cell description; :mod:`pickplace.conveyor` reads :class:`ConveyorSettings`
back from the description's extras.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

from arm_commander.validation.config_loader import ConfigError, from_mapping, load_yaml, spec

__all__ = ["PickPlaceCell", "RobotPlacement", "Belt", "RejectArea", "Bin", "OverheadCamera", "SpawnConfig",
           "ObjectKind", "ConveyorSettings", "load_pickplace_cell", "ConfigError", "MAX_BELT_SPEED"]

#: The conveyor's hardware limit [m/s] (issue: 0 .. 0.3 m/s).
MAX_BELT_SPEED = 0.3

RGBA = Tuple[float, float, float, float]


@dataclass(frozen=True)
class RobotPlacement:
    """Where the cell stands relative to one robot's base (the world frame)."""

    belt_y: float
    belt_top_z: float
    bin_xy: Tuple[float, float]
    bin_rim_z: float
    floor_z: float = 0.0
    pedestal: Optional[Tuple[float, float]] = None   # footprint of a column from the floor to z = 0

    def check(self) -> None:
        if not self.belt_top_z > self.floor_z:
            raise ValueError(f"belt_top_z: must be above floor_z ({self.floor_z}), got {self.belt_top_z}")
        if not self.bin_rim_z > self.floor_z:
            raise ValueError(f"bin_rim_z: must be above floor_z ({self.floor_z}), got {self.bin_rim_z}")


@dataclass(frozen=True)
class Floor:
    size: Tuple[float, float, float] = spec((5.0, 4.0, 0.02), positive=True)
    rgba: RGBA = spec((0.55, 0.55, 0.57, 1.0), unit_interval=True)


@dataclass(frozen=True)
class Belt:
    """The conveyor belt along world x, from ``x_start`` for ``length``; objects travel +x."""

    x_start: float = -1.7
    length: float = spec(2.7, positive=True)
    width: float = spec(0.4, positive=True)
    thickness: float = spec(0.04, positive=True)
    rgba: RGBA = spec((0.12, 0.12, 0.13, 1.0), unit_interval=True)
    stand_rgba: RGBA = spec((0.35, 0.35, 0.38, 1.0), unit_interval=True)
    speed: float = spec(0.1, non_negative=True, maximum=MAX_BELT_SPEED)
    max_speed: float = spec(MAX_BELT_SPEED, positive=True, maximum=MAX_BELT_SPEED)
    friction: float = spec(0.8, positive=True, maximum=2.0)

    def check(self) -> None:
        if self.speed > self.max_speed:
            raise ValueError(f"speed: {self.speed} exceeds max_speed {self.max_speed}")


@dataclass(frozen=True)
class RejectArea:
    """A low tray past the belt's end."""

    length: float = spec(0.6, positive=True)
    width: float = spec(0.7, positive=True)
    height: float = spec(0.06, positive=True)
    rgba: RGBA = spec((0.6, 0.25, 0.2, 1.0), unit_interval=True)


@dataclass(frozen=True)
class Bin:
    """The dispose bin: an open box of inner ``size`` and ``depth``, on a stand to the floor."""

    size: Tuple[float, float] = spec((0.4, 0.4), positive=True)
    depth: float = spec(0.2, positive=True)
    wall: float = spec(0.02, positive=True)
    rgba: RGBA = spec((0.2, 0.45, 0.25, 1.0), unit_interval=True)


@dataclass(frozen=True)
class OverheadCamera:
    """A camera looking straight down at the belt at world ``x``, ``height`` above its top;
    image x runs along the belt (+x), image y across it (-y)."""

    name: str = "overhead_camera"
    x: float = -1.2
    height: float = spec(1.0, positive=True)
    width: int = spec(480, positive=True)
    height_px: int = spec(360, positive=True)
    vertical_fov_deg: float = spec(50.0, positive=True, maximum=120.0)
    rate: float = spec(10.0, non_negative=True, maximum=60.0)


@dataclass(frozen=True)
class ObjectKind:
    """One kind of object the spawner makes: a box (size x, y, z) or a cylinder (diameter,
    diameter, height)."""

    shape: str
    size: Tuple[float, float, float] = spec(positive=True)
    mass: float = spec(0.15, positive=True)

    def check(self) -> None:
        if self.shape not in ("box", "cylinder"):
            raise ValueError(f"shape: expected 'box' or 'cylinder', got {self.shape!r}")
        if self.shape == "cylinder" and abs(self.size[0] - self.size[1]) > 1e-9:
            raise ValueError(f"size: a cylinder's first two sizes are its diameter, got {list(self.size)}")


@dataclass(frozen=True)
class SpawnConfig:
    """The seeded spawner upstream on the belt."""

    interval: float = spec(4.0, non_negative=True)   # s of sim time; 0: on request only
    seed: int = 1
    x_offset: float = spec(0.1, non_negative=True)    # from the belt's upstream end
    lateral_range: float = spec(0.1, non_negative=True)
    yaw_range: float = spec(3.14159, non_negative=True, maximum=3.1416)
    max_objects: int = spec(0, non_negative=True)     # 0: no limit
    kinds: Tuple[ObjectKind, ...] = spec(default_factory=lambda: (ObjectKind("box", (0.08, 0.06, 0.05)),),
                                         non_empty=True)
    colours: Dict[str, RGBA] = spec(default_factory=lambda: {"red": (0.85, 0.15, 0.12, 1.0)}, non_empty=True)


@dataclass(frozen=True)
class PickPlaceCell:
    """The whole file (see config/pickplace_cell.yaml)."""

    robots: Dict[str, RobotPlacement] = spec(non_empty=True)
    default_robot: str = "ur10_suction"
    frame: str = "world"
    floor: Floor = field(default_factory=Floor)
    belt: Belt = field(default_factory=Belt)
    reject_area: RejectArea = field(default_factory=RejectArea)
    bin: Bin = field(default_factory=Bin)
    camera: OverheadCamera = field(default_factory=OverheadCamera)
    spawn: SpawnConfig = field(default_factory=SpawnConfig)
    suction: Dict[str, Any] = field(default_factory=dict)   # arm_commander.sim.suction's keys

    def check(self) -> None:
        if self.default_robot not in self.robots:
            raise ValueError(f"default_robot: {self.default_robot!r} is not one of robots {sorted(self.robots)}")
        if self.spawn.lateral_range > self.belt.width / 2:
            raise ValueError(f"spawn.lateral_range: {self.spawn.lateral_range} is more than half the belt width")

    def placement(self, robot: str = "") -> RobotPlacement:
        """The placement for robot config name ``robot`` (default: default_robot); KeyError
        naming the known robots."""
        name = robot or self.default_robot
        try:
            return self.robots[name]
        except KeyError:
            raise KeyError(f"no placement for robot {name!r} in the cell config (robots: {sorted(self.robots)})") \
                from None


@dataclass(frozen=True)
class ConveyorSettings:
    """What the conveyor plug-in reads from the cell description's extras (``conveyor``): the
    belt's body and top surface, the areas objects are counted in, the spawner."""

    belt_body: str
    x_start: float
    length: float
    width: float
    belt_y: float
    top_z: float
    floor_z: float
    bin_centre: Tuple[float, float]
    bin_size: Tuple[float, float]
    bin_floor_z: float
    bin_rim_z: float
    speed: float = spec(0.1, non_negative=True, maximum=MAX_BELT_SPEED)
    max_speed: float = spec(MAX_BELT_SPEED, positive=True, maximum=MAX_BELT_SPEED)
    friction: float = spec(0.8, positive=True)
    spawn: SpawnConfig = field(default_factory=SpawnConfig)

    @classmethod
    def from_extras(cls, raw: object, source: str) -> "ConveyorSettings":
        """From the description's ``conveyor`` extra; ConfigError naming ``source`` and the key."""
        return from_mapping(cls, raw, source=source, path="extras.conveyor")


def load_pickplace_cell(path: str) -> PickPlaceCell:
    """The cell config at ``path``; ConfigError naming the file and the key for a bad value."""
    return load_yaml(PickPlaceCell, path)
