"""A planned, timed move: what the planning half of the move pipeline hands to the execution half
(ROS-free)."""
from __future__ import annotations

import dataclasses
from typing import Optional

from arm_commander.moves.resolve import PlanningProblem
from arm_commander.planning.time_parameterization import Trajectory

__all__ = ["MovePlan"]


@dataclasses.dataclass(frozen=True)
class MovePlan:
    """A planned, timed move.

    trajectory: the timed trajectory, every sample checked. problem: the resolved problem (target
    pose, link, constraints). method: "direct" / "planner" (OMPL) / "cartesian". message: notes
    for the outcome (a partial cartesian fraction, a timing fallback). planning_time: wall time of
    resolve + plan + timing. execution: what is sent to the robot, ``trajectory`` with only the
    points its quintic interpolation needs (:mod:`arm_commander.planning.trajectory_decimation`);
    None: ``trajectory`` itself (:attr:`to_execute`).
    """

    trajectory: Trajectory
    problem: PlanningProblem
    method: str
    planning_time: float
    message: str = ""
    fraction: float = 1.0
    execution: Optional[Trajectory] = None

    @property
    def to_execute(self) -> Trajectory:
        """The trajectory to send to the robot."""
        return self.trajectory if self.execution is None else self.execution
