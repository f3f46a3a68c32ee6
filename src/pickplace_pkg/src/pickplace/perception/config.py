"""The perception configuration: where the belt is, which objects may lie on it, and how the
detector and the tracker decide (a dataclass format for `arm_commander.validation.config_loader`).

Everything geometric is in one reference frame (``belt.frame``, usually world): the belt's top
surface is the plane z = ``belt.z``, objects are detected inside the belt's rectangle
``x_min..x_max`` x ``y_min..y_max`` of that frame and rest upright on it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Literal, Optional, Tuple

from arm_commander.validation.config_loader import ConfigError, from_mapping, load_yaml, spec

__all__ = ["BeltRegion", "ObjectType", "DetectorConfig", "TrackerConfig", "PerceptionConfig",
           "load_perception_config", "perception_config_from_mapping", "DEFAULT_PALETTE"]

# Named colours for the colour class of a detected object (mean RGB -> nearest name).
DEFAULT_PALETTE: Dict[str, Tuple[int, int, int]] = {
    "red": (200, 40, 40), "green": (40, 170, 60), "blue": (40, 70, 200), "yellow": (220, 200, 40),
    "orange": (230, 120, 30), "white": (225, 225, 225), "black": (25, 25, 25), "grey": (128, 128, 128),
}


@dataclass(frozen=True)
class BeltRegion:
    """The belt's top surface: a horizontal rectangle of the reference frame ``frame``."""

    z: float
    x_min: float
    x_max: float
    y_min: float
    y_max: float
    frame: str = spec("world", non_empty=True)
    # Unit direction the belt carries objects in (tracks out of view move along it at the belt speed).
    direction: Tuple[float, float, float] = (1.0, 0.0, 0.0)

    def check(self) -> None:
        if not (self.x_min < self.x_max and self.y_min < self.y_max):
            raise ValueError(f"belt rectangle x {self.x_min}..{self.x_max}, y {self.y_min}..{self.y_max} is empty")
        if sum(d * d for d in self.direction) < 1e-12:
            raise ValueError(f"belt direction {list(self.direction)} has no length")

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True when (x, y) lies on the belt, `margin` beyond its edges included."""
        return (self.x_min - margin <= x <= self.x_max + margin) and (self.y_min - margin <= y <= self.y_max + margin)


@dataclass(frozen=True)
class ObjectType:
    """One kind of object the belt may carry. size: box length, width, height (length >= width);
    cylinder diameter, diameter, height [m]."""

    shape: Literal["box", "cylinder"]
    size: Tuple[float, float, float] = spec(positive=True)

    def check(self) -> None:
        if self.shape == "cylinder" and abs(self.size[0] - self.size[1]) > 1e-9:
            raise ValueError(f"cylinder size {list(self.size)}: the first two values are its diameter, twice")
        if self.size[0] < self.size[1]:
            raise ValueError(f"box size {list(self.size)}: length (first) must be >= width (second)")


@dataclass(frozen=True)
class DetectorConfig:
    """How objects are segmented against the belt and measured."""

    belt: BeltRegion
    # The kinds of objects: their heights place the top face, their footprints classify a blob.
    # Empty: every blob is measured with `default_height` and reported as what its fill says.
    object_types: List[ObjectType] = field(default_factory=list)
    default_height: float = spec(0.05, positive=True)
    # A pixel is an object's when its RGB is farther than this from the belt's (median) colour
    # (L1 distance: the sum of the three channels' differences, 0..765).
    colour_threshold: float = spec(60.0, positive=True)
    min_pixels: int = spec(40, positive=True)           # smaller blobs are noise
    max_footprint: float = spec(0.25, positive=True)    # m^2: larger blobs are not objects
    # Blobs within this many pixels of the image border or of the belt's edge are cut off: skipped.
    border_margin_px: int = spec(2, non_negative=True)
    # Footprint fill (area / bounding rectangle area) above which a blob is a box (a disc: pi/4).
    box_fill: float = spec(0.89, unit_interval=True)
    # A blob whose footprint is farther than this from every object type (m, sum over l and w) is
    # not an object of the cell (two touching objects, the arm over the belt): dropped, or with
    # `report_unmatched` reported with its measured size and confidence 0.
    max_size_error: float = spec(0.02, positive=True)
    report_unmatched: bool = False
    palette: Dict[str, Tuple[int, int, int]] = field(default_factory=lambda: dict(DEFAULT_PALETTE))


@dataclass(frozen=True)
class TrackerConfig:
    """How detections become tracks with identities and velocities."""

    gate: float = spec(0.06, positive=True)              # m: farthest a detection may be from a prediction
    min_observations: int = spec(2, positive=True)       # frames before a track is published
    max_missed: int = spec(3, non_negative=True)         # frames in view without a detection -> lost
    velocity_window: float = spec(0.6, positive=True)    # s of observations the velocity is fitted over
    max_window: int = spec(12, minimum=2)                # at most this many observations in the fit
    coast_time: float = spec(30.0, positive=True)        # s a track may be predicted out of view
    # Tracks predicted farther than this past the belt's rectangle are forgotten (fell off / taken).
    belt_margin: float = spec(0.05, non_negative=True)


@dataclass(frozen=True)
class PerceptionConfig:
    """The detector and the tracker of the perception node."""

    detector: DetectorConfig
    tracker: TrackerConfig = field(default_factory=TrackerConfig)


def perception_config_from_mapping(data: object, source: str = "<perception config>") -> PerceptionConfig:
    """A PerceptionConfig from parsed YAML / a ROS param dict (ConfigError naming the key)."""
    return from_mapping(PerceptionConfig, data, source=source)


def load_perception_config(path: str, *, error: Optional[type] = None) -> PerceptionConfig:
    """A PerceptionConfig from a YAML file (ConfigError naming the file and key)."""
    return load_yaml(PerceptionConfig, path, error=error or ConfigError)
