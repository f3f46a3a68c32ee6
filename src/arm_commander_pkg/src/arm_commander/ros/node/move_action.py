"""The move action of the commander node (arm_commander_pkg/Move): each goal is a
:class:`~arm_commander.moves.pipeline.MoveRun` (the pipeline the in-process core runs too) over
the node's move group (planning in its worker process) and the driver's FollowJointTrajectory
action (:class:`~arm_commander.ros.trajectory_client.FollowJointTrajectoryExecutor`).

actionlib's ActionServer (not the Simple one) gives every goal its own handle: results go to the
goal they belong to (matched by goal id), a goal from one client never ends another client's.
Callbacks only validate, accept and start a thread; every wait happens in the goal's thread.

Per goal:

* malformed goals (unknown kind, NaN, wrong list lengths, ...) are rejected with the reason;
  a goal arriving while another move or servo session runs is rejected as busy (nothing is
  queued, preempted or re-planned silently);
* PLANNING starts from a joint state stamped at or after the goal's arrival and the end of the
  previous move (robot time; under load the latest state received may be older); a cancel
  cancels the worker's plan;
* EXECUTING: the trajectory goes to the driver; a cancel cancels the driver goal and the goal
  ends once the driver has reported the arm stopped *and* a joint state measured after that
  shows every joint below rest_velocity (1e-3 rad/s); if that does not happen within
  rest_timeout, the result is an ERROR saying so (never a silent early success);
* the result (state, error code, message naming the value, planning time, executed trajectory)
  comes from the pipeline's one result-code table, so GeneralCommander behaves the same over
  both cores;
* a goal whose client has gone (killed mid-move) is cancelled: the arm stops
  (:mod:`arm_commander.validation.ros.goal_owners`, as the driver does for its goals);
* ``plan_only`` goals plan from ``start_state`` (empty: the measured state) and store the plan
  (:mod:`arm_commander.moves.plan_store`) without moving: they do not take the motion arbiter,
  so they run while a move executes (the node's plan-ahead); a later move goal of the same
  request executes the stored plan if it still applies (result ``plan_id``). Param
  ``plan_ahead`` false: no plan store (plan_only goals end NOT_READY, every move plans).
"""
from __future__ import annotations

import threading
from typing import Callable, Dict, Optional

import actionlib
import rospy
from arm_commander_pkg.msg import MoveAction, MoveFeedback
from arm_commander_pkg.msg import MoveResult as MoveResultMsg

from arm_commander.api.core import MovePhase, MoveResult
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.moves.execution import StateSync, TrajectoryExecutor
from arm_commander.moves.move_group import MoveGroup
from arm_commander.moves.pipeline import MoveContext, MoveRun
from arm_commander.moves.plan_store import PlanStore
from arm_commander.ros.action_util import fail_goal, guarded_cancel, guarded_goal, wall_status_heartbeat
from arm_commander.ros.convert import trajectory_to_msg
from arm_commander.ros.joint_states import JointStateMonitor
from arm_commander.ros.move_convert import request_from_goal
from arm_commander.validation.checks import short_text
from arm_commander.validation.ros.goal_owners import OrphanWatchdog, OwnerProbe, goal_owner

__all__ = ["MotionArbiter", "MoveActionServer", "result_msg", "send_result"]

S, C = GeneralCommanderStates, CommanderErrorCode
_PHASES = {MovePhase.PLANNING: MoveFeedback.PLANNING, MovePhase.EXECUTING: MoveFeedback.EXECUTING}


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
    msg.plan_id = result.plan_id
    if result.trajectory_end is not None:
        msg.trajectory_end = [float(v) for v in result.trajectory_end]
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


class MoveActionServer:
    """The ``move`` action of the node (see the module docstring)."""

    def __init__(self, name: str, group: MoveGroup, state: JointStateMonitor, executor: TrajectoryExecutor,
                 arbiter: MotionArbiter, *, state_sync_timeout: float = 5.0, rest_velocity: float = 1e-3,
                 rest_timeout: float = 5.0, on_goal_end: Optional[Callable[[str], None]] = None,
                 plan_ahead: bool = True):
        self.group = group
        self.state = state
        self.executor = executor
        self.arbiter = arbiter
        self.sync = StateSync(state.buffer, state.topic, sync_timeout=state_sync_timeout,
                              rest_velocity=rest_velocity, rest_timeout=rest_timeout)
        self.context = MoveContext(group, executor, self.sync, plans=PlanStore() if plan_ahead else None)
        self._on_goal_end = on_goal_end
        #: a RosClockWatch (set by the node): polled when a goal arrives
        self.clock_watch = None
        self._runs: Dict[str, MoveRun] = {}
        self._lock = threading.Lock()
        self.server = actionlib.ActionServer(name, MoveAction, self._on_goal, self._on_cancel, auto_start=False)
        self.server.start()
        self.owners = OrphanWatchdog(OwnerProbe(self.server.status_pub), self._cancel_orphan, name="commander: move")
        wall_status_heartbeat(self.server)  # clients watch it; actionlib's stops with the sim clock

    def _result(self, state, code, message: str) -> MoveResult:
        s = self.state.latest()
        return MoveResult(state, code, message, final_positions=None if s is None else tuple(s.position))

    def _error_result(self, reason: str) -> MoveResultMsg:
        """The result of a goal whose callback failed (guarded_goal)."""
        return result_msg(self._result(S.ERROR, C.INTERNAL, reason))

    # ------------------------------------------------------------------ callbacks (never block)
    @guarded_goal("commander: move", result_attr="_error_result")
    def _on_goal(self, handle: actionlib.ServerGoalHandle) -> None:
        goal_id = handle.get_goal_id().id
        try:
            request = request_from_goal(handle.get_goal())
        except ValueError as exc:  # TargetError for a malformed goal (other exceptions: guarded_goal)
            message = short_text(exc)
            rospy.logwarn(f"commander: move goal {goal_id} rejected: {message}")
            handle.set_rejected(result_msg(self._result(S.ABORTED, C.INVALID_INPUT, message)), message)
            return
        goal = handle.get_goal()
        if getattr(goal, "plan_only", False):   # no motion: it does not wait for the arbiter
            self._start(handle, goal_id, request, plan_only=True, start_state=list(goal.start_state) or None)
            return
        busy = self.arbiter.acquire(goal_id, request.description)
        if busy is not None:
            handle.set_rejected(result_msg(self._result(S.ERROR, C.NOT_READY, busy)), busy)
            return
        try:
            self._start(handle, goal_id, request)
        except BaseException:
            self._finished(goal_id)  # the arbiter must not stay taken by a goal that never ran
            raise

    def _start(self, handle: actionlib.ServerGoalHandle, goal_id: str, request, *, plan_only: bool = False,
               start_state=None) -> None:

        def feedback(phase: MovePhase, progress: float, text: str) -> None:
            end = run.trajectory_end if phase is MovePhase.EXECUTING and progress == 0.0 else None
            handle.publish_feedback(MoveFeedback(phase=_PHASES[phase], progress=progress, state=text,
                                                 trajectory_end=list(end or ())))

        if self.clock_watch is not None:
            self.clock_watch.poll()  # a ROS time that jumped back clears the old clock's joint states first
        # Robot (ROS) time of the goal's arrival: the plan starts from a joint state at least this new.
        run = MoveRun(self.context, request, rospy.get_time(), feedback, name=f"commander: move goal {goal_id}",
                      plan_only=plan_only, start_state=start_state)
        with self._lock:
            self._runs[goal_id] = run
        handle.set_accepted(f"planning {request.description}")
        self.owners.track(goal_id, goal_owner(handle))
        threading.Thread(target=self._run, args=(handle, goal_id, run), name=f"move-goal-{goal_id[-12:]}",
                         daemon=True).start()

    def _run(self, handle: actionlib.ServerGoalHandle, goal_id: str, run: MoveRun) -> None:
        try:
            try:
                outcome = run.run()
            finally:
                self._finished(goal_id, run.plan_only)  # before the result: the client's next goal must not be busy
            wanted = outcome.trajectory is not None and not handle.get_goal().omit_trajectory
            trajectory = trajectory_to_msg(outcome.trajectory) if wanted else None
            send_result(handle, outcome.result, trajectory, outcome.final_time)
            if run.plan_only and outcome.plan is not None:
                # The driver's message of a plan made ahead, built now (kept by trajectory_to_msg):
                # not when its move starts.
                trajectory_to_msg(outcome.plan.to_execute)
            # after the result: the client's next goal does not wait for a log line
            rospy.loginfo(f"commander: {'plan' if run.plan_only else 'move'} goal {goal_id}: "
                          f"{outcome.result.state.name}: {run.describe_timings()}")
        except Exception as exc:  # noqa: BLE001 - the goal ends ABORTED with the reason, never stays ACTIVE
            fail_goal(handle, "commander: move", exc, self._error_result)

    @guarded_cancel("commander: move")
    def _on_cancel(self, handle: actionlib.ServerGoalHandle) -> None:
        with self._lock:
            run = self._runs.get(handle.get_goal_id().id)
        if run is not None:
            run.cancel()

    def _cancel_orphan(self, goal_id: str, _reason: str) -> None:
        with self._lock:
            run = self._runs.get(goal_id)
        if run is not None:
            run.cancel()

    def _finished(self, goal_id: str, plan_only: bool = False) -> None:
        self.owners.forget(goal_id)
        with self._lock:
            self._runs.pop(goal_id, None)
        if plan_only:
            return
        self.arbiter.release(goal_id)
        if self._on_goal_end is not None:
            self._on_goal_end(goal_id)

    def cancel_all(self) -> None:
        with self._lock:
            runs = list(self._runs.values())
        for run in runs:
            run.cancel()

    def abort_all(self, reason: str) -> int:
        """Abort every move in flight with ``reason`` (ABORTED, EXECUTION_FAILED); how many."""
        with self._lock:
            runs = list(self._runs.values())
        for run in runs:
            run.abort(reason)
        return len(runs)
