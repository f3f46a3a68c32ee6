"""The move action of the commander node (arm_commander_pkg/Move): plan with the move group in
its worker process, execute through the driver's trajectory action.

actionlib's ActionServer (not the Simple one) gives every goal its own handle: results go to the
goal they belong to (matched by goal id), a goal from one client never ends another client's.
Callbacks only validate, accept and start a thread; every wait happens in the goal's thread.

Per goal:

* malformed goals (unknown kind, NaN, wrong list lengths, ...) are rejected with the reason;
  a goal arriving while another move or servo session runs is rejected as busy (nothing is
  queued, preempted or re-planned silently);
* PLANNING: :meth:`MoveGroup.plan_move` from the current joint state; a cancel sets the plan's
  CancelToken, which cancels the worker's plan;
* PLANNING starts from a joint state stamped at or after the goal's arrival and the end of the
  previous move (robot time; under load the latest state received may be older);
* EXECUTING: the trajectory goes to the driver; a cancel cancels the driver goal and the goal
  ends once the driver has reported the arm stopped *and* a joint state measured after that
  shows every joint below rest_velocity (1e-3 rad/s); if that does not happen within
  rest_timeout, the result is an ERROR saying so (never a silent early success);
* the result (state, error code, message naming the value, planning time, executed trajectory)
  follows the in-process core's rules exactly, so GeneralCommander behaves the same over both.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Dict, Optional

import actionlib
import numpy as np
import rospy
from arm_commander_pkg.msg import JointTolerance, MoveAction, MoveFeedback
from arm_commander_pkg.msg import MoveResult as MoveResultMsg

from arm_commander.api.core import MoveResult
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.api.targets import MoveRequest
from arm_commander.moves.backends import CancelToken
from arm_commander.moves.move_group import MoveGroup, MovePlan
from arm_commander.moves.resolve import MoveError, error_from_exception
from arm_commander.ros.convert import trajectory_to_msg
from arm_commander.ros.joint_states import JointStateMonitor, StaleStateError
from arm_commander.ros.move_convert import request_from_goal
from arm_commander.ros.trajectory_client import ExecutionStatus, TrajectoryExecutor

S, C = GeneralCommanderStates, CommanderErrorCode


class MotionArbiter:
    """At most one motion (move or servo goal) at a time across the node's capabilities."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._active: Optional[tuple] = None  # (goal id, description)

    def acquire(self, goal_id: str, description: str) -> Optional[str]:
        """None when ``goal_id`` may move now; otherwise why not (naming the active goal)."""
        with self._lock:
            if self._active is not None:
                return (f"the commander node is busy with goal {self._active[0]} ({self._active[1]}); "
                        "cancel it or wait for its result")
            self._active = (goal_id, description)
            return None

    def release(self, goal_id: str) -> None:
        with self._lock:
            if self._active is not None and self._active[0] == goal_id:
                self._active = None

    @property
    def active(self) -> Optional[str]:
        with self._lock:
            return None if self._active is None else self._active[0]


def result_msg(result: MoveResult, trajectory=None, final_time: float = 0.0) -> MoveResultMsg:
    """The action result of a core MoveResult (``final_time``: robot time of its final joint
    state, so that clients can wait until their own joint state is as new)."""
    msg = MoveResultMsg(state=result.state.name, error_code=int(result.error_code), message=result.message,
                        moved=bool(result.moved), planning_time=float(result.planning_time),
                        execution_time=float(result.execution_time))
    if trajectory is not None:
        msg.trajectory = trajectory
    if result.final_positions is not None:
        msg.final_joint_positions = [float(v) for v in result.final_positions]
    msg.final_time = float(final_time)
    return msg


def send_result(handle: actionlib.ServerGoalHandle, result: MoveResult, trajectory=None,
                final_time: float = 0.0) -> None:
    """End the goal with the status matching the result: SUCCEEDED, PREEMPTED (cancelled on
    request) or ABORTED (everything else, the error code saying why)."""
    msg = result_msg(result, trajectory, final_time)
    text = f"{result.error_code.name}: {result.message}" if result.message else result.error_code.name
    if result.state is S.SUCCEEDED:
        handle.set_succeeded(msg, text)
    elif result.error_code is C.CANCELLED:
        handle.set_canceled(msg, text)
    else:
        handle.set_aborted(msg, text)


class _MoveRun:
    """One accepted move goal, run in its own thread."""

    def __init__(self, cap: "MoveActionServer", handle: actionlib.ServerGoalHandle, request: MoveRequest):
        self.cap = cap
        self.handle = handle
        self.goal_id = handle.get_goal_id().id
        self.request = request
        self.token = CancelToken()
        self.lock = threading.Lock()
        self.executing = False
        # Robot (ROS) time when the goal arrived: the plan starts from a joint state at least this new.
        self.request_time = rospy.get_time()
        self.plan_state_time = 0.0

    def cancel(self) -> None:
        self.token.set()

    def feedback(self, phase: int, progress: float, state: str) -> None:
        self.handle.publish_feedback(MoveFeedback(phase=phase, progress=progress, state=state))

    def run(self) -> None:
        trajectory_msg = None
        try:
            result, trajectory_msg = self._run()
        except Exception as exc:  # never leave a goal without a result
            rospy.logerr(f"commander: move goal {self.goal_id} failed: {type(exc).__name__}: {exc}")
            result = self.cap.result(S.ERROR, C.INTERNAL, f"{type(exc).__name__}: {exc}")
        finally:
            self.cap.finished(self)
        latest = self.cap.state.latest()
        send_result(self.handle, result, trajectory_msg, 0.0 if latest is None else latest.time)

    def _run(self):
        cap, request = self.cap, self.request
        t0 = time.perf_counter()
        self.feedback(MoveFeedback.PLANNING, 0.0, f"planning {request.description}")
        try:
            sample = cap.fresh_q(self.request_time)
            self.plan_state_time = sample.time
            q = np.array(sample.position, dtype=float)
            plan = cap.group.plan_move(request, q, self.token)
        except StaleStateError as exc:
            return cap.result(S.ERROR, C.NOT_READY, str(exc), planning_time=time.perf_counter() - t0), None
        except MoveError as exc:
            st = S.ABORTED if exc.code is C.CANCELLED else S.ERROR
            return cap.result(st, exc.code, exc.message, planning_time=time.perf_counter() - t0), None
        except Exception as exc:
            err = error_from_exception(exc)
            if err.code is C.INTERNAL:
                rospy.logerr(f"commander: planning goal {self.goal_id} failed: {err.message}")
            return cap.result(S.ERROR, err.code, err.message, planning_time=time.perf_counter() - t0), None
        return self._execute(plan)

    def _execute(self, plan: MovePlan):
        cap, request = self.cap, self.request
        planning_time = plan.planning_time
        traj = plan.trajectory
        if len(traj) < 2:
            note = f" ({plan.message})" if plan.message else ""
            return cap.result(S.SUCCEEDED, C.SUCCESS, "already at the target" + note,
                              planning_time=planning_time), None
        msg = trajectory_to_msg(traj)
        tolerance = request.goal_joint_tolerance
        goal_tolerance = [JointTolerance(name=n, position=tolerance) for n in traj.joint_names] if tolerance > 0 else []
        if self.token.is_set():
            return cap.result(S.ABORTED, C.CANCELLED, "cancelled before execution", planning_time=planning_time), msg
        self.feedback(MoveFeedback.EXECUTING, 0.0, f"executing a {traj.duration:.2f} s trajectory")
        last = [0.0]

        def progress(fraction: float) -> None:
            if fraction - last[0] >= 0.02 or fraction >= 1.0:
                last[0] = fraction
                self.feedback(MoveFeedback.EXECUTING, fraction, f"executing: {fraction:.0%}")

        outcome = cap.executor.execute(msg, self.token, progress, goal_tolerance=goal_tolerance)
        elapsed = outcome.execution_time
        status = outcome.status
        if status in (ExecutionStatus.SUCCEEDED, ExecutionStatus.CANCELLED, ExecutionStatus.ABORTED,
                      ExecutionStatus.TIMEOUT):
            # The move ends only once a joint state measured after the driver's result shows the
            # arm at rest; if it does not come to rest in time, that is the result (an error).
            rest = cap.wait_for_rest(outcome.result_stamp)
            if rest is not None:
                return cap.result(S.ERROR, C.EXECUTION_FAILED,
                                  f"{rest} (driver outcome: {status.value}: {outcome.message})",
                                  True, planning_time, elapsed), msg
        if status is ExecutionStatus.SUCCEEDED:
            q_final = cap.state.latest()
            error = cap.group.goal_error(plan, request, q_final.position) if q_final is not None else None
            if error:
                return cap.result(S.ABORTED, C.EXECUTION_FAILED, error, True, planning_time, elapsed), msg
            return cap.result(S.SUCCEEDED, C.SUCCESS, plan.message, True, planning_time, elapsed), msg
        if status is ExecutionStatus.CANCELLED:
            return cap.result(S.ABORTED, C.CANCELLED, "aborted: the arm was stopped", True, planning_time, elapsed), msg
        if status is ExecutionStatus.REJECTED:
            s0 = cap.state.latest()
            return cap.result(S.ERROR, C.EXECUTION_FAILED,
                              f"the robot refused the trajectory: {outcome.message} (planned from the joint "
                              f"state at t = {self.plan_state_time:.3f} s; latest "
                              f"t = {0.0 if s0 is None else s0.time:.3f} s; not re-planned)",
                              planning_time=planning_time), msg
        if status is ExecutionStatus.UNAVAILABLE:
            return cap.result(S.ERROR, C.NOT_READY, outcome.message, planning_time=planning_time), msg
        if status is ExecutionStatus.TIMEOUT:
            return cap.result(S.ABORTED, C.TIMEOUT, outcome.message, True, planning_time, elapsed), msg
        return cap.result(S.ABORTED, C.EXECUTION_FAILED, f"execution aborted: {outcome.message}", True,
                          planning_time, elapsed), msg


class MoveActionServer:
    """The ``move`` action of the node (see the module docstring)."""

    def __init__(self, name: str, group: MoveGroup, state: JointStateMonitor, executor: TrajectoryExecutor,
                 arbiter: MotionArbiter, *, state_sync_timeout: float = 5.0, rest_velocity: float = 1e-3,
                 rest_timeout: float = 5.0, on_goal_end: Optional[Callable[[str], None]] = None):
        self.state_sync_timeout = state_sync_timeout
        self.rest_velocity = rest_velocity
        self.rest_timeout = rest_timeout
        self.last_end_time = -float("inf")   # robot time of the at-rest state that ended the last move
        self.group = group
        self.state = state
        self.executor = executor
        self.arbiter = arbiter
        self._on_goal_end = on_goal_end
        self._runs: Dict[str, _MoveRun] = {}
        self._lock = threading.Lock()
        self.server = actionlib.ActionServer(name, MoveAction, self._on_goal, self._on_cancel, auto_start=False)
        self.server.start()

    def fresh_q(self, request_time: float):
        """The configuration to plan from: a joint state stamped at or after ``request_time``
        (robot time of the goal's arrival) and after the end of the previous move (message stamps,
        sim time under /use_sim_time), waiting at most ``state_sync_timeout`` wall s for it.

        Under load joint states arrive late; the latest one received may have been measured
        during the previous move (the driver then refuses the plan's start point). Raises
        StaleStateError naming both times when no such state arrives."""
        need = max(request_time, self.last_end_time)
        s = self.state.buffer.wait_for_sample(need - 1e-9, self.state_sync_timeout)
        if s is None:
            latest = self.state.latest()
            if latest is None:
                raise StaleStateError(f"no joint state received on {self.state.topic} within "
                                      f"{self.state_sync_timeout:g} s: is the driver running?")
            raise StaleStateError(f"no joint state on {self.state.topic} stamped at or after t = {need:.3f} s "
                                  f"(the request / the end of the previous move) within {self.state_sync_timeout:g} s; "
                                  f"the latest is from t = {latest.time:.3f} s: is the driver running?")
        return s

    def wait_for_rest(self, result_stamp: float = 0.0) -> Optional[str]:
        """After the driver's result: wait (at most rest_timeout wall s) for a joint state received
        after it, stamped no earlier than the result (``result_stamp``, robot time; 0 = unknown),
        in which every joint is slower than rest_velocity [rad/s]. None when at rest (and the
        time of that state becomes the end of the move); otherwise why not."""
        deadline = time.monotonic() + self.rest_timeout
        prev = self.state.latest()
        after = -float("inf") if prev is None else prev.time
        last = None
        while True:
            s = self.state.buffer.wait_for_sample(after, max(0.0, min(0.5, deadline - time.monotonic())))
            if s is not None:
                after, last = s.time, s
                if s.time >= result_stamp - 1e-9 and max(abs(v) for v in s.velocity) < self.rest_velocity:
                    self.last_end_time = max(self.last_end_time, s.time)
                    return None
            if time.monotonic() >= deadline:
                break
        if last is None:
            return (f"no joint state after the driver's result within {self.rest_timeout:g} s, so the arm "
                    f"is not known to be at rest")
        return (f"the arm did not come to rest within {self.rest_timeout:g} s after the driver's result: "
                f"joint speed {max(abs(v) for v in last.velocity):.3g} rad/s at t = {last.time:.3f} s "
                f"(at rest: below {self.rest_velocity:g} rad/s)")

    def result(self, state, code, message: str, moved: bool = False, planning_time: float = 0.0,
               execution_time: float = 0.0) -> MoveResult:
        s = self.state.latest()
        return MoveResult(state, code, message, planning_time, execution_time, moved,
                          None if s is None else tuple(s.position))

    # ------------------------------------------------------------------ callbacks (never block)
    def _on_goal(self, handle: actionlib.ServerGoalHandle) -> None:
        goal_id = handle.get_goal_id().id
        try:
            request = request_from_goal(handle.get_goal())
        except Exception as exc:  # TargetError (a ValueError) for a malformed goal; never raise into actionlib
            message = str(exc) if isinstance(exc, ValueError) else f"malformed goal: {type(exc).__name__}: {exc}"
            rospy.logwarn(f"commander: move goal {goal_id} rejected: {message}")
            handle.set_rejected(result_msg(self.result(S.ERROR, C.INVALID_INPUT, message)), message)
            return
        busy = self.arbiter.acquire(goal_id, request.description)
        if busy is not None:
            handle.set_rejected(result_msg(self.result(S.ERROR, C.NOT_READY, busy)), busy)
            return
        run = _MoveRun(self, handle, request)
        with self._lock:
            self._runs[goal_id] = run
        handle.set_accepted(f"planning {request.description}")
        threading.Thread(target=run.run, name=f"move-goal-{goal_id[-12:]}", daemon=True).start()

    def _on_cancel(self, handle: actionlib.ServerGoalHandle) -> None:
        with self._lock:
            run = self._runs.get(handle.get_goal_id().id)
        if run is not None:
            run.cancel()

    def finished(self, run: _MoveRun) -> None:
        with self._lock:
            self._runs.pop(run.goal_id, None)
        self.arbiter.release(run.goal_id)
        if self._on_goal_end is not None:
            self._on_goal_end(run.goal_id)

    def cancel_all(self) -> None:
        with self._lock:
            runs = list(self._runs.values())
        for run in runs:
            run.cancel()
