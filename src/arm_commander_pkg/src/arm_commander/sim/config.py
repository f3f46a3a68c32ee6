"""Parameters of the simulated UR10 driver, with their defaults, types and checks.

`SimDriverConfig.from_mapping(params, source)` builds the typed configuration from a nested
dict (the node's private ROS parameters, or `config/sim_driver.yaml`) with the workspace's one
config loader (:mod:`arm_commander.validation.config_loader`): the dataclasses below are the
format, :func:`~arm_commander.validation.config_loader.spec` gives the per-field bounds and
`SimDriverConfig.check` the rules across fields. Unknown keys and badly typed values are errors
that name the source and the key path, e.g.
``~: tolerances.goal_position: expected a number, got 'abc'``. `config/sim_driver.yaml` lists the
same defaults as the dataclasses below (a unit test keeps them equal).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Tuple

from arm_commander.validation.config_loader import ConfigError, from_mapping, spec

__all__ = ["UR10_JOINTS", "ConfigError", "JointsConfig", "ControlConfig", "TolerancesConfig", "StopConfig",
           "SafetyConfig", "RangeFinderConfig", "CameraConfig", "RobotControllerConfig", "TopicsConfig",
           "SimDriverConfig"]

UR10_JOINTS: Tuple[str, ...] = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")


@dataclass(frozen=True)
class JointsConfig:
    """The controlled joints, their start configuration and their acceleration limits."""

    names: Tuple[str, ...] = spec(UR10_JOINTS, non_empty=True)
    # Arm up over the pedestal, forearm forward, camera looking down: clear of the cell.
    initial_positions: Dict[str, float] = field(default_factory=lambda: {
        "shoulder_pan_joint": 0.0, "shoulder_lift_joint": -1.5708, "elbow_joint": 1.5708,
        "wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708, "wrist_3_joint": 0.0})
    # rad/s^2. The URDF has none; these keep the rated torques of the UR10 with its 1.2 kg housing.
    acceleration_limits: Dict[str, float] = spec(default_factory=lambda: {
        "shoulder_pan_joint": 5.0, "shoulder_lift_joint": 5.0, "elbow_joint": 7.0,
        "wrist_1_joint": 10.0, "wrist_2_joint": 10.0, "wrist_3_joint": 10.0}, positive=True)


@dataclass(frozen=True)
class ControlConfig:
    """PyBullet POSITION_CONTROL gains (the motor's ERP-like position gain and velocity gain)."""

    position_gain: float = spec(0.3, positive=True)
    velocity_gain: float = spec(1.0, non_negative=True)


@dataclass(frozen=True)
class TolerancesConfig:
    """Defaults used where a goal's JointTolerance is 0 (control_msgs semantics), in rad, rad/s, s."""

    start_position: float = spec(0.01, non_negative=True)    # first point at time 0 vs the measured position
    path_position: float = spec(0.1, non_negative=True)      # desired vs measured while the trajectory runs
    path_velocity: float = spec(0.0, non_negative=True)      # 0: not checked
    goal_position: float = spec(0.005, non_negative=True)    # final point vs the measured position
    goal_velocity: float = spec(0.01, non_negative=True)
    goal_time: float = spec(1.0, non_negative=True)          # goal_time_tolerance when the goal gives 0
    stopped_velocity: float = spec(0.001, positive=True)     # every joint below this: the arm is at rest


@dataclass(frozen=True)
class StopConfig:
    """How the arm is brought to rest."""

    # Fractions (0, 1] of the acceleration limits: cancel / path abort; stop service, e-stop,
    # protective stop.
    cancel_deceleration_scale: float = spec(0.5, positive=True, maximum=1.0)
    hard_deceleration_scale: float = spec(1.0, positive=True, maximum=1.0)
    settle_timeout: float = spec(1.0, positive=True)  # s of sim time after the ramp to reach rest


@dataclass(frozen=True)
class WatchdogConfig:
    """The orphan watchdog (wall-clock, off the physics loop): a trajectory goal whose owner (the
    node that sent it) is gone is stopped with the cancel ramp and ABORTED with the reason."""

    enabled: bool = True
    rate: float = spec(10.0, positive=True, maximum=100.0)          # probes per wall second
    probe_timeout: float = spec(0.5, positive=True, maximum=10.0)   # one XML-RPC probe [wall s]
    unresponsive_timeout: float = spec(3.0, positive=True)          # an owner that does not answer [wall s]


@dataclass(frozen=True)
class SafetyConfig:
    """Protective-stop contact detection."""

    check_self_collision: bool = True
    # Contacts closer than this (m; negative = penetration) count. 0: touching or penetrating.
    contact_distance: float = 0.0
    # Extra link pairs never checked against each other, e.g. [[upper_arm_link, wrist_1_link]].
    allowed_contacts: Tuple[Tuple[str, str], ...] = ()
    # After a reset, a pair still touching may go this much deeper (m) while backing out.
    reset_depth_margin: float = spec(0.002, non_negative=True)


@dataclass(frozen=True)
class RangeFinderConfig:
    """Ray-cast range finder along the x axis of `frame` (sensor_msgs/Range conventions)."""

    frame: str = "range_finder_frame"
    rate: float = spec(20.0, positive=True)
    min_range: float = spec(0.02, non_negative=True)
    max_range: float = 2.0
    field_of_view: float = 0.01


@dataclass(frozen=True)
class CameraConfig:
    """Pinhole camera rendered from `frame` (REP-103 optical: z forward, x right, y down)."""

    frame: str = "camera_optical_frame"
    width: int = spec(640, positive=True)
    height: int = spec(480, positive=True)
    vertical_fov_deg: float = 60.0
    near: float = spec(0.01, positive=True)
    far: float = 5.0


@dataclass(frozen=True)
class RobotControllerConfig:
    """The UR controller the sim imitates: program, speed slider, unlock delay, velocity control."""

    start_program_running: bool = True   # False: the External Control program must be played first
    speed_slider: float = spec(1.0, minimum=0.01, maximum=1.0)
    unlock_delay: float = spec(0.0, non_negative=True)  # the real controller refuses an unlock for 5 s
    velocity_command_timeout: float = spec(0.1, non_negative=True)  # stale (sim s; running: and wall s) brakes
    # > 0: the sim waits up to this many wall s for a servo loop lagging in sim time (sim/lockstep.py); 0: never
    velocity_lockstep_wait: float = spec(0.0, non_negative=True)
    speed_scaling_rate: float = spec(125.0, positive=True)  # speed_scaling_factor messages per sim second
    io_rate: float = spec(10.0, positive=True)              # io_states messages per sim second (and on change)


@dataclass(frozen=True)
class TopicsConfig:
    """Names of the driver's ROS interfaces (resolved in the node's namespace). The defaults are
    ur_robot_driver's names; sim-only interfaces live under ``sim/``."""

    joint_states: str = "joint_states"
    trajectory_controller: str = "scaled_pos_joint_traj_controller"
    trajectory_action: str = "scaled_pos_joint_traj_controller/follow_joint_trajectory"
    velocity_controller: str = "joint_group_vel_controller"
    velocity_command: str = "joint_group_vel_controller/command"
    controller_manager: str = "controller_manager"
    speed_scaling: str = "speed_scaling_factor"
    hardware_interface: str = "ur_hardware_interface"   # robot_mode, safety_mode, robot_program_running,
    dashboard: str = "ur_hardware_interface/dashboard"  # set_speed_slider, set_io, io_states live here
    range: str = "sim/range_finder"
    image: str = "sim/camera/image_raw"
    camera_info: str = "sim/camera/camera_info"
    capture_service: str = "sim/camera/capture"
    # The cell's fixed cameras (arm_commander.sim.fixed_cameras); "{camera}" is the camera's name.
    fixed_camera_image: str = "{camera}/image_raw"
    fixed_camera_info: str = "{camera}/camera_info"
    estop: str = "sim/estop"
    protective_stop_service: str = "sim/trigger_protective_stop"
    digital_input_service: str = "sim/set_digital_input"
    # The earlier private interfaces, sim-only and deprecated: the commander uses none of them
    # ("" disables each).
    legacy_trajectory_action: str = "sim/follow_joint_trajectory"
    command: str = "sim/command"
    command_status: str = "sim/command_status"
    robot_status: str = "sim/robot_status"
    stop_service: str = "sim/stop"
    reset_service: str = "sim/reset"


@dataclass(frozen=True)
class SimDriverConfig:
    """Every parameter of the simulated driver. Rates are in Hz of simulated time."""

    robot_description_param: str = "robot_description"
    cell_config: str = ""            # cell description YAML or module:function factory; empty: robot only
    cell_arg: str = ""               # argument of the cell factory (e.g. the application's cell file)
    sim_plugins: Tuple[str, ...] = ()  # module:attr sim plug-ins besides the cell's own
    ros_plugins: Tuple[str, ...] = ()  # module:attr (driver, plug-ins) -> ROS interfaces of plug-ins (driver node)
    plugin_params: Dict[str, Any] = field(default_factory=dict)  # by plug-in; read by the plug-ins only
    urdf_dir: str = ""               # relative mesh paths of the robot description are relative to it
    fixed_camera_rate: float = spec(0.0, non_negative=True, maximum=100.0)  # 0: each fixed camera's rate
    texture_dir: str = ""            # generated textured meshes; empty: <tmp>/arm_commander_cell_meshes
    use_true_cell_pose: bool = True  # the simulator is the one place that knows the true frame poses
    gui: bool = False
    real_time_factor: float = 1.0    # 1 wall clock; >1 faster; <= 0 as fast as possible
    publish_clock: bool = True       # publish /clock when /use_sim_time is true (one clock source!)
    physics_rate: float = spec(500.0, positive=True)
    joint_state_rate: float = spec(125.0, positive=True)
    clock_rate: float = spec(500.0, positive=True)
    clock_max_wall_rate: float = spec(1000.0, non_negative=True)  # /clock per wall s when fast; 0: no bound
    feedback_rate: float = spec(25.0, positive=True)
    status_rate: float = spec(2.0, positive=True)
    gravity: Tuple[float, float, float] = (0.0, 0.0, -9.81)
    joints: JointsConfig = field(default_factory=JointsConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    tolerances: TolerancesConfig = field(default_factory=TolerancesConfig)
    stop: StopConfig = field(default_factory=StopConfig)
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    range_finder: RangeFinderConfig = field(default_factory=RangeFinderConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    robot_controller: RobotControllerConfig = field(default_factory=RobotControllerConfig)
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

        Raises ConfigError naming `source` and the key path for an unknown key, a value of the
        wrong type, a value out of range, or joint dicts that do not cover `joints.names`.
        """
        return from_mapping(cls, params, source=source)

    def replace(self, **changes) -> "SimDriverConfig":
        """A copy with top-level fields replaced (its cross-field rules checked like from_mapping)."""
        config = dataclasses.replace(self, **changes)
        try:
            config.check()
        except ValueError as exc:
            raise ConfigError(f"replace(): {exc}") from None
        return config

    def check(self) -> None:
        """The rules across fields (the loader has checked each field's type and bounds);
        raises ValueError naming the key path."""
        self._check_rates()
        self._check_joints()
        self._check_sensors()

    def _check_rates(self) -> None:
        for name in ("joint_state_rate", "clock_rate", "feedback_rate"):
            rate = getattr(self, name)
            ratio = self.physics_rate / rate
            if rate > self.physics_rate or abs(ratio - round(ratio)) > 1e-6:
                raise ValueError(f"{name}: {rate} Hz must divide physics_rate "
                                 f"({self.physics_rate} Hz) into a whole number of steps")

    def _check_joints(self) -> None:
        names = self.joints.names
        if len(set(names)) != len(names):
            raise ValueError(f"joints.names: duplicate joint names in {list(names)}")
        for key in ("initial_positions", "acceleration_limits"):
            table = getattr(self.joints, key)
            missing = [n for n in names if n not in table]
            extra = [n for n in table if n not in names]
            if missing or extra:
                raise ValueError(f"joints.{key}: must give exactly the joints {list(names)}"
                                 + (f"; missing {missing}" if missing else "")
                                 + (f"; unknown {extra}" if extra else ""))

    def _check_sensors(self) -> None:
        r, cam = self.range_finder, self.camera
        if not r.max_range > r.min_range:
            raise ValueError(f"range_finder.max_range: must exceed min_range ({r.min_range}), got {r.max_range!r}")
        if not 0 < cam.vertical_fov_deg < 180:
            raise ValueError(f"camera.vertical_fov_deg: must be in (0, 180), got {cam.vertical_fov_deg!r}")
        if not cam.far > cam.near:
            raise ValueError(f"camera.far: must exceed camera.near ({cam.near}), got {cam.far!r}")
        for key in ("sim_plugins", "ros_plugins"):
            for i, plugin in enumerate(getattr(self, key)):
                if ":" not in plugin:
                    raise ValueError(f"{key}[{i}]: expected a 'module:attr' plug-in spec, got {plugin!r}")
