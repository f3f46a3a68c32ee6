"""Parameters of the simulated UR10 driver, with their defaults, types and checks.

`SimDriverConfig.from_mapping(params, source)` builds the typed configuration from a nested
dict (the node's private ROS parameters, or `config/sim_driver.yaml`). Unknown keys and badly
typed values are errors that name the key path and the source, e.g.
``~tolerances.goal_position: expected a number, got 'abc'``. `config/sim_driver.yaml` lists the
same defaults as the dataclasses below (a unit test keeps them equal).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Tuple

UR10_JOINTS: Tuple[str, ...] = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")


class ConfigError(ValueError):
    """A parameter is unknown, of the wrong type or out of range; the message names it."""


@dataclass(frozen=True)
class JointsConfig:
    """The controlled joints, their start configuration and their acceleration limits."""

    names: Tuple[str, ...] = UR10_JOINTS
    # Arm up over the pedestal, forearm forward, camera looking down: clear of the cell.
    initial_positions: Dict[str, float] = field(default_factory=lambda: {
        "shoulder_pan_joint": 0.0, "shoulder_lift_joint": -1.5708, "elbow_joint": 1.5708,
        "wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708, "wrist_3_joint": 0.0})
    # rad/s^2. The URDF has none; these keep the rated torques of the UR10 with its 1.2 kg housing.
    acceleration_limits: Dict[str, float] = field(default_factory=lambda: {
        "shoulder_pan_joint": 5.0, "shoulder_lift_joint": 5.0, "elbow_joint": 7.0,
        "wrist_1_joint": 10.0, "wrist_2_joint": 10.0, "wrist_3_joint": 10.0})


@dataclass(frozen=True)
class ControlConfig:
    """PyBullet POSITION_CONTROL gains (the motor's ERP-like position gain and velocity gain)."""

    position_gain: float = 0.3
    velocity_gain: float = 1.0


@dataclass(frozen=True)
class TolerancesConfig:
    """Defaults used where a goal's JointTolerance is 0 (control_msgs semantics), in rad, rad/s, s."""

    start_position: float = 0.01       # first point at time 0 vs the measured position
    path_position: float = 0.1         # desired vs measured while the trajectory runs
    path_velocity: float = 0.0         # 0: not checked
    goal_position: float = 0.005       # final point vs the measured position
    goal_velocity: float = 0.01
    goal_time: float = 1.0             # goal_time_tolerance when the goal gives 0
    stopped_velocity: float = 0.001    # every joint below this: the arm is at rest


@dataclass(frozen=True)
class StopConfig:
    """How the arm is brought to rest."""

    cancel_deceleration_scale: float = 0.5   # cancel / path abort: this fraction of the limits
    hard_deceleration_scale: float = 1.0     # stop service, e-stop, protective stop
    settle_timeout: float = 1.0              # s of sim time after the ramp to reach rest


@dataclass(frozen=True)
class SafetyConfig:
    """Protective-stop contact detection."""

    check_self_collision: bool = True
    # Contacts closer than this (m; negative = penetration) count. 0: touching or penetrating.
    contact_distance: float = 0.0
    # Extra link pairs never checked against each other, e.g. [[upper_arm_link, wrist_1_link]].
    allowed_contacts: Tuple[Tuple[str, str], ...] = ()
    # After a reset, a pair still touching may go this much deeper (m) while backing out.
    reset_depth_margin: float = 0.002


@dataclass(frozen=True)
class RangeFinderConfig:
    """Ray-cast range finder along the x axis of `frame` (sensor_msgs/Range conventions)."""

    frame: str = "range_finder_frame"
    rate: float = 20.0
    min_range: float = 0.02
    max_range: float = 2.0
    field_of_view: float = 0.01


@dataclass(frozen=True)
class CameraConfig:
    """Pinhole camera rendered from `frame` (REP-103 optical: z forward, x right, y down)."""

    frame: str = "camera_optical_frame"
    width: int = 640
    height: int = 480
    vertical_fov_deg: float = 60.0
    near: float = 0.01
    far: float = 5.0


@dataclass(frozen=True)
class TopicsConfig:
    """Names of the driver's ROS interfaces (resolved in the node's namespace)."""

    joint_states: str = "joint_states"
    command: str = "command"
    command_status: str = "command_status"
    trajectory_action: str = "follow_joint_trajectory"
    robot_status: str = "robot_status"
    estop: str = "estop"
    stop_service: str = "stop"
    reset_service: str = "reset"
    range: str = "range_finder"
    image: str = "camera/image_raw"
    camera_info: str = "camera/camera_info"
    capture_service: str = "camera/capture"


@dataclass(frozen=True)
class SimDriverConfig:
    """Every parameter of the simulated driver. Rates are in Hz of simulated time."""

    robot_description_param: str = "robot_description"
    cell_config: str = ""            # cell description YAML or module:function factory; empty: robot only
    cell_arg: str = ""               # argument of the cell factory (e.g. the application's cell file)
    sim_plugins: Tuple[str, ...] = ()  # module:attr sim plug-ins besides the cell's own
    texture_dir: str = ""            # generated textured meshes; empty: <tmp>/arm_commander_cell_meshes
    use_true_cell_pose: bool = True  # the simulator is the one place that knows the true frame poses
    gui: bool = False
    real_time_factor: float = 1.0    # 1 wall clock; >1 faster; <= 0 as fast as possible
    publish_clock: bool = True       # publish /clock when /use_sim_time is true (one clock source!)
    physics_rate: float = 500.0
    joint_state_rate: float = 125.0
    clock_rate: float = 500.0
    feedback_rate: float = 25.0
    status_rate: float = 2.0
    gravity: Tuple[float, float, float] = (0.0, 0.0, -9.81)
    joints: JointsConfig = field(default_factory=JointsConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    tolerances: TolerancesConfig = field(default_factory=TolerancesConfig)
    stop: StopConfig = field(default_factory=StopConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    range_finder: RangeFinderConfig = field(default_factory=RangeFinderConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    topics: TopicsConfig = field(default_factory=TopicsConfig)

    @property
    def physics_dt(self) -> float:
        """Fixed physics step in seconds."""
        return 1.0 / self.physics_rate

    def steps_per(self, rate: float) -> int:
        """Physics steps between two events of `rate` Hz (sim time); the rate must divide evenly."""
        return max(1, int(round(self.physics_rate / rate)))

    @classmethod
    def from_mapping(cls, params: Mapping[str, Any], source: str = "parameters") -> "SimDriverConfig":
        """Typed configuration from nested `params`; missing keys keep their defaults.

        Raises ConfigError naming the key path and `source` for an unknown key, a value of the
        wrong type, a value out of range, or joint dicts that do not cover `joints.names`.
        """
        config = _build(cls, params, source, "")
        _check(config, source)
        return config

    def replace(self, **changes) -> "SimDriverConfig":
        """A copy with top-level fields replaced (validated like from_mapping)."""
        config = dataclasses.replace(self, **changes)
        _check(config, "replace()")
        return config


def _build(cls, params: Mapping[str, Any], source: str, prefix: str):
    if not isinstance(params, Mapping):
        raise ConfigError(f"{source}: {prefix or 'parameters'}: expected a mapping, got {params!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(params) - set(fields))
    if unknown:
        raise ConfigError(f"{source}: unknown parameter(s) {', '.join(prefix + k for k in unknown)} "
                          f"(known under {prefix or 'the top level'}: {', '.join(sorted(fields))})")
    values = {}
    for name, value in params.items():
        f = fields[name]
        default = getattr(cls(), name)
        values[name] = _coerce(value, default, f"{prefix}{name}", source)
    return cls(**values)


def _coerce(value, default, path: str, source: str):
    where = f"{source}: {path}"
    if dataclasses.is_dataclass(default):
        return _build(type(default), value, source, path + ".")
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if isinstance(default, float):
        return _number(value, where)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    if isinstance(default, dict):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping of joint name to number, got {value!r}")
        return {str(k): _number(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        if path.endswith("allowed_contacts"):
            pairs = []
            for i, pair in enumerate(value):
                if (not isinstance(pair, (list, tuple)) or len(pair) != 2
                        or not all(isinstance(n, str) for n in pair)):
                    raise ConfigError(f"{where}[{i}]: expected a pair of link names, got {pair!r}")
                pairs.append((pair[0], pair[1]))
            return tuple(pairs)
        if path == "sim_plugins":
            if not all(isinstance(n, str) and n for n in value):
                raise ConfigError(f"{where}: expected a list of 'module:attr' plug-in specs, got {value!r}")
            return tuple(value)
        if path.endswith("names"):
            if not all(isinstance(n, str) for n in value):
                raise ConfigError(f"{where}: expected a list of joint names, got {value!r}")
            return tuple(value)
        if len(value) != len(default):
            raise ConfigError(f"{where}: expected {len(default)} numbers, got {value!r}")
        return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))
    raise ConfigError(f"{where}: unsupported parameter type")  # pragma: no cover - table above


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return value


def _check(c: SimDriverConfig, source: str) -> None:
    def positive(path, value):
        if not value > 0:
            raise ConfigError(f"{source}: {path}: must be > 0, got {value!r}")

    def non_negative(path, value):
        if not value >= 0:
            raise ConfigError(f"{source}: {path}: must be >= 0, got {value!r}")

    for name in ("physics_rate", "joint_state_rate", "clock_rate", "feedback_rate", "status_rate"):
        positive(name, getattr(c, name))
    for name in ("joint_state_rate", "clock_rate", "feedback_rate"):
        rate = getattr(c, name)
        if rate > c.physics_rate or abs(c.physics_rate / rate - round(c.physics_rate / rate)) > 1e-6:
            raise ConfigError(f"{source}: {name}: {rate} Hz must divide physics_rate "
                              f"({c.physics_rate} Hz) into a whole number of steps")
    names = c.joints.names
    if not names:
        raise ConfigError(f"{source}: joints.names: no joints")
    if len(set(names)) != len(names):
        raise ConfigError(f"{source}: joints.names: duplicate joint names in {list(names)}")
    for key in ("initial_positions", "acceleration_limits"):
        table = getattr(c.joints, key)
        missing = [n for n in names if n not in table]
        extra = [n for n in table if n not in names]
        if missing or extra:
            raise ConfigError(f"{source}: joints.{key}: must give exactly the joints {list(names)}"
                              + (f"; missing {missing}" if missing else "")
                              + (f"; unknown {extra}" if extra else ""))
    for n, a in c.joints.acceleration_limits.items():
        positive(f"joints.acceleration_limits.{n}", a)
    for f in dataclasses.fields(TolerancesConfig):
        non_negative(f"tolerances.{f.name}", getattr(c.tolerances, f.name))
    positive("tolerances.stopped_velocity", c.tolerances.stopped_velocity)
    for name in ("cancel_deceleration_scale", "hard_deceleration_scale"):
        value = getattr(c.stop, name)
        if not 0 < value <= 1:
            raise ConfigError(f"{source}: stop.{name}: must be in (0, 1], got {value!r}")
    positive("stop.settle_timeout", c.stop.settle_timeout)
    non_negative("safety.reset_depth_margin", c.safety.reset_depth_margin)
    positive("control.position_gain", c.control.position_gain)
    non_negative("control.velocity_gain", c.control.velocity_gain)
    r = c.range_finder
    positive("range_finder.rate", r.rate)
    non_negative("range_finder.min_range", r.min_range)
    if not r.max_range > r.min_range:
        raise ConfigError(f"{source}: range_finder.max_range: must exceed min_range "
                          f"({r.min_range}), got {r.max_range!r}")
    cam = c.camera
    positive("camera.width", cam.width)
    positive("camera.height", cam.height)
    if not 0 < cam.vertical_fov_deg < 180:
        raise ConfigError(f"{source}: camera.vertical_fov_deg: must be in (0, 180), got {cam.vertical_fov_deg!r}")
    positive("camera.near", cam.near)
    if not cam.far > cam.near:
        raise ConfigError(f"{source}: camera.far: must exceed camera.near ({cam.near}), got {cam.far!r}")
