"""The names of the robot driver's interfaces the commander uses (ROS-free): the ``driver``
section of a robot config (:class:`~.robot_config.RobotConfig`), defaults = the Universal Robots
ROS driver's (``ur_robot_driver``, ROS 1), relative to the arm's namespace.

Another arm's driver is a config change, e.g. a Franka (``franka_ros``)::

    driver:
      trajectory_action: position_joint_trajectory_controller/follow_joint_trajectory
      trajectory_controller: position_joint_trajectory_controller
      velocity_controller: ""            # no servoing through a velocity controller
      speed_scaling: ""                  # no speed slider
      robot_mode: ""
      safety_mode: ""
      program_running: ""
      unlock_protective_stop: ""
      play: ""
      set_io: ""                         # no ur_msgs I/O: end-effector commands are refused
      io_states: ""

An empty name means the driver has no such interface: the commander then does without it (no
speed scaling = 1.0, no robot/safety mode = assumed normal, no program state = assumed running,
no velocity controller = servoing is refused, no unlock/play = reset does nothing).

A commander node may override each name by its private parameter ``~driver/<key>``
(:func:`with_overrides`).
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict, Mapping, Optional

from arm_commander.validation.checks import check_name
from arm_commander.validation.config_loader import from_mapping

__all__ = ["DriverInterfaces", "with_overrides", "UR_DRIVER", "FRANKA_DRIVER"]


@dataclasses.dataclass(frozen=True)
class DriverInterfaces:
    """The driver's interface names (see the module docstring); "" = not provided.

    joint_states: sensor_msgs/JointState topic.
    trajectory_action: control_msgs/FollowJointTrajectory action.
    trajectory_controller: the controller serving it (switched back to after servoing).
    velocity_controller: the joint velocity controller (servoing) and velocity_command its
        std_msgs/Float64MultiArray command topic.
    switch_controller: controller_manager_msgs/SwitchController service.
    speed_scaling: std_msgs/Float64 effective speed scaling (slider x safety scaling).
    robot_mode, safety_mode: ur_dashboard_msgs/RobotMode, SafetyMode topics.
    program_running: std_msgs/Bool topic (the External Control program runs).
    unlock_protective_stop, play: std_srvs/Trigger dashboard services.
    set_io: ur_msgs/SetIO service and io_states its ur_msgs/IOStates topic (the end-effector
        commands of the robot config switch and read the end-effector through them).
    """

    joint_states: str = "joint_states"
    trajectory_action: str = "scaled_pos_joint_traj_controller/follow_joint_trajectory"
    trajectory_controller: str = "scaled_pos_joint_traj_controller"
    velocity_controller: str = "joint_group_vel_controller"
    velocity_command: str = "joint_group_vel_controller/command"
    switch_controller: str = "controller_manager/switch_controller"
    speed_scaling: str = "speed_scaling_factor"
    robot_mode: str = "ur_hardware_interface/robot_mode"
    safety_mode: str = "ur_hardware_interface/safety_mode"
    program_running: str = "ur_hardware_interface/robot_program_running"
    unlock_protective_stop: str = "ur_hardware_interface/dashboard/unlock_protective_stop"
    play: str = "ur_hardware_interface/dashboard/play"
    set_io: str = "ur_hardware_interface/set_io"
    io_states: str = "ur_hardware_interface/io_states"

    def check(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value:
                check_name(value, f.name)
                if any(c.isspace() for c in value):
                    raise ValueError(f"{f.name}: a ROS name has no white space: {value!r}")
        for required in ("joint_states", "trajectory_action"):
            if not getattr(self, required):
                raise ValueError(f"{required} must be given (the commander cannot move without it)")
        if self.velocity_controller and not (self.velocity_command and self.switch_controller
                                             and self.trajectory_controller):
            raise ValueError(f"velocity_controller {self.velocity_controller!r} needs velocity_command, "
                             "switch_controller and trajectory_controller")
        if bool(self.set_io) != bool(self.io_states):
            raise ValueError(f"set_io {self.set_io!r} and io_states {self.io_states!r} go together "
                             "(an end-effector state is switched by one and read back from the other)")

    @property
    def can_servo(self) -> bool:
        return bool(self.velocity_controller)

    def as_dict(self) -> Dict[str, str]:
        return dataclasses.asdict(self)

    @classmethod
    def from_mapping(cls, data: Any, source: str = "<dict>", path: str = "driver") -> "DriverInterfaces":
        """Validated names (unknown keys and bad names raise ConfigError naming source and key)."""
        return from_mapping(cls, data or {}, source=source, path=path)


def with_overrides(base: DriverInterfaces, overrides: Optional[Mapping[str, Any]],
                   source: str = "driver overrides") -> DriverInterfaces:
    """``base`` with the keys of ``overrides`` replaced (e.g. a node's ``~driver`` parameter);
    ConfigError naming ``source`` and an unknown key or bad name."""
    merged = {**base.as_dict(), **dict(overrides or {})}
    return DriverInterfaces.from_mapping(merged, source, path="driver")


#: The Universal Robots ROS driver (the defaults).
UR_DRIVER = DriverInterfaces()
#: franka_ros's position trajectory controller (no dashboard, no speed slider, no servoing).
FRANKA_DRIVER = DriverInterfaces(
    trajectory_action="position_joint_trajectory_controller/follow_joint_trajectory",
    trajectory_controller="position_joint_trajectory_controller", velocity_controller="",
    velocity_command="", switch_controller="", speed_scaling="", robot_mode="", safety_mode="",
    program_running="", unlock_protective_stop="", play="", set_io="", io_states="")
