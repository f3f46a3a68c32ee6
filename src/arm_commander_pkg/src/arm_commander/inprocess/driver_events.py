"""The SimDriver listener of the in-process core (runs in the simulation thread: every handler
records or signals and returns at once)."""
from __future__ import annotations

import logging
from typing import Any, Callable, Hashable, Optional, Tuple

from arm_commander.api.core import JointStateBuffer, JointStateSample
from arm_commander.inprocess.sim_executor import SimTrajectoryExecutor
from arm_commander.moves.robot_state import RobotStateMonitor
from arm_commander.sim.driver import DriverListener

__all__ = ["DriverEvents"]

_log = logging.getLogger("arm_commander.inprocess.core")


class DriverEvents(DriverListener):
    """Joint states into the core's buffer, goal events to the executor, the range reading and
    the driver status to the core (``on_range(time, distance)``, ``on_status(status)``)."""

    def __init__(self, buffer: JointStateBuffer, on_range: Callable[[Tuple[float, float]], None],
                 on_status: Callable[[Any], None]) -> None:
        self.buffer = buffer
        self.executor: Optional[SimTrajectoryExecutor] = None   # set once the driver exists
        self._on_range = on_range
        self._on_status = on_status
        #: robot and safety mode, program state, speed scaling (as the UR driver's topics report them)
        self.robot_state = RobotStateMonitor()

    def on_goal_accepted(self, goal_id: Hashable) -> None:
        if self.executor is not None:
            self.executor.accepted(goal_id)

    def on_goal_rejected(self, goal_id: Hashable, code: Any, message: str) -> None:
        if self.executor is not None:
            self.executor.rejected(goal_id, code, message)

    def on_goal_finished(self, outcome: Any) -> None:
        if self.executor is not None:
            self.executor.finished(outcome)

    def on_goal_feedback(self, goal_id: Hashable, feedback: Any) -> None:
        if self.executor is not None:
            self.executor.feedback(goal_id, feedback)

    def on_joint_state(self, time: float, names: Tuple[str, ...], measurement: Any) -> None:
        self.buffer.push(JointStateSample(float(time), tuple(names),
                                          tuple(float(v) for v in measurement.position),
                                          tuple(float(v) for v in measurement.velocity)))

    def on_clock(self, time: float) -> None:
        pass

    def on_range(self, time: float, distance: float) -> None:
        self._on_range((time, distance))

    def on_status(self, time: float, status: Any) -> None:
        self._on_status(status)

    def on_command_status(self, time: float, accepted: bool, message: str) -> None:
        if not accepted:
            _log.warning("stream command rejected: %s", message)

    def on_robot_state(self, time: float, state: Any) -> None:
        m = state.modes
        self.robot_state.update(robot_mode=int(m.robot_mode), safety_mode=int(m.safety_mode),
                                program_running=bool(m.program_running), speed_scaling=float(state.speed_scaling))

    def on_speed_scaling(self, time: float, factor: float) -> None:
        self.robot_state.update(speed_scaling=float(factor))

    def on_log(self, level: str, message: str) -> None:
        # The driver logs every streamed command at info level: keep those to debug.
        getattr(_log, {"warn": "warning", "info": "debug"}.get(level, level), _log.debug)("sim driver: %s", message)
