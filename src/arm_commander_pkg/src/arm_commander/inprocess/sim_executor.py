"""The in-process TrajectoryExecutor: trajectory goals of the PyBullet SimDriver running in a
thread of this process (see :mod:`arm_commander.moves.execution` for the protocol).

Goals have ids unique per executor, so a driver event can only reach the execution it belongs
to. The driver's listener (:class:`~.driver_events.DriverEvents`, in the simulation thread)
calls :meth:`SimTrajectoryExecutor.accepted` / ``rejected`` / ``finished`` / ``feedback``;
those only record and signal. A cancel (the move's CancelToken) calls the driver's
``cancel_goal``, which brakes to rest with the driver's stop ramp and then reports the goal
PREEMPTED.
"""
from __future__ import annotations

import dataclasses
import itertools
import threading
from dataclasses import dataclass
from typing import Any, Callable, Dict, Hashable, Optional

from arm_commander.moves.backends import CancelToken
from arm_commander.moves.execution import ExecutionResult, ExecutionStatus, ProgressFn
from arm_commander.moves.robot_state import RobotStateMonitor
from arm_commander.planning.time_parameterization import Trajectory

__all__ = ["SimTrajectoryExecutor", "ExecutionBudget"]

_ids = itertools.count(1)


@dataclass(frozen=True)
class ExecutionBudget:
    """Wall-clock bound of one execution: ``base + factor * slow * (duration + margin)`` [s],
    where ``slow`` = 1 / real-time factor below 1 (else 1), and the wait for the driver's
    confirmation after a cancel [s]."""

    real_time_factor: float = 1.0
    margin: float = 2.0          # + the driver's goal-time tolerance and stop settle time
    base: float = 30.0
    factor: float = 3.0
    cancel_timeout: float = 30.0

    @property
    def slow(self) -> float:
        rtf = self.real_time_factor
        return 1.0 / rtf if 0 < rtf < 1 else 1.0

    def seconds(self, duration: float) -> float:
        return self.base + self.factor * self.slow * (duration + self.margin)


class _Goal:
    """The driver-side state of one submitted goal (written by the simulation thread)."""

    def __init__(self, duration: float, on_progress: Optional[ProgressFn],
                 on_started: Optional[Callable[[], None]] = None) -> None:
        self.duration = duration
        self.on_progress = on_progress
        self.on_started = on_started
        self.finished = threading.Event()
        self.rejection: Optional[str] = None
        self.outcome: Any = None
        self.started_time: Optional[float] = None
        self.finished_time = 0.0


class SimTrajectoryExecutor:
    """TrajectoryExecutor over a SimDriver (``driver``: ``submit_goal``, ``cancel_goal``).

    Args:
        driver: the SimDriver (its thread-safe request API).
        clock: robot time now (the latest joint state's time), for execution times and stamps.
        budget: the wall-clock bound of a goal (see :class:`ExecutionBudget`).
        name: for messages.
        robot_state: the driver's modes and speed scaling: no goal is sent while the robot is
            stopped (ROBOT_STOPPED naming why), an abort is explained by the stop that caused it,
            the wall-clock budget is stretched by 1 / speed scaling.
    """

    def __init__(self, driver: Any, clock: Callable[[], float], budget: ExecutionBudget,
                 name: str = "sim driver", robot_state: Optional[RobotStateMonitor] = None,
                 stop_report_timeout: float = 1.0) -> None:
        self._driver = driver
        self.robot_state = robot_state if robot_state is not None else RobotStateMonitor()
        self._scaling = self.robot_state.scaling
        self.stop_report_timeout = stop_report_timeout
        self._clock = clock
        self.budget = budget
        self._name = name
        self._goals: Dict[Hashable, _Goal] = {}
        self._failure: Optional[str] = None
        self._prefix = f"goal{next(_ids)}-"
        self._count = itertools.count(1)

    @property
    def name(self) -> str:
        return self._name

    def available(self) -> bool:
        return self._failure is None

    # ------------------------------------------------------------------ protocol
    def execute(self, trajectory: Trajectory, cancel: CancelToken, *, goal_joint_tolerance: float = 0.0,
                on_progress: Optional[ProgressFn] = None,
                on_started: Optional[Callable[[], None]] = None) -> ExecutionResult:
        if self._failure is not None:
            return ExecutionResult(ExecutionStatus.UNAVAILABLE, self._failure)
        stopped = self.robot_state.blocking_reason()
        if stopped:
            return ExecutionResult(ExecutionStatus.ROBOT_STOPPED, f"{stopped}; the trajectory was not sent")
        goal_id = f"{self._prefix}{next(self._count)}"
        goal = self._goal(trajectory, goal_joint_tolerance)
        state = self._goals[goal_id] = _Goal(float(trajectory.duration), on_progress, on_started)
        start = self._clock()
        try:
            self._driver.submit_goal(goal_id, goal)
            # After the submit, so the driver (a FIFO of requests) sees the cancel after the goal.
            remove = cancel.on_set(lambda: self._driver.cancel_goal(goal_id))
            try:
                seconds = self.budget.seconds(state.duration / max(self._scaling(), 0.01))
                if not state.finished.wait(seconds):
                    self._driver.cancel_goal(goal_id)
                    state.finished.wait(self.budget.cancel_timeout)
                    return ExecutionResult(ExecutionStatus.TIMEOUT,
                                           f"no result from the driver within {seconds:.0f} s; goal cancelled",
                                           0, self._clock() - start, self._clock())
            finally:
                remove()
            return self._explained(self._result(state, cancel, start))
        finally:
            self._goals.pop(goal_id, None)

    def _explained(self, result: ExecutionResult) -> ExecutionResult:
        """An ABORTED or REJECTED result led by the robot stop that explains it, if the robot
        state reports one within stop_report_timeout (as the ROS executor does)."""
        if result.status not in (ExecutionStatus.ABORTED, ExecutionStatus.REJECTED):
            return result
        if not self.robot_state.wait_for(lambda s: bool(s.blocking_reason()), self.stop_report_timeout):
            return result
        reason = self.robot_state.blocking_reason()
        return dataclasses.replace(result, message=f"{reason} (the driver: {result.message})")

    @staticmethod
    def _goal(trajectory: Trajectory, tolerance: float):
        from arm_commander.sim.trajectory import JointTolerance, TrajectoryCommand, TrajectoryGoal, TrajectoryPoint

        names = tuple(trajectory.joint_names)
        points = tuple(TrajectoryPoint(float(t), tuple(map(float, p)), tuple(map(float, v)), tuple(map(float, a)))
                       for t, p, v, a in zip(trajectory.times, trajectory.positions, trajectory.velocities,
                                             trajectory.accelerations, strict=True))
        goal_tolerance = tuple(JointTolerance(n, position=tolerance) for n in names) if tolerance > 0 else ()
        return TrajectoryGoal(TrajectoryCommand(names, points, None), goal_tolerance=goal_tolerance)

    @staticmethod
    def _result(state: _Goal, cancel: CancelToken, start: float) -> ExecutionResult:
        if state.rejection is not None:
            return ExecutionResult(ExecutionStatus.REJECTED, state.rejection)
        outcome = state.outcome
        status = getattr(outcome.status, "name", str(outcome.status))
        code = int(getattr(outcome.error_code, "value", 0) or 0)
        elapsed = state.finished_time - (state.started_time if state.started_time is not None else start)
        text = outcome.message

        def res(st: ExecutionStatus, message: str) -> ExecutionResult:
            return ExecutionResult(st, message, code, max(0.0, elapsed), state.finished_time)
        if status == "SUCCEEDED":
            return res(ExecutionStatus.SUCCEEDED, text or "trajectory executed")
        if status == "PREEMPTED":
            if cancel.is_set():
                return res(ExecutionStatus.CANCELLED, f"stopped by the driver: {text}")
            return res(ExecutionStatus.ABORTED, f"preempted by the driver: {text}")
        return res(ExecutionStatus.ABORTED, text or "aborted by the driver")

    # ------------------------------------------------------------------ driver events (sim thread)
    def accepted(self, goal_id: Hashable) -> None:
        state = self._goals.get(goal_id)
        if state is not None:
            state.started_time = self._clock()
            if state.on_started is not None:
                state.on_started()

    def rejected(self, goal_id: Hashable, code: Any, message: str) -> None:
        state = self._goals.get(goal_id)
        if state is not None:
            state.rejection = f"{getattr(code, 'name', code)}: {message}"
            state.finished.set()

    def finished(self, outcome: Any) -> None:
        state = self._goals.get(outcome.goal_id)
        if state is not None:
            state.outcome = outcome
            state.finished_time = self._clock()
            state.finished.set()

    def feedback(self, goal_id: Hashable, feedback: Any) -> None:
        state = self._goals.get(goal_id)
        if state is not None and state.on_progress is not None and state.duration > 0:
            state.on_progress(max(0.0, min(1.0, float(feedback.time_from_start) / state.duration)), self._scaling())

    def fail_all(self, reason: str) -> None:
        """The simulation is gone: every waiting execution ends REJECTED with ``reason``, later
        ones UNAVAILABLE."""
        self._failure = reason
        for state in list(self._goals.values()):
            state.rejection = reason
            state.finished.set()
