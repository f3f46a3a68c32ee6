"""The robot config the commander loads (:class:`RobotConfig`): the planning group, its limits,
the allowed-collision matrix and the named poses of one arm, as written by the setup assistant
(:mod:`.setup_assistant`).

File layout (YAML)::

    config_version: 1
    robot_name: ur10
    urdf: ../../urdf/ur10.urdf            # relative to this file's directory, or absolute
    base_frame: world                     # the URDF's root link
    planning_joints: [shoulder_pan_joint, ...]
    end_effector_link: ee_tip
    joint_limits:
      shoulder_pan_joint: {lower: -6.28, upper: 6.28, max_velocity: 2.1, max_acceleration: 4.2,
                           acceleration_source: default}
    allowed_collisions:
      samples: 10000
      seed: 0
      checked_link_pairs: 66
      disabled: [{link1: base_link, link2: shoulder_link, reason: adjacent}, ...]
    named_poses:
      home: {shoulder_pan_joint: 0.0, ...}
    driver:                               # optional: the driver's interface names
      trajectory_action: scaled_pos_joint_traj_controller/follow_joint_trajectory
    workspace_bound:                      # optional: where frames and objects may be placed
      minimum: [-3.0, -3.0, -1.0]         # (planning frame, m; default: from the arm's reach,
      maximum: [3.0, 3.0, 3.0]            # arm_commander.planning.workspace_bound)
    moveit_group_names: [manipulator]     # optional: names GeneralCommander('<name>') finds it by
    default_velocity_scaling: 0.1         # optional, (0, 1]: the commander's starting velocity and
    default_acceleration_scaling: 0.1     # acceleration scaling (MoveIt's joint_limits.yaml default 0.1)
    end_effector_commands:                # optional: named end-effector states switched by the
      suction:                            # driver's SetIO (arm_commander.planning.end_effector_config)
        states: {"on": [{fun: 1, pin: 0, state: 1.0}], "off": [{fun: 1, pin: 0, state: 0.0}]}
        sensors: {held: {digital_in: 0}}

``driver`` (:class:`~.driver_interfaces.DriverInterfaces`) names the robot driver's action,
topics and services; missing keys take the Universal Robots ROS driver's names.

The format is described by dataclasses read with the workspace's config loader
(:mod:`arm_commander.validation.config_loader`); what needs the URDF (joint and link names,
the root, movable joints) and rules across keys (limits of named poses) are checked after it.
Every error is a :class:`RobotConfigError` reading ``"<file>: <key.path>: <problem>"``.
"""
from __future__ import annotations

import dataclasses
import os
from typing import Any, Callable, Dict, List, Mapping, NoReturn, Optional, Sequence, Tuple

import numpy as np

from arm_commander.planning.acm import REASONS, AllowedCollisionMatrix
from arm_commander.planning.driver_interfaces import DriverInterfaces
from arm_commander.planning.end_effector_config import EndEffectorCommand, parse_end_effector_commands
from arm_commander.planning.errors import InvalidInputError, ModelError, UnknownNameError
from arm_commander.planning.urdf_tree import UrdfTree, movable, read_urdf_tree
from arm_commander.validation.config_loader import ConfigError, from_mapping, read_yaml_file, spec
from arm_commander.validation.planning_limits import DEFAULT_SCALING

__all__ = ["RobotConfig", "RobotConfigError", "CONFIG_VERSION", "DEFAULT_SCALING"]

#: Format version written into (and required from) the config files.
CONFIG_VERSION = 1


class RobotConfigError(InvalidInputError, ConfigError):
    """A robot config file is unreadable or invalid; the message names file, key path and problem."""


# ----------------------------------------------------------------------------------------------
# The file format
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _JointLimits:
    lower: float
    upper: float
    max_velocity: float = spec(positive=True)
    max_acceleration: float = spec(positive=True)
    acceleration_source: Optional[str] = None  # how the generator chose max_acceleration

    def check(self) -> None:
        if self.lower > self.upper:
            raise ValueError(f"lower {self.lower} exceeds upper {self.upper}")


@dataclasses.dataclass(frozen=True)
class _DisabledPair:
    link1: str
    link2: str
    reason: str


@dataclasses.dataclass(frozen=True)
class _AllowedCollisions:
    samples: int
    seed: int
    disabled: List[_DisabledPair]
    checked_link_pairs: Optional[int] = None


@dataclasses.dataclass(frozen=True)
class _Bound:
    minimum: Tuple[float, float, float]
    maximum: Tuple[float, float, float]

    def check(self) -> None:
        if not all(lo < hi for lo, hi in zip(self.minimum, self.maximum, strict=True)):
            raise ValueError(f"minimum {list(self.minimum)} is not below maximum {list(self.maximum)} on every axis")


@dataclasses.dataclass(frozen=True)
class _Document:
    config_version: int
    robot_name: str
    urdf: str
    base_frame: str
    end_effector_link: str
    joint_limits: Dict[str, _JointLimits]
    allowed_collisions: _AllowedCollisions
    named_poses: Dict[str, Dict[str, float]]
    planning_joints: List[str] = spec(non_empty=True)  # required: spec() without a default
    driver: DriverInterfaces = spec(default_factory=DriverInterfaces)
    workspace_bound: Optional[_Bound] = None
    moveit_group_names: List[str] = spec(default_factory=list)   # GeneralCommander('<name>')
    default_velocity_scaling: float = spec(default=DEFAULT_SCALING, positive=True, maximum=1.0)
    default_acceleration_scaling: float = spec(default=DEFAULT_SCALING, positive=True, maximum=1.0)
    end_effector_commands: Any = None      # validated by parse_end_effector_commands


Fail = Callable[[str, str], NoReturn]


# ----------------------------------------------------------------------------------------------
# The runtime config
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class RobotConfig:
    """A validated robot config (see the module docstring for the file layout).

    Attributes: ``source`` (the file), ``robot_name``, ``urdf_path`` (absolute), ``base_frame``,
    ``joint_names``, ``end_effector_link``, ``lower``/``upper``/``velocity_limits``/
    ``acceleration_limits`` (per planning joint), ``allowed_collisions`` ((a, b, reason), ...),
    ``acm_samples``, ``acm_seed``, ``named_poses`` (name -> tuple in joint order), ``driver``
    (the driver's interface names), ``workspace_bound`` ((minimum, maximum) or None: the
    reach-based default of :mod:`.workspace_bound`), ``default_velocity_scaling`` and
    ``default_acceleration_scaling`` (what a GeneralCommander starts with; default 0.1),
    ``end_effector_commands`` (name -> :class:`~.end_effector_config.EndEffectorCommand`).
    """

    source: str
    robot_name: str
    urdf_path: str
    base_frame: str
    joint_names: Tuple[str, ...]
    end_effector_link: str
    lower: Tuple[float, ...]
    upper: Tuple[float, ...]
    velocity_limits: Tuple[float, ...]
    acceleration_limits: Tuple[float, ...]
    allowed_collisions: Tuple[Tuple[str, str, str], ...]
    acm_samples: int
    acm_seed: int
    named_poses: Mapping[str, Tuple[float, ...]]
    driver: DriverInterfaces = DriverInterfaces()
    workspace_bound: Optional[Tuple[Tuple[float, ...], Tuple[float, ...]]] = None
    moveit_group_names: Tuple[str, ...] = ()
    default_velocity_scaling: float = DEFAULT_SCALING
    default_acceleration_scaling: float = DEFAULT_SCALING
    end_effector_commands: Mapping[str, EndEffectorCommand] = dataclasses.field(default_factory=dict)

    @classmethod
    def load(cls, path: str) -> "RobotConfig":
        """Read and validate a config file; RobotConfigError names file, key path and problem."""
        path = os.fspath(path)
        return cls.from_dict(read_yaml_file(path, error=RobotConfigError), path)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<dict>") -> "RobotConfig":
        """Validate a parsed document; relative paths resolve against ``source``'s directory."""
        doc = from_mapping(_Document, data, source=source, error=RobotConfigError)

        def fail(key: str, problem: str) -> NoReturn:
            raise RobotConfigError(f"{source}: {key}: {problem}")

        if doc.config_version != CONFIG_VERSION:
            fail("config_version", f"unsupported version {doc.config_version} (this library reads {CONFIG_VERSION})")
        urdf_path, tree = _urdf(doc.urdf, source, fail)
        if doc.base_frame != tree.root:
            fail("base_frame", f"{doc.base_frame!r} is not the root link of {doc.urdf} ({tree.root!r})")
        joints = _planning_joints(doc.planning_joints, tree, doc.urdf, fail)
        if doc.end_effector_link not in tree.links:
            fail("end_effector_link", f"unknown link {doc.end_effector_link!r} (not in {doc.urdf})")
        limits = _limits(doc.joint_limits, joints, fail)
        acm = doc.allowed_collisions
        entries = tuple(_disabled_pair(item, f"allowed_collisions.disabled[{i}]", tree, doc.urdf, fail)
                        for i, item in enumerate(acm.disabled))
        poses = {name: _named_pose(values, f"named_poses.{name}", joints, limits, fail)
                 for name, values in doc.named_poses.items()}
        commands = parse_end_effector_commands(doc.end_effector_commands, source, error=RobotConfigError)
        return cls(source, doc.robot_name, urdf_path, doc.base_frame, tuple(joints), doc.end_effector_link,
                   tuple(lim.lower for lim in limits), tuple(lim.upper for lim in limits),
                   tuple(lim.max_velocity for lim in limits), tuple(lim.max_acceleration for lim in limits),
                   entries, acm.samples, acm.seed, poses, doc.driver,
                   None if doc.workspace_bound is None else (tuple(doc.workspace_bound.minimum),
                                                             tuple(doc.workspace_bound.maximum)),
                   tuple(doc.moveit_group_names),
                   float(doc.default_velocity_scaling), float(doc.default_acceleration_scaling), commands)

    def robot_model(self):
        """The RobotModel of the planning group, with the config's limits."""
        from arm_commander.planning.robot_model import RobotModel

        return RobotModel.from_urdf(
            self.urdf_path, list(self.joint_names), self.end_effector_link,
            dict(zip(self.joint_names, self.acceleration_limits, strict=False)),
            velocity_limits=dict(zip(self.joint_names, self.velocity_limits, strict=False)),
            position_limits=dict(zip(self.joint_names, zip(self.lower, self.upper, strict=False), strict=False)))

    def bound(self, robot=None):
        """The commander's :class:`~.workspace_bound.WorkspaceBound` (the config's, else the
        reach-based default of ``robot``, by default this config's robot model)."""
        from arm_commander.planning.workspace_bound import WorkspaceBound, default_bound

        if self.workspace_bound is not None:
            return WorkspaceBound(self.workspace_bound[0], self.workspace_bound[1],
                                  f"workspace_bound of {self.source}")
        return default_bound(robot if robot is not None else self.robot_model())

    def acm(self) -> AllowedCollisionMatrix:
        """The allowed-collision matrix of the robot."""
        return AllowedCollisionMatrix(self.allowed_collisions)

    def named_pose(self, name: str) -> np.ndarray:
        """A named configuration (joint order of ``joint_names``)."""
        try:
            return np.array(self.named_poses[name], dtype=float)
        except KeyError:
            raise UnknownNameError(f"named pose (in {self.source})", name, tuple(self.named_poses)) from None

    def planning_scene(self, robot=None, backend: str = "coal"):
        """An empty PlanningScene of this robot with the config's ACM."""
        from arm_commander.planning.scene import PlanningScene

        return PlanningScene(robot if robot is not None else self.robot_model(), self.acm(), backend=backend)


# ----------------------------------------------------------------------------------------------
# Checks against the URDF and across keys
# ----------------------------------------------------------------------------------------------

def _urdf(urdf: str, source: str, fail: Fail) -> Tuple[str, UrdfTree]:
    """(absolute URDF path, its tree); relative to the directory of ``source`` (a file)."""
    base_dir = os.path.dirname(os.path.abspath(source)) if source and not source.startswith("<") else os.getcwd()
    urdf_path = urdf if os.path.isabs(urdf) else os.path.normpath(os.path.join(base_dir, urdf))
    if not os.path.isfile(urdf_path):
        fail("urdf", f"file {urdf_path!r} does not exist")
    try:
        return urdf_path, read_urdf_tree(urdf_path)
    except ModelError as exc:
        fail("urdf", str(exc))


def _planning_joints(joints: Sequence[str], tree: UrdfTree, urdf: str, fail: Fail) -> List[str]:
    for i, j in enumerate(joints):
        if j not in tree.joints:
            fail(f"planning_joints[{i}]", f"unknown joint {j!r} (not in {urdf})")
        if not movable(tree.joints[j]):
            fail(f"planning_joints[{i}]", f"joint {j!r} is {tree.joints[j].get('type')}, not movable")
    if len(set(joints)) != len(joints):
        fail("planning_joints", f"duplicate joint names in {list(joints)}")
    return list(joints)


def _limits(limits: Mapping[str, _JointLimits], joints: Sequence[str], fail: Fail) -> List[_JointLimits]:
    for j in joints:
        if j not in limits:
            fail(f"joint_limits.{j}",
                 "missing (every planning joint needs lower, upper, max_velocity, max_acceleration)")
    extra = [k for k in limits if k not in joints]
    if extra:
        fail("joint_limits", f"entries for joints that are not planning joints: {extra}")
    return [limits[j] for j in joints]


def _disabled_pair(item: _DisabledPair, where: str, tree: UrdfTree, urdf: str, fail: Fail) -> Tuple[str, str, str]:
    for key, link in (("link1", item.link1), ("link2", item.link2)):
        if link not in tree.links:
            fail(f"{where}.{key}", f"unknown link {link!r} (not in {urdf})")
    if item.link1 == item.link2:
        fail(where, f"a link is never checked against itself ({item.link1!r})")
    if item.reason not in REASONS:
        fail(f"{where}.reason", f"unknown reason {item.reason!r} (known: {', '.join(REASONS)})")
    return (item.link1, item.link2, item.reason)


def _named_pose(values: Mapping[str, float], where: str, joints: Sequence[str], limits: Sequence[_JointLimits],
                fail: Fail) -> Tuple[float, ...]:
    missing = [j for j in joints if j not in values]
    if missing:
        fail(where, f"no value for joints {missing}")
    unknown = [k for k in values if k not in joints]
    if unknown:
        fail(where, f"values for joints that are not planning joints: {unknown}")
    for j, lim in zip(joints, limits, strict=True):
        if not lim.lower - 1e-9 <= values[j] <= lim.upper + 1e-9:
            fail(f"{where}.{j}", f"{values[j]} outside the joint limits [{lim.lower}, {lim.upper}]")
    return tuple(values[j] for j in joints)
