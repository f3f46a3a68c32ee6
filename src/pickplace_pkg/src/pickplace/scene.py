"""The pick-and-place task scene: where the arm waits, where it drops, how it approaches (report 5.8).

`PickPlaceScene` extends the generic `TaskSceneModel` with the application's logical entities,
read from ``config/pickplace_scene.yaml`` into typed settings (`PickPlaceSettings`, loaded with
the workspace's dataclass config loader, so every error names the file and the key path):

* ``ready_pose``: xyzrpy in the world frame, where the arm waits for objects (above the belt);
* ``dispose_pose``: xyzrpy in the world frame, the cup over the bin;
* ``hunting_offset``, ``grasp_offset``, ``lift_offset``: xyzrpy of the suction tip in an
  object's frame (origin at its top face centre, z up): above it while hunting, pressed onto its
  top face to grasp, and raised with it once held;
* ``belt``: the belt's direction of motion in the world frame and its far end;
* ``pick_region`` / ``perception_region``: [xmin, xmax, ymin, ymax] (world) of the belt where the
  cup can meet objects and where the camera sees them;
* ``timing``, ``tracking``, ``grasp``, ``end_effector``, ``arm_speed``: the numbers of the tree.

``robots: {<robot name>: {...}}`` overrides any of these for one robot (the Panda reaches less
far than the UR10); `PickPlaceScene.load(path, robot='panda')` applies them.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any, Mapping, Optional, Tuple

from arm_commander.validation.config_loader import from_mapping, spec
from task_trees.scene.model import Region, SceneConfigError, TaskSceneModel

__all__ = ["PickPlaceScene", "PickPlaceSettings", "DEFAULT_SCENE_PATH", "SceneConfigError"]

_REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "..", ".."))
DEFAULT_SCENE_PATH = os.path.join(_REPO, "config", "pickplace_scene.yaml")

Pose6 = Tuple[float, float, float, float, float, float]
Box4 = Tuple[float, float, float, float]


@dataclass(frozen=True)
class BeltSettings:
    """The belt as the tree sees it: objects move along `direction` (world, unit vector after
    loading) until their position along it passes `end` (then they fall off)."""

    direction: Tuple[float, float, float] = (1.0, 0.0, 0.0)
    end: float = spec(1.0, doc="position along `direction` of the belt's far end [m]")
    frame: str = spec("world", non_empty=True, doc="frame of poses, regions and object frames")

    def check(self) -> None:
        if math.hypot(*self.direction) < 1e-6:
            raise ValueError(f"belt.direction: expected a non-zero vector, got {list(self.direction)}")


@dataclass(frozen=True)
class TimingSettings:
    """Seconds of robot time."""

    approach_time: float = spec(2.0, positive=True, doc="start of the hunt -> converged above the object")
    pick_time: float = spec(3.0, positive=True, doc="converged -> lifted")
    entry_lead: float = spec(0.5, non_negative=True, doc="the hunt starts this long before the object enters "
                                                         "the pick region")
    follow_settle: float = spec(0.3, non_negative=True, doc="within tolerance this long: following")
    converge_timeout: float = spec(6.0, positive=True)
    grasp_timeout: float = spec(1.0, positive=True, doc="suction on -> vacuum sensor on")
    release_timeout: float = spec(1.5, positive=True)
    lost_after: float = spec(0.6, positive=True, doc="unseen this long inside the camera's view: lost")
    wait_for_objects: float = spec(30.0, positive=True, doc="no reachable object this long: give up waiting")


@dataclass(frozen=True)
class TrackingSettings:
    position_tolerance: float = spec(0.006, positive=True)
    follow_tolerance: float = spec(0.015, positive=True, doc="following: within the top face, the descent "
                                                             "converges to position_tolerance")
    orientation_tolerance: float = spec(0.05, positive=True)
    stale_after: float = spec(0.5, positive=True)
    max_target_speed: float = spec(0.35, positive=True, doc="fastest object the tree asks the arm to follow [m/s]")
    frame_prefix: str = spec("object_", non_empty=True)


@dataclass(frozen=True)
class GraspSettings:
    max_attempts: int = spec(3, positive=True)
    attach_held: bool = True       # the held object as an attached box in the planning scene
    keep_tool_yaw: bool = True     # the tool keeps the ready pose's yaw (the cup does not care about the object's)


@dataclass(frozen=True)
class EndEffectorSettings:
    """The robot config's end-effector command (commander `set_end_effector`)."""

    command: str = spec("suction", non_empty=True)
    on: str = spec("on", non_empty=True)
    off: str = spec("off", non_empty=True)
    held_sensor: str = spec("held", non_empty=True)
    touch_links: Tuple[str, ...] = ("suction_cup",)   # links a held object may touch (planning scene)


@dataclass(frozen=True)
class ArmSpeed:
    velocity_scaling: float = spec(1.0, positive=True, maximum=1.0)
    acceleration_scaling: float = spec(1.0, positive=True, maximum=1.0)


@dataclass(frozen=True)
class PickPlaceSettings:
    """The application keys of the scene file (see the module docstring)."""

    ready_pose: Pose6
    dispose_pose: Pose6
    pick_region: Box4
    perception_region: Box4
    hunting_offset: Pose6 = (0.0, 0.0, 0.08, math.pi, 0.0, 0.0)
    grasp_offset: Pose6 = (0.0, 0.0, -0.002, math.pi, 0.0, 0.0)
    lift_offset: Pose6 = (0.0, 0.0, 0.06, math.pi, 0.0, 0.0)
    ready_joints: Optional[Tuple[float, ...]] = None   # the ready pose as joints (same configuration each time)
    safe_height: float = spec(0.3, doc="world z of the tip below which the arm first rises")
    pose_tolerance: float = spec(0.02, positive=True, doc="at the ready/dispose pose [m]")
    belt: BeltSettings = dataclasses.field(default_factory=BeltSettings)
    timing: TimingSettings = dataclasses.field(default_factory=TimingSettings)
    tracking: TrackingSettings = dataclasses.field(default_factory=TrackingSettings)
    grasp: GraspSettings = dataclasses.field(default_factory=GraspSettings)
    end_effector: EndEffectorSettings = dataclasses.field(default_factory=EndEffectorSettings)
    arm_speed: ArmSpeed = dataclasses.field(default_factory=ArmSpeed)

    def check(self) -> None:
        for name in ("pick_region", "perception_region"):
            xmin, xmax, ymin, ymax = getattr(self, name)
            if xmin > xmax or ymin > ymax:
                raise ValueError(f"{name}: expected [xmin, xmax, ymin, ymax], got {list(getattr(self, name))}")


_APP_KEYS = tuple(f.name for f in dataclasses.fields(PickPlaceSettings))
_OTHER_KEYS = ("robots", "named_poses", "regions", "positions", "rotations", "poses", "frames", "objects")


def _merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict:
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


class PickPlaceScene(TaskSceneModel):
    """The validated pick-and-place scene (see the module docstring)."""

    def __init__(self, data: Optional[Mapping[str, Any]] = None, source: str = "<scene>", *,
                 robot: Optional[str] = None) -> None:
        self.robot = robot
        super().__init__(data, source)

    def validate(self) -> None:
        super().validate()
        data = {k: v for k, v in self._data.items() if k in _APP_KEYS}
        unknown = sorted(str(k) for k in self._data if k not in _APP_KEYS and k not in _OTHER_KEYS)
        if unknown:
            known = ", ".join(sorted(_APP_KEYS + _OTHER_KEYS))
            raise self.error(", ".join(unknown), f"unknown key(s) (known: {known})")
        robots = self._data.get("robots") or {}
        if not isinstance(robots, Mapping):
            raise self.error("robots", f"expected a mapping of robot names to overrides, got {robots!r}")
        if self.robot is not None and self.robot in robots:
            override = robots[self.robot]
            if not isinstance(override, Mapping):
                raise self.error(f"robots.{self.robot}", f"expected a mapping of overrides, got {override!r}")
            data = _merge(data, override)
        self.settings: PickPlaceSettings = from_mapping(PickPlaceSettings, data, source=self.source,
                                                        error=SceneConfigError)
        d = self.settings.belt.direction
        norm = math.hypot(*d)
        self.belt_direction: Tuple[float, float, float] = (d[0] / norm, d[1] / norm, d[2] / norm)
        self.pick_region = Region("pick_region", *self.settings.pick_region)
        self.perception_region = Region("perception_region", *self.settings.perception_region)

    @classmethod
    def load_default(cls, path: Optional[str] = None, robot: Optional[str] = None) -> "PickPlaceScene":
        """The scene of `path` (default: config/pickplace_scene.yaml) for `robot`."""
        return cls.load(path or DEFAULT_SCENE_PATH, robot=robot)

    def along_belt(self, xyz: Any) -> float:
        """Position of a world point along the belt's direction [m]."""
        d = self.belt_direction
        return float(xyz[0] * d[0] + xyz[1] * d[1] + xyz[2] * d[2])
