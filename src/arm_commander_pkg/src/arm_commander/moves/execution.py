"""Execution of timed joint trajectories, the half of the move pipeline after planning (ROS-free).

:class:`TrajectoryExecutor` is what a core's move pipeline needs from the robot: start a timed
joint trajectory, report progress, stop it (braking to rest) when the move's CancelToken is set,
wait for the driver's result with a bound, and say how it ended as one
:class:`ExecutionStatus`. Two implementations:

* :class:`arm_commander.inprocess.sim_executor.SimTrajectoryExecutor`: the PyBullet SimDriver
  of the in-process core (goals by id, events from the simulation thread);
* :class:`arm_commander.ros.trajectory_client.FollowJointTrajectoryExecutor`: the driver's
  FollowJointTrajectory action, used by the commander node.

:class:`StateSync` holds the two joint-state rules every move follows on both cores: a plan
starts from a joint state no older than the request and the end of the previous move, and a
move ends only once a joint state measured after the driver's result shows the arm at rest.
"""
from __future__ import annotations

import enum
import time
from dataclasses import dataclass
from typing import Callable, Optional, Protocol

from arm_commander.api.core import JointStateBuffer, JointStateSample
from arm_commander.moves.backends import CancelToken
from arm_commander.planning.time_parameterization import Trajectory

__all__ = ["ExecutionStatus", "ExecutionResult", "TrajectoryExecutor", "ProgressFn", "StaleStateError",
           "StateWaitCancelled", "StateSync", "wait_until_at_rest"]

#: ``on_progress(fraction, speed_scaling)``: the fraction of the trajectory's duration elapsed
#: (0..1, in trajectory time: at speed scaling 0.5 it grows half as fast) and the driver's speed
#: scaling now (1.0 when it reports none).
ProgressFn = Callable[[float, float], None]


class ExecutionStatus(enum.Enum):
    """How the execution of one trajectory ended (see :mod:`.outcomes` for the result codes)."""

    SUCCEEDED = "succeeded"
    CANCELLED = "cancelled"          # we cancelled it and the driver confirmed the stop
    REJECTED = "rejected"            # the driver refused the trajectory (nothing moved)
    ABORTED = "aborted"              # the driver aborted it (tolerances, protective stop, preemption)
    TIMEOUT = "timeout"              # no result within the bound (the goal was cancelled)
    UNAVAILABLE = "unavailable"      # no driver to send it to
    ROBOT_STOPPED = "robot stopped"  # not sent: the robot is in a protective / emergency stop, not running
    DRIVER_LOST = "driver lost"      # the driver died or hung mid-motion (no joint states / action server)


@dataclass(frozen=True)
class ExecutionResult:
    """The end of one execution.

    message: the driver's text (or ours, for TIMEOUT / UNAVAILABLE).
    driver_error_code: the driver's error code (0 when none).
    execution_time: robot time from the start to the end [s] (0 when it never started).
    result_stamp: robot time of the driver's result (0 = unknown); the at-rest state that ends
        the move must be at least this new.
    """

    status: ExecutionStatus
    message: str
    driver_error_code: int = 0
    execution_time: float = 0.0
    result_stamp: float = 0.0


class TrajectoryExecutor(Protocol):
    """Runs timed joint trajectories on a robot (see the module docstring)."""

    @property
    def name(self) -> str:
        """What the trajectories go to (for messages), e.g. the action name."""
        ...

    def available(self) -> bool:
        """Whether a trajectory sent now could be executed (driver up / connected)."""
        ...

    def execute(self, trajectory: Trajectory, cancel: CancelToken, *, goal_joint_tolerance: float = 0.0,
                on_progress: Optional[ProgressFn] = None,
                on_started: Optional[Callable[[], None]] = None) -> ExecutionResult:
        """Start ``trajectory`` (first point: the current state) and block until it ends.

        Setting ``cancel`` (from any thread, before or during the call) stops the motion with
        the driver's braking ramp; the call then returns CANCELLED once the driver confirmed
        the stop. The wait is bounded (by the trajectory's duration plus a margin, in robot
        time where the executor has it); past the bound the goal is cancelled and TIMEOUT
        returned. ``goal_joint_tolerance`` > 0: the goal position tolerance of every joint
        [rad] (0 = the driver's default). ``on_progress`` must return at once (it may run in
        the driver's thread); so must ``on_started``, called once when the driver has accepted
        the trajectory (never for one it rejects). Never raises for a driver failure: that is
        the status.
        """
        ...


class StaleStateError(RuntimeError):
    """No joint state, or none new enough to plan from (code NOT_READY)."""


class StateWaitCancelled(RuntimeError):
    """The move was cancelled while it waited for a joint state to plan from."""


#: Slice of the wait for a joint state between two looks at the move's cancel (s, wall): a
#: cancel ends the wait within it even when the driver is silent.
CANCEL_POLL = 0.05


def _speed(sample: JointStateSample) -> float:
    return max((abs(v) for v in sample.velocity), default=0.0)


def wait_until_at_rest(buffer: JointStateBuffer, timeout: float, threshold: float = 1e-3,
                       stop: Optional[Callable[[], bool]] = None) -> bool:
    """Block until a joint state newer than the latest one now shows every velocity below
    ``threshold`` [rad/s]; False after ``timeout`` wall seconds (or once ``stop()`` is true)."""
    deadline = time.monotonic() + max(0.0, timeout)
    latest = buffer.latest()
    last = -float("inf") if latest is None else latest.time
    while True:
        s = buffer.wait_for_sample(last, max(0.0, min(deadline - time.monotonic(), 0.5)))
        if s is not None:
            last = s.time
            if _speed(s) < threshold:
                return True
        if time.monotonic() >= deadline or (stop is not None and stop()):
            return False


class StateSync:
    """The joint-state rules of a core's moves, over its JointStateBuffer (thread-safe enough:
    ``last_end_time`` only grows).

    Args:
        buffer: the core's joint states (sample times in robot time).
        source: where they come from, for messages (e.g. the topic).
        sync_timeout: wall seconds to wait for a state new enough to plan from.
        rest_velocity: the arm is at rest when every joint is slower than this [rad/s].
        rest_timeout: wall seconds to wait for the at-rest state after the driver's result.
    """

    def __init__(self, buffer: JointStateBuffer, source: str, *, sync_timeout: float = 5.0,
                 rest_velocity: float = 1e-3, rest_timeout: float = 5.0) -> None:
        self.buffer = buffer
        self.source = source
        self.sync_timeout = float(sync_timeout)
        self.rest_velocity = float(rest_velocity)
        self.rest_timeout = float(rest_timeout)
        #: robot time of the at-rest state that ended the last move (-inf after a clock restart)
        self.last_end_time = -float("inf")
        #: the latest clock restart seen (None before any): its description
        self.last_restart: Optional[str] = None
        buffer.add_restart_listener(self._on_restart)

    def _on_restart(self, jump) -> None:
        # The old clock's times mean nothing on the new one: the previous move's end goes too.
        self.last_end_time = -float("inf")
        self.last_restart = jump.describe(f"the clock of {self.source}")

    @property
    def epoch(self) -> int:
        """The buffer's restart count now (a request remembers it with its robot time)."""
        return self.buffer.epoch

    def latest(self) -> Optional[JointStateSample]:
        return self.buffer.latest()

    def latest_time(self) -> float:
        s = self.buffer.latest()
        return 0.0 if s is None else s.time

    def plan_state(self, request_time: float, request_epoch: Optional[int] = None,
                   cancelled: Optional[Callable[[], bool]] = None) -> JointStateSample:
        """The state to plan from: stamped at or after ``request_time`` (robot time of the
        request's arrival) and after the end of the previous move, waiting at most
        ``sync_timeout`` for it. Under load states arrive late; the latest one received may
        have been measured during the previous move (the driver then refuses the plan's start
        point). After a clock restart (``request_epoch``, the :attr:`epoch` at the request's
        arrival, differs from the buffer's) the first state of the new clock will do.
        StaleStateError naming both times when no such state arrives; StateWaitCancelled when
        ``cancelled()`` turns true meanwhile (looked at every CANCEL_POLL s)."""
        epoch = self.buffer.epoch if request_epoch is None else request_epoch
        need = max(request_time, self.last_end_time)
        deadline = time.monotonic() + self.sync_timeout
        while True:
            remaining = deadline - time.monotonic()
            step = remaining if cancelled is None else min(CANCEL_POLL, remaining)
            s = self.buffer.wait_for_sample(need - 1e-9, max(0.0, step), epoch=epoch)
            if s is not None:
                return s
            if cancelled is not None and cancelled():
                raise StateWaitCancelled("cancelled while waiting for a joint state to plan from")
            if time.monotonic() >= deadline:
                break
        latest = self.buffer.latest()
        if latest is None:
            raise StaleStateError(f"no joint state received on {self.source} within "
                                  f"{self.sync_timeout:g} s: is the driver running?")
        raise StaleStateError(f"no joint state on {self.source} stamped at or after t = {need:.3f} s "
                              f"(the request / the end of the previous move) within {self.sync_timeout:g} s; "
                              f"the latest is from t = {latest.time:.3f} s: is the driver running?")

    def wait_for_rest(self, result_stamp: float, stop: Optional[Callable[[], bool]] = None) -> Optional[str]:
        """Wait for a joint state measured no earlier than the driver's result (``result_stamp``,
        robot time; 0 = unknown: newer than the latest one now), in which every joint is slower
        than ``rest_velocity`` (the latest one counts when it qualifies). None when at rest (its
        time becomes the end of the move); otherwise why not."""
        deadline = time.monotonic() + self.rest_timeout
        prev = self.buffer.latest()
        if prev is not None and result_stamp > 0 and prev.time >= result_stamp - 1e-9 \
                and _speed(prev) < self.rest_velocity:
            # measured at or after the result and at rest already: no need to wait for the next one
            self.last_end_time = max(self.last_end_time, prev.time)
            return None
        after = -float("inf") if prev is None else prev.time
        last = None
        epoch = self.buffer.epoch
        while True:
            if self.buffer.epoch != epoch:
                return f"{self.last_restart} during the move, so the arm is not known to be at rest"
            s = self.buffer.wait_for_sample(after, max(0.0, min(0.5, deadline - time.monotonic())))
            if s is not None:
                after, last = s.time, s
                if s.time >= result_stamp - 1e-9 and _speed(s) < self.rest_velocity:
                    self.last_end_time = max(self.last_end_time, s.time)
                    return None
            if time.monotonic() >= deadline or (stop is not None and stop()):
                break
        if last is None:
            return (f"no joint state after the driver's result within {self.rest_timeout:g} s, so the arm "
                    f"is not known to be at rest")
        return (f"the arm did not come to rest within {self.rest_timeout:g} s after the driver's result: "
                f"joint speed {_speed(last):.3g} rad/s at t = {last.time:.3f} s "
                f"(at rest: below {self.rest_velocity:g} rad/s)")
