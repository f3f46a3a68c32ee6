"""What the simulated driver emits: the `DriverListener` interface and the values it receives
(goal feedback, the safety status, camera frames).

The listener is called from the simulation thread; the ROS node (`sim/ros/driver_node.py`)
turns each call into a message, tests record them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Hashable, Tuple

import numpy as np

from arm_commander.sim.camera import PinholeModel
from arm_commander.sim.interpolation import State
from arm_commander.sim.motion import Outcome
from arm_commander.sim.safety import SafetyMode
from arm_commander.sim.trajectory import ErrorCode
from arm_commander.sim.world import JointMeasurement

__all__ = ["Feedback", "DriverStatus", "CapturedImage", "DriverListener"]


@dataclass(frozen=True)
class Feedback:
    """Desired, measured and error state of the joints during a goal (sim time `time`)."""

    time: float
    time_from_start: float
    joint_names: Tuple[str, ...]
    desired: State
    actual_position: np.ndarray
    actual_velocity: np.ndarray


@dataclass(frozen=True)
class DriverStatus:
    """What the status topic reports."""

    mode: SafetyMode
    message: str
    moving: bool


@dataclass(frozen=True)
class CapturedImage:
    """One rendered frame: RGB (height, width, 3) uint8 at sim time `time`."""

    time: float
    rgb: np.ndarray
    model: PinholeModel
    frame: str


class DriverListener:
    """Receives the driver's output, from the simulation thread. Override what you need;
    handlers must return quickly (they run inside the physics loop)."""

    def on_goal_accepted(self, goal_id: Hashable) -> None: ...
    def on_goal_rejected(self, goal_id: Hashable, code: ErrorCode, message: str) -> None: ...
    def on_goal_finished(self, outcome: Outcome) -> None: ...
    def on_goal_feedback(self, goal_id: Hashable, feedback: Feedback) -> None: ...
    def on_joint_state(self, time: float, names: Tuple[str, ...], measurement: JointMeasurement) -> None: ...
    def on_clock(self, time: float) -> None: ...
    def on_range(self, time: float, distance: float) -> None: ...
    def on_status(self, time: float, status: DriverStatus) -> None: ...
    def on_command_status(self, time: float, accepted: bool, message: str) -> None: ...
    def on_log(self, level: str, message: str) -> None: ...
    # The UR controller's state (ur_controller.RobotState, io.IOSnapshot): modes on change,
    # speed scaling every 1/speed_scaling_rate s, I/O every 1/io_rate s and on change.
    def on_robot_state(self, time: float, state: Any) -> None: ...
    def on_speed_scaling(self, time: float, factor: float) -> None: ...
    def on_io_states(self, time: float, io: Any) -> None: ...
