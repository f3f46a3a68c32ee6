"""The plan-execution pipeline of one move, shared by the in-process core and the commander node
(ROS-free).

A :class:`MoveRun` takes a :class:`~arm_commander.api.requests.MoveRequest` from its arrival to
its :class:`~arm_commander.api.core.MoveResult`:

1. the state to plan from: a joint state no older than the request and the end of the previous
   move (:meth:`.execution.StateSync.plan_state`);
2. resolve, plan (in the planning backend, a worker process by default, cancellable) and
   time-parameterize: :meth:`.move_group.MoveGroup.plan_move`;
3. execute through the core's :class:`.execution.TrajectoryExecutor` (the SimDriver or the
   FollowJointTrajectory action); a cancel brakes the arm to rest;
4. the outcome: a joint state measured after the driver's result must show the arm at rest,
   the end state must meet the goal tolerances; the state, code and message come from the one
   table in :mod:`.outcomes`.

Cancelling (:meth:`MoveRun.cancel`, any thread) sets the run's CancelToken: the planning backend
cancels the plan in flight, the executor stops the motion. Nothing is sent to the robot for a
request that fails validation or planning. :meth:`MoveRun.run` never raises: every failure is
a result naming the value.
"""
from __future__ import annotations

import dataclasses
import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from arm_commander.api.core import MoveHandle, MovePhase, MoveResult
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.moves.backends import CancelToken
from arm_commander.moves.execution import (
    ExecutionResult,
    ExecutionStatus,
    StaleStateError,
    StateSync,
    StateWaitCancelled,
    TrajectoryExecutor,
)
from arm_commander.moves.move_group import MoveGroup, MovePlan
from arm_commander.moves.outcomes import (
    EXECUTION_OUTCOMES,
    GOAL_MISSED,
    NOT_AT_REST,
    REST_CHECKED,
    ExecutionOutcome,
    failure_state,
)
from arm_commander.moves.plan_store import PlanStore, scene_revision
from arm_commander.moves.resolve import MoveError, error_from_exception
from arm_commander.moves.shared_moves import WorkspaceGate
from arm_commander.planning.time_parameterization import Trajectory

__all__ = ["MoveContext", "MoveRun", "MoveOutcome", "FeedbackFn", "start_move"]

S, C = GeneralCommanderStates, CommanderErrorCode
_log = logging.getLogger(__name__)

#: ``on_feedback(phase, progress, text)``: PLANNING / EXECUTING, fraction executed, a short text.
FeedbackFn = Callable[[MovePhase, float, str], None]
#: Progress feedback is sent when the fraction grew by this much (and at the end).
PROGRESS_STEP = 0.02


@dataclass
class MoveContext:
    """What the moves of one core share: its move group, executor and joint-state rules.

    not_ready: returns why the core cannot move now ("" or None when it can), checked first.
    workspace: the arm's gate to a workspace shared with other arms (None: the arm is alone):
    their spheres are obstacles of the plan, the plan is reserved before it executes.
    """

    group: MoveGroup
    executor: TrajectoryExecutor
    states: StateSync
    not_ready: Callable[[], Optional[str]] = field(default=lambda: None)
    workspace: Optional[WorkspaceGate] = None
    #: plans made ahead and plans that repeat (None: every move plans afresh)
    plans: Optional[PlanStore] = None


@dataclass(frozen=True)
class MoveOutcome:
    """The end of a run: its result, the plan (None when planning failed), the trajectory that was
    sent or about to be sent to the robot (None when none was), and the robot time of the joint
    state the result's final positions come from (0 when none)."""

    result: MoveResult
    plan: Optional[MovePlan] = None
    trajectory: Optional[Trajectory] = None
    final_time: float = 0.0


class MoveRun:
    """One move, from its request to its outcome (see the module docstring)."""

    def __init__(self, context: MoveContext, request: MoveRequest, request_time: float,
                 on_feedback: Optional[FeedbackFn] = None, name: str = "move", *,
                 plan_only: bool = False, start_state=None) -> None:
        """``request_time``: robot time of the request's arrival (the plan starts from a joint
        state at least this new). ``on_feedback`` must return quickly. ``plan_only``: plan from
        ``start_state`` (joint positions; None: the measured state) and store the plan in the
        context's PlanStore without executing it (the result's plan_id names it); a later move
        of the same request uses it if it still applies (:mod:`.plan_store`)."""
        self.context = context
        self.plan_only = bool(plan_only)
        self.start_state = start_state
        self.plan_id = ""
        self.used_plan = ""       # the stored plan executed ("" when planned afresh) ...
        self.used_ahead = False   # ... and whether it was planned ahead
        self.request = request
        self.request_time = float(request_time)
        # The joint-state clock's restart count at the request (a restart makes request_time moot).
        self.request_epoch = context.states.epoch
        self.name = name
        self.token = CancelToken()
        self.abort_reason = ""
        self.plan_state_time = 0.0
        self._on_feedback = on_feedback
        self._t0 = time.perf_counter()
        self._last_progress = 0.0
        self._last_scaling = 1.0
        self.reservation: Optional[str] = None
        #: the last point of the trajectory being executed (None until the driver has accepted it)
        self.trajectory_end: Optional[tuple] = None
        #: wall seconds of each step: state (the wait for a state to plan from), plan, execute, rest
        self.timings: dict = {}

    def cancel(self) -> None:
        """Cancel the planning or the motion (returns at once; :meth:`run` then ends ABORTED /
        CANCELLED once the arm is at rest, or with its own result if it finished first)."""
        self.token.set()

    def abort(self, reason: str) -> None:
        """Stop it like :meth:`cancel`, but the result is ABORTED EXECUTION_FAILED with ``reason``
        (not a cancel on request: e.g. the robot's clock restarted)."""
        self.abort_reason = reason
        self.token.set()

    @property
    def cancelled(self) -> bool:
        return self.token.is_set()

    # ------------------------------------------------------------------ the run
    def run(self) -> MoveOutcome:
        """Plan and execute (blocking; in the move's own thread). Never raises."""
        try:
            plan = self._plan()
            if isinstance(plan, MoveOutcome):
                return plan
            if self.plan_only:
                note = f"; {plan.message}" if plan.message else ""
                return self._outcome(S.SUCCEEDED, C.SUCCESS, f"planned ({self.plan_id}), not executed{note}",
                                     planning_time=plan.planning_time, plan=plan, trajectory=plan.trajectory)
            return self._execute(plan)
        except Exception as exc:  # never leave a move without a result
            _log.exception("%s: failed", self.name)
            return self._outcome(S.ERROR, C.INTERNAL, f"{type(exc).__name__}: {exc}",
                                 planning_time=time.perf_counter() - self._t0)
        finally:  # the motion is over (or never started): the other arms may use its volume
            if self.context.workspace is not None:
                self.context.workspace.release(self.reservation)

    def _plan(self):
        """The MovePlan, or the MoveOutcome of a move that ends before execution."""
        ctx, request = self.context, self.request
        try:
            if not isinstance(request, MoveRequest):
                raise MoveError(C.INVALID_INPUT, f"execute: expected a MoveRequest, got {type(request).__name__}")
            problem = ctx.not_ready()
            if problem:
                raise MoveError(C.NOT_READY, problem)
            if self.plan_only and ctx.workspace is not None:
                raise MoveError(C.NOT_READY, "planning ahead is not available in a shared workspace "
                                "(the other arms' positions at the start are not known ahead)")
            self._feedback(MovePhase.PLANNING, 0.0, f"planning {request.description}")
            if self.plan_only and self.start_state is not None:
                q = self._given_start()
            else:
                sample = ctx.states.plan_state(self.request_time, self.request_epoch, cancelled=self.token.is_set)
                self.plan_state_time = sample.time
                q = np.array(sample.position, dtype=float)
            self.timings["state"] = self._elapsed()
            if ctx.workspace is None:
                plan = self._plan_with_store(q)
                self.timings["plan"] = self._elapsed() - self.timings["state"]
                return plan
            plan, self.reservation = ctx.workspace.plan_and_reserve(
                lambda obstacles: self._plan_or_error(q, obstacles), self.token, ctx.states.latest_time)
            return plan
        except StaleStateError as exc:
            return self._outcome(S.ERROR, C.NOT_READY, str(exc), planning_time=self._elapsed())
        except StateWaitCancelled as exc:
            return self._outcome(S.ABORTED, C.CANCELLED, str(exc), planning_time=self._elapsed())
        except Exception as exc:
            err = error_from_exception(exc)
            if err.code is C.INTERNAL:
                _log.error("%s: planning failed: %s", self.name, err.message)
            return self._outcome(failure_state(err.code), err.code, err.message, planning_time=self._elapsed())

    def describe_timings(self) -> str:
        """The wall time of each step, e.g. ``state 0.002 s, plan 0.041 s (stored plan2), ...``."""
        parts = [f"{k} {v:.3f} s" for k, v in self.timings.items()]
        if self.used_plan:
            parts.append(f"stored plan {self.used_plan} ({'planned ahead' if self.used_ahead else 'a repeated move'})")
        return ", ".join(parts)

    def _given_start(self) -> np.ndarray:
        names = self.context.group.robot.joint_names
        try:
            q = np.array(self.start_state, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise MoveError(C.INVALID_INPUT, f"start_state: expected {len(names)} joint positions, "
                            f"got {self.start_state!r}") from None
        if q.size != len(names) or not np.all(np.isfinite(q)):
            raise MoveError(C.INVALID_INPUT, f"start_state: expected {len(names)} finite joint positions "
                            f"({', '.join(names)}), got {np.round(q, 6).tolist()}")
        return q

    def _plan_with_store(self, q: np.ndarray) -> MovePlan:
        """A stored plan that still applies (not for plan_only runs), else a new one (stored)."""
        store, group = self.context.plans, self.context.group
        if store is None:
            if self.plan_only:
                raise MoveError(C.NOT_READY, "planning ahead is switched off (no plan store: param plan_ahead false)")
            return group.plan_move(self.request, q, self.token)
        if self.plan_only:
            # Asked again for a plan it has (a tree planning two moves ahead asks for the second
            # again while the first executes): that plan, not a second search.
            store.wait_pending(self.request, self.request.planning_time + 5.0, self.token.is_set)
            stored = store.find_ahead(self.request, q, scene_revision(group))
            if stored is not None:
                self.plan_id = stored.plan_id
                return dataclasses.replace(stored.plan, planning_time=self._elapsed())
            with store.planning_ahead(self.request):
                revision = scene_revision(group)
                plan = group.plan_move(self.request, q, self.token)
                self.plan_id = store.add(self.request, plan, revision, ahead=True)
            return plan
        # The same move being planned ahead now: its plan, not a second search.
        store.wait_pending(self.request, self.request.planning_time + 5.0, self.token.is_set)
        revision = scene_revision(group)
        entry, why = store.lookup(self.request, q, revision)
        if entry is not None:
            self.used_plan, self.used_ahead = entry.plan_id, entry.ahead
            _log.info("%s: executing stored plan %s (%s)", self.name, entry.plan_id,
                      "planned ahead" if entry.ahead else "a repeated move")
            return dataclasses.replace(entry.plan, planning_time=self._elapsed())
        _log.debug("%s: planning (%s)", self.name, why)
        plan = group.plan_move(self.request, q, self.token)
        self.plan_id = store.add(self.request, plan, revision, ahead=False)
        return plan

    def _plan_or_error(self, q: np.ndarray, obstacles):
        """A plan with the other arms' spheres as obstacles, or the MoveError why not."""
        try:
            return self.context.group.plan_move(self.request, q, self.token, obstacles=obstacles)
        except Exception as exc:
            return error_from_exception(exc)

    def _execute(self, plan: MovePlan) -> MoveOutcome:
        ctx, request, traj = self.context, self.request, plan.trajectory
        planning_time = plan.planning_time
        if len(traj) < 2:
            note = f" ({plan.message})" if plan.message else ""
            return self._outcome(S.SUCCEEDED, C.SUCCESS, "already at the target" + note,
                                 planning_time=planning_time, plan=plan)
        if self.token.is_set():
            return self._outcome(S.ABORTED, C.CANCELLED, "cancelled before execution", planning_time=planning_time,
                                 plan=plan, trajectory=traj)
        self._feedback(MovePhase.EXECUTING, 0.0, f"executing a {traj.duration:.2f} s trajectory")
        traj = plan.to_execute
        end = tuple(float(v) for v in traj.positions[-1])

        def started() -> None:
            # Where it ends is said once the driver has the trajectory, not before: a client that
            # plans its next move from there then does not compete with this one's hand-over.
            self.trajectory_end = end
            self._feedback(MovePhase.EXECUTING, 0.0, f"the driver executes a {traj.duration:.2f} s trajectory")

        t0 = time.perf_counter()
        result = ctx.executor.execute(traj, self.token, goal_joint_tolerance=request.goal_joint_tolerance,
                                      on_progress=self._progress, on_started=started)
        self.timings["execute"] = time.perf_counter() - t0
        return self._finish_execution(plan, result)

    def _finish_execution(self, plan: MovePlan, result: ExecutionResult) -> MoveOutcome:
        ctx, status = self.context, result.status
        row = EXECUTION_OUTCOMES[status]
        message = row.text.format(message=result.message)
        if status in REST_CHECKED:
            # The move ends only once a joint state measured after the driver's result shows the
            # arm at rest; if it does not come to rest in time, that is the result (an error).
            t0 = time.perf_counter()
            rest = ctx.states.wait_for_rest(result.result_stamp)
            self.timings["rest"] = time.perf_counter() - t0
            if rest is not None:
                row, message = NOT_AT_REST, f"{rest} (driver outcome: {status.value}: {result.message})"
        if row.code is C.SUCCESS:
            latest = ctx.states.latest()
            missed = ctx.group.goal_error(plan, self.request, latest.position) if latest is not None else None
            row, message = (GOAL_MISSED, missed) if missed else (row, plan.message)
        elif status is ExecutionStatus.REJECTED:
            message += (f" (planned from the joint state at t = {self.plan_state_time:.3f} s; latest "
                        f"t = {ctx.states.latest_time():.3f} s; not re-planned)")
        return self._row_outcome(row, message, plan, result)

    def _row_outcome(self, row: ExecutionOutcome, message: str, plan: MovePlan,
                     result: ExecutionResult) -> MoveOutcome:
        execution_time = result.execution_time if row.moved else 0.0
        return self._outcome(row.state, row.code, message, row.moved, plan.planning_time, execution_time,
                             plan=plan, trajectory=plan.to_execute)

    # ------------------------------------------------------------------ helpers
    def _elapsed(self) -> float:
        return time.perf_counter() - self._t0

    def _feedback(self, phase: MovePhase, progress: float, text: str) -> None:
        if self._on_feedback is not None:
            self._on_feedback(phase, progress, text)

    def _progress(self, fraction: float, speed_scaling: float = 1.0) -> None:
        scaling_changed = abs(speed_scaling - self._last_scaling) > 1e-3
        if (fraction - self._last_progress >= PROGRESS_STEP or (fraction >= 1.0 > self._last_progress)
                or scaling_changed):
            self._last_progress, self._last_scaling = fraction, speed_scaling
            note = "" if speed_scaling >= 1.0 - 1e-6 else f" at speed scaling {speed_scaling:.2f}"
            self._feedback(MovePhase.EXECUTING, fraction, f"executing: {fraction:.0%}{note}")

    def _outcome(self, state: GeneralCommanderStates, code: CommanderErrorCode, message: str, moved: bool = False,
                 planning_time: float = 0.0, execution_time: float = 0.0, *, plan: Optional[MovePlan] = None,
                 trajectory: Optional[Trajectory] = None) -> MoveOutcome:
        if self.abort_reason and code is C.CANCELLED:
            state, code, message = S.ABORTED, C.EXECUTION_FAILED, f"aborted: {self.abort_reason} ({message})"
        s = self.context.states.latest()
        end = None if trajectory is None else tuple(float(v) for v in trajectory.positions[-1])
        result = MoveResult(state, code, message, planning_time, execution_time, moved,
                            None if s is None else tuple(s.position), plan_id=self.plan_id or self.used_plan,
                            trajectory_end=end)
        return MoveOutcome(result, plan, trajectory, 0.0 if s is None else s.time)


def start_move(context: MoveContext, request: MoveRequest, request_time: float, rid: str, *,
               plan_only: bool = False, start_state=None) -> MoveHandle:
    """A MoveRun of ``request`` in its own thread (``move-<rid>``) and its handle: the handle's
    phase follows the run's feedback, its ``trajectory_end`` is set when execution starts."""
    holder: dict = {}

    def feedback(phase: MovePhase, _progress: float, _text: str) -> None:
        if phase is MovePhase.EXECUTING and holder["run"].trajectory_end is not None:
            handle._set_trajectory_end(holder["run"].trajectory_end)
        handle._set_phase(phase)

    run = MoveRun(context, request, request_time, feedback, name=f"{'plan' if plan_only else 'move'} {rid}",
                  plan_only=plan_only, start_state=start_state)
    holder["run"] = run
    handle = MoveHandle(rid, request, cancel_fn=run.cancel)

    def run_and_finish() -> None:
        result = run.run().result
        if plan_only and result.trajectory_end is not None:
            handle._set_trajectory_end(result.trajectory_end)   # where the stored plan ends
        handle._finish(result)

    threading.Thread(target=run_and_finish, name=f"move-{rid}", daemon=True).start()
    return handle
