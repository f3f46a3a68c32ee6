"""ROS-free trajectory types of the driver: what a FollowJointTrajectory goal or a streamed
trajectory_msgs/JointTrajectory carries, with times in seconds of simulated time."""
from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple


class ErrorCode(enum.IntEnum):
    """Result codes of control_msgs/FollowJointTrajectory (same values as our action)."""

    SUCCESSFUL = 0
    INVALID_GOAL = -1
    INVALID_JOINTS = -2
    OLD_HEADER_TIMESTAMP = -3
    PATH_TOLERANCE_VIOLATED = -4
    GOAL_TOLERANCE_VIOLATED = -5


class TrajectoryRejected(ValueError):
    """A command was refused before any motion; `code` is the result's error code.

    The message names the offending joint, point, value and limit.
    """

    def __init__(self, code: ErrorCode, message: str):
        self.code = ErrorCode(code)
        self.message = message
        super().__init__(message)


class InvalidGoal(TrajectoryRejected):
    """TrajectoryRejected(INVALID_GOAL) made from a message alone, so that the validation
    kernel's checks (``finite_float(..., error=InvalidGoal)``) raise it directly."""

    def __init__(self, message: str):
        super().__init__(ErrorCode.INVALID_GOAL, message)


@dataclass(frozen=True)
class TrajectoryPoint:
    """One waypoint; velocities / accelerations are empty when not given."""

    time_from_start: float
    positions: Tuple[float, ...]
    velocities: Tuple[float, ...] = ()
    accelerations: Tuple[float, ...] = ()


@dataclass(frozen=True)
class TrajectoryCommand:
    """A joint trajectory. `start_time` is the sim time at which time_from_start counts from;
    None means "when the driver receives it" (a zero header stamp)."""

    joint_names: Tuple[str, ...]
    points: Tuple[TrajectoryPoint, ...]
    start_time: Optional[float] = None

    @staticmethod
    def of(joint_names: Sequence[str], points: Sequence[TrajectoryPoint],
           start_time: Optional[float] = None) -> "TrajectoryCommand":
        """Build from any sequences (converted to tuples)."""
        return TrajectoryCommand(tuple(joint_names), tuple(points), start_time)


@dataclass(frozen=True)
class JointTolerance:
    """control_msgs/JointTolerance: > 0 the tolerance, 0 the driver's default, < 0 unchecked."""

    name: str
    position: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0


@dataclass(frozen=True)
class TrajectoryGoal:
    """The goal of the trajectory action. goal_time_tolerance 0 means the driver's default."""

    trajectory: TrajectoryCommand
    path_tolerance: Tuple[JointTolerance, ...] = ()
    goal_tolerance: Tuple[JointTolerance, ...] = ()
    goal_time_tolerance: float = 0.0
