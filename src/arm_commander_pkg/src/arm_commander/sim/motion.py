"""What the joints are asked to do, and how a commanded motion ends.

`MotionController` owns the *reference*: a trajectory being followed, a stop ramp, or a hold
of the last position. The driver samples it every physics step for the joint motors and calls
`update()` with the measured state, which checks path and goal tolerances and finishes goals.

How a goal ends (the `Outcome` carries the FollowJointTrajectory status and error code):

- SUCCEEDED: after the last point, every joint is within its goal tolerance (position and
  velocity), at the latest goal_time_tolerance after the trajectory's end.
- ABORTED / GOAL_TOLERANCE_VIOLATED: still outside the goal tolerance when that time is up;
  the arm keeps holding the final point.
- ABORTED / PATH_TOLERANCE_VIOLATED: the measured state left the path tolerance while the
  trajectory ran; also used for safety stops (stop service, e-stop, protective stop), whose
  message says which. The arm decelerates to rest first.
- PREEMPTED: cancelled (after decelerating to rest), or replaced by a new goal or a streamed
  command (at once: the new command continues from the current desired state).

Outcomes of stopped goals are held back until the arm is at rest (every joint slower than the
stopped-velocity tolerance after the ramp), or until a settle timeout, so that a client that
receives the result may plan from a stationary arm.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Hashable, List, Optional, Union

import numpy as np

from arm_commander.sim.config import StopConfig, TolerancesConfig
from arm_commander.sim.interpolation import State, segment_between
from arm_commander.sim.joint_limits import JointLimits
from arm_commander.sim.prepared import (
    INTERPOLATED_VELOCITY_MARGIN,
    SAMPLES_PER_SEGMENT,
    Joined,
    PreparedTrajectory,
    Shifted,
    segment_problem,
)
from arm_commander.sim.stop_ramp import StopRamp, plan_stop
from arm_commander.sim.tolerances import Tolerances, violations
from arm_commander.sim.trajectory import ErrorCode, TrajectoryRejected
from arm_commander.sim.validation import LIMIT_EPSILON, ValidTrajectory

__all__ = ["GoalStatus", "Outcome", "MotionController", "MotionMode", "GoalSpec", "Hold", "Spliced",
           "INTERPOLATED_VELOCITY_MARGIN", "SAMPLES_PER_SEGMENT"]


class GoalStatus(enum.Enum):
    """Terminal status of a goal, as actionlib reports it."""

    SUCCEEDED = "SUCCEEDED"
    ABORTED = "ABORTED"
    PREEMPTED = "PREEMPTED"


@dataclass(frozen=True)
class Outcome:
    """How goal `goal_id` ended."""

    goal_id: Hashable
    status: GoalStatus
    error_code: ErrorCode
    message: str
    # The goal ended because its controller stopped (program stop, protective stop, e-stop,
    # switch_controller): a control_msgs client hears PREEMPTED, as from a real stopped controller.
    controller_stopped: bool = False


@dataclass(frozen=True)
class GoalSpec:
    """The tolerances that come with an action goal (streamed commands have none)."""

    goal_id: Hashable
    path: Tolerances
    goal: Tolerances
    goal_time_tolerance: float


class MotionMode(enum.Enum):
    """What the reference is doing."""

    HOLD = "HOLD"              # holding a position
    TRAJECTORY = "TRAJECTORY"  # following a goal's or a streamed trajectory
    STOPPING = "STOPPING"      # braking to rest


class Hold:
    """Reference that holds positions with zero velocity."""

    def __init__(self, positions):
        self.final_positions = np.asarray(positions, float).copy()
        self.end_time = -math.inf

    def sample(self, t: float) -> State:
        n = len(self.final_positions)
        return self.final_positions.copy(), np.zeros(n), np.zeros(n)


class Spliced:
    """The previous reference until `switch_time`, then `rest` (a command with a future start)."""

    def __init__(self, prefix, switch_time: float, rest: "Union[Shifted, Joined]"):
        self.prefix, self.switch_time, self.rest = prefix, switch_time, rest
        self.final_positions = rest.final_positions
        self.end_time = rest.end_time

    def sample(self, t: float) -> State:
        return self.prefix.sample(t) if t < self.switch_time else self.rest.sample(t)


class MotionController:
    """The reference of the joints and the bookkeeping of the goal that owns it.

    Not thread-safe: the driver calls it from its simulation thread only.
    """

    def __init__(self, limits: JointLimits, tolerances: TolerancesConfig, stop: StopConfig,
                 initial_positions):
        self.limits = limits
        self.tolerances = tolerances
        self.stop_config = stop
        self.reference: Union[Hold, StopRamp, Shifted, Joined, Spliced] = Hold(initial_positions)
        self.mode = MotionMode.HOLD
        self.goal: Optional[GoalSpec] = None
        self.streaming = False            # the trajectory in progress came from the command topic
        self._deferred: Optional[Outcome] = None
        self._settle_deadline = math.inf

    # ---------------------------------------------------------------- queries

    @property
    def moving(self) -> bool:
        """True unless holding still."""
        return self.mode is not MotionMode.HOLD

    @property
    def active_goal_id(self) -> Optional[Hashable]:
        """Id of the goal whose trajectory is followed, if any."""
        return self.goal.goal_id if self.goal else None

    def desired(self, t: float) -> State:
        """Desired positions, velocities and accelerations at sim time t."""
        return self.reference.sample(t)

    # ---------------------------------------------------------------- commands

    def plan(self, now: float, prepared: PreparedTrajectory, valid: ValidTrajectory, measured_q: np.ndarray):
        """The reference that would follow ``prepared`` (placed in time as ``valid``, from
        :func:`~arm_commander.sim.validation.in_sim_time`) from now; raises TrajectoryRejected
        if its start does not match the arm or its interpolation breaks the limits. Changes
        nothing. Independent of the number of points: the segments are ``prepared``'s."""
        switch = max(now, valid.start_time) if valid.dropped == 0 else now
        start_state = self.reference.sample(switch)
        first = float(valid.times[0])
        if first <= switch + LIMIT_EPSILON:
            # The trajectory claims the arm is at point 0 now (or at its start): check it.
            actual = measured_q if switch <= now + LIMIT_EPSILON else start_state[0]
            self._check_start(valid.positions[0], actual, "measured" if actual is measured_q
                              else "expected at the start time")
        k0 = valid.dropped  # index of the first kept point
        bad = [k for k in prepared.bad_segments if k >= k0]
        if bad:
            raise TrajectoryRejected(ErrorCode.INVALID_GOAL, prepared.problem(bad[0], self.limits))
        shifted = Shifted(prepared.relative, valid.start_time)
        rest: Union[Shifted, Joined] = shifted
        if first > switch + 1e-9:
            head = segment_between(switch, start_state, first, prepared.state(k0), prepared.order)
            why = segment_problem(head, self.limits, f"the segment from the current state to point {k0}")
            if why:
                raise TrajectoryRejected(ErrorCode.INVALID_GOAL, why)
            rest = Joined(head, shifted)
        if switch > now + LIMIT_EPSILON:
            return Spliced(self.reference, switch, rest)
        return rest

    def _check_start(self, point0: np.ndarray, actual: np.ndarray, where: str) -> None:
        tol = self.tolerances.start_position
        if tol <= 0:
            return
        error = point0 - actual
        bad = [j for j in range(len(error)) if abs(error[j]) > tol]
        if bad:
            j = bad[0]
            raise TrajectoryRejected(
                ErrorCode.INVALID_GOAL,
                f"start point differs from the current state: {self.limits.names[j]} is "
                f"{point0[j]:.5g} rad in point 0 but {actual[j]:.5g} rad {where} "
                f"(start tolerance {tol:g} rad)"
                + (f"; {len(bad) - 1} more joint(s) differ" if len(bad) > 1 else ""))

    def start(self, now: float, reference, goal: Optional[GoalSpec], preempt_reason: str) -> List[Outcome]:
        """Follow `reference` (from `plan`) for `goal` (None: a streamed command).

        Returns the outcome of the goal this replaces (PREEMPTED with `preempt_reason`) and of
        a stopped goal still waiting for the arm to come to rest.
        """
        outcomes = self._release(preempt_reason)
        self.reference = reference
        self.mode = MotionMode.TRAJECTORY
        self.goal = goal
        self.streaming = goal is None
        return outcomes

    def cancel(self, goal_id: Hashable, now: float, measured_q, measured_v) -> bool:
        """Brake the active goal `goal_id` to rest, then report it PREEMPTED. False if it is not
        the active goal (finished, replaced or unknown)."""
        if self.goal is None or self.goal.goal_id != goal_id:
            return False
        self.stop(now, measured_q, measured_v, self.stop_config.cancel_deceleration_scale,
                  GoalStatus.PREEMPTED, ErrorCode.SUCCESSFUL, "goal cancelled by the client")
        return True

    def stop(self, now: float, measured_q, measured_v, scale: float, status: GoalStatus,
             code: ErrorCode, message: str, controller_stopped: bool = False) -> None:
        """Brake from the measured state at `scale` times the acceleration limits; the active
        goal (if any) ends with (status, code, message) once the arm is at rest."""
        ramp = plan_stop(now, measured_q, measured_v, self.limits.acceleration, scale)
        if self.mode is MotionMode.STOPPING and isinstance(self.reference, StopRamp) \
                and ramp.end_time >= self.reference.end_time:
            return  # already braking at least this hard
        if self.goal is not None:
            self._deferred = Outcome(self.goal.goal_id, status, code, message, controller_stopped)
            self.goal = None
        self.streaming = False
        self.reference = ramp
        self.mode = MotionMode.STOPPING
        self._settle_deadline = ramp.end_time + self.stop_config.settle_timeout

    def hold(self, positions, reason: str = "motion replaced by a hold",
             controller_stopped: bool = False) -> List[Outcome]:
        """Hold `positions` at once (after a reset); outcomes of anything this ends."""
        outcomes = self._release(reason, controller_stopped)
        self.reference = Hold(positions)
        self.mode = MotionMode.HOLD
        return outcomes

    # ---------------------------------------------------------------- per step

    def update(self, now: float, measured_q: np.ndarray, measured_v: np.ndarray,
               velocity_scale: float = 1.0) -> List[Outcome]:
        """Check tolerances and completion at motion time `now`; outcomes of goals that ended.
        `velocity_scale`: d(motion time)/d(sim time) (the speed scaling while a trajectory runs)."""
        if self.mode is MotionMode.TRAJECTORY:
            return self._update_trajectory(now, measured_q, measured_v, velocity_scale)
        if self.mode is MotionMode.STOPPING:
            if isinstance(self.reference, StopRamp) and now >= self.reference.end_time:
                # Ramp done: hold where the arm *is* (brakes on). Holding the ramp's end instead
                # would keep a blocked arm pushing into what it hit with up to its full torque.
                self.reference = Hold(measured_q)
            at_rest = isinstance(self.reference, Hold) and \
                np.all(np.abs(measured_v) < self.tolerances.stopped_velocity)
            if at_rest or now >= self._settle_deadline:
                outcome = self._deferred
                if outcome is not None and not at_rest:
                    outcome = Outcome(outcome.goal_id, outcome.status, outcome.error_code,
                                      outcome.message + f" (the arm was not at rest "
                                      f"{self.stop_config.settle_timeout:g} s after the stop ramp)",
                                      outcome.controller_stopped)
                self._deferred = None
                self.reference = Hold(self.reference.final_positions)
                self.mode = MotionMode.HOLD
                return [outcome] if outcome else []
        return []

    def _update_trajectory(self, now, q, v, velocity_scale: float = 1.0) -> List[Outcome]:
        end = self.reference.end_time
        goal = self.goal
        if goal is None:  # streamed: no tolerances, just finish
            if now >= end:
                self.reference = Hold(self.reference.final_positions)
                self.mode = MotionMode.HOLD
                self.streaming = False
            return []
        names = self.limits.names
        if now <= end:
            qd, vd, _ = self.reference.sample(now)
            bad = violations(goal.path, names, qd - q, vd * velocity_scale - v)
            if bad:
                self.stop(now, q, v, self.stop_config.cancel_deceleration_scale, GoalStatus.ABORTED,
                          ErrorCode.PATH_TOLERANCE_VIOLATED,
                          f"path tolerance violated {now - self._start_of(goal):.3f} s into the goal: "
                          + "; ".join(bad))
                return []
        if now >= end:
            final = self.reference.final_positions
            bad = violations(goal.goal, names, final - q, -v)
            if not bad:
                self._finish(Hold(final))
                return [Outcome(goal.goal_id, GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL,
                                "trajectory completed within the goal tolerance")]
            if now > end + goal.goal_time_tolerance:
                self._finish(Hold(final))
                return [Outcome(goal.goal_id, GoalStatus.ABORTED, ErrorCode.GOAL_TOLERANCE_VIOLATED,
                                f"goal tolerance violated {now - end:.3f} s after the trajectory's end "
                                f"(goal_time_tolerance {goal.goal_time_tolerance:g} s): " + "; ".join(bad))]
        return []

    # ---------------------------------------------------------------- helpers

    def _start_of(self, goal: GoalSpec) -> float:
        ref = self.reference
        if isinstance(ref, Spliced):
            return ref.switch_time
        return getattr(ref, "start_time", 0.0)

    def _finish(self, hold: Hold) -> None:
        self.goal = None
        self.streaming = False
        self.reference = hold
        self.mode = MotionMode.HOLD

    def _release(self, reason: str, controller_stopped: bool = False) -> List[Outcome]:
        outcomes = []
        if self._deferred is not None:
            outcomes.append(self._deferred)
            self._deferred = None
        if self.goal is not None:
            outcomes.append(Outcome(self.goal.goal_id, GoalStatus.PREEMPTED, ErrorCode.SUCCESSFUL, reason,
                                    controller_stopped))
            self.goal = None
        self.streaming = False
        return outcomes
