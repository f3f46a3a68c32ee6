"""The motion half of the ROS core: moves and servo sessions (and tracking moves, client_track) as
goals of the commander node's ``move`` / ``servo`` (``track``) actions (actionlib ActionClient),
one MoveHandle per goal.

Every move has its own goal handle and its result comes from that handle only (matched by goal
id), so another client's goals never end or change this core's moves. A move's handle ends once
this process's joint state is as new as the node's final one, so what the caller reads right
after a move is the state the move ended in. A watchdog ends the moves of a node that has gone
away (their result can never arrive).
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Dict, Optional, Tuple

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from arm_commander_pkg.msg import MoveAction, MoveFeedback, ServoAction, ServoTwist
from std_msgs.msg import String

from arm_commander.api.core import JointStateBuffer, MoveHandle, MovePhase, MoveResult
from arm_commander.api.poses import TargetError, parse_twist
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.ros.action_util import StatusHeartbeat, action_server_connected, wait_for_action_server
from arm_commander.ros.track_convert import feedback_from_msg
from arm_commander.validation.checks import finite_vector

__all__ = ["MotionClient", "plan_only_goal", "trajectory_omitted"]

S, C = GeneralCommanderStates, CommanderErrorCode


class _Goal:
    """The client side of one goal: its actionlib handle once sent, and a cancel that may come
    before it is (then it is cancelled right after sending)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.gh: Any = None
        self.cancelled = False

    def cancel(self) -> None:
        with self.lock:
            self.cancelled = True
            gh = self.gh
        if gh is not None:
            gh.cancel()


class MotionClient:
    """The move and servo action clients of a RosCore (see the module docstring)."""

    def __init__(self, names: Dict[str, str], ns: str, joint_states: JointStateBuffer, *,
                 state_sync_timeout: float, lost_node_timeout: float, core_id: str) -> None:
        self.ns = ns
        self.joint_states = joint_states
        self.state_sync_timeout = state_sync_timeout
        self.lost_node_timeout = lost_node_timeout
        self.core_id = core_id
        self._move_client = actionlib.ActionClient(names["move"], MoveAction)
        self._servo_client = actionlib.ActionClient(names["servo"], ServoAction)
        self._twist_pub = rospy.Publisher(names["servo_twist"], ServoTwist, queue_size=10)
        self._lock = threading.Lock()
        self._handles: Dict[str, Tuple[MoveHandle, Any]] = {}
        self._closed = False
        self._move_name = names["move"]
        # The node's status heartbeat (wall time): a killed node disconnects at once, a hung one
        # stops beating; either ends the moves in flight (their result can never arrive).
        self._heartbeat = StatusHeartbeat(self._move_client, names["move"], timeout=lost_node_timeout)
        self._watchdog: Optional[threading.Thread] = None
        # The node's ~status (latched): "READY", or "ERROR: <why>" while it refuses moves (its
        # driver not connected yet, or gone); None until the first message.
        self.node_status: Optional[str] = None
        self._status_sub = rospy.Subscriber(names["status"], String, self._on_status, queue_size=2)

    def connect(self, deadline: float) -> bool:
        """Wait (until the wall-clock ``deadline``) for the move action (and, as long, the servo
        action); start the watchdog. False when the move action is not there."""
        if not wait_for_action_server(self._move_client, max(0.1, deadline - time.monotonic())):
            return False
        wait_for_action_server(self._servo_client, max(0.1, deadline - time.monotonic()))
        self._watchdog = threading.Thread(target=self._watch_moves, name=f"{self.core_id}-watchdog", daemon=True)
        self._watchdog.start()
        return True

    def connected(self) -> bool:
        return action_server_connected(self._move_client)

    def _on_status(self, msg: String) -> None:
        self.node_status = msg.data

    def node_accepts_moves(self) -> bool:
        """The node's ~status says READY (a node starting up says ERROR until its driver's
        trajectory action is connected, and refuses moves NOT_READY meanwhile)."""
        return self.node_status == "READY"

    def shutdown(self, timeout: float) -> None:
        """Cancel every move of this core and wait (at most ``timeout`` s) for their ends."""
        self._closed = True
        with self._lock:
            handles = [h for h, _ in self._handles.values()]
        for h in handles:
            h.cancel()
        deadline = time.monotonic() + timeout
        for h in handles:
            h.wait(max(0.0, deadline - time.monotonic()))
        self._twist_pub.unregister()
        self._status_sub.unregister()

    # ------------------------------------------------------------------ goals
    def start(self, rid: str, request: Any, request_type: type, to_goal: Callable[[Any], Any],
              servo: bool = False) -> MoveHandle:
        """A handle for ``request`` sent as a goal (``to_goal``: request -> goal message); a bad
        request or a missing node ends the handle at once (nothing is sent)."""
        goal_state = _Goal()
        handle = MoveHandle(rid, request, cancel_fn=goal_state.cancel,
                            twist_fn=(lambda values: self._twist(rid, goal_state, values)) if servo else None)
        try:
            if not isinstance(request, request_type):
                raise TargetError(f"{'servo' if servo else 'execute'}: expected a {request_type.__name__}, "
                                  f"got {type(request).__name__}")
            goal = to_goal(request.validated())
        except (TargetError, ValueError) as exc:
            handle._finish(self._result(S.ABORTED, C.INVALID_INPUT, str(exc)))
            return handle
        client = self._servo_client if servo else self._move_client
        if self._closed or not action_server_connected(client):
            handle._finish(self._result(S.ERROR, C.NOT_READY,
                                        f"the commander node's action at {self.ns} is not available"))
            return handle
        handle._set_phase(MovePhase.EXECUTING if servo else MovePhase.PLANNING)
        self._send(rid, handle, goal_state, client, goal)
        return handle

    def _send(self, rid: str, handle: MoveHandle, goal_state: _Goal, client, goal) -> None:
        def on_transition(gh) -> None:
            # DONE = the result has arrived (a terminal status alone may precede it).
            if gh.get_comm_state() == actionlib.CommState.DONE:
                self._finish(rid, handle, gh)

        with goal_state.lock:
            gh = client.send_goal(goal, transition_cb=on_transition,
                                  feedback_cb=lambda _gh, feedback: _on_feedback(handle, feedback))
            goal_state.gh = gh
            cancelled = goal_state.cancelled
        with self._lock:
            self._handles[rid] = (handle, gh)
        if cancelled:
            gh.cancel()
        if gh.get_comm_state() == actionlib.CommState.DONE:  # the result may have arrived before registration
            self._finish(rid, handle, gh)

    def _twist(self, rid: str, goal_state: _Goal, values) -> None:
        tw, _ = parse_twist(values)
        with goal_state.lock:
            gh = goal_state.gh
        if gh is None:
            raise ValueError(f"servo {rid}: not started")
        self._twist_pub.publish(ServoTwist(goal_id=gh.comm_state_machine.action_goal.goal_id.id,
                                           twist=[float(v) for v in tw]))

    # ------------------------------------------------------------------ results
    def _result(self, state, code, message: str, moved: bool = False, planning_time: float = 0.0,
                execution_time: float = 0.0, final=None, plan_id: str = "", end=None) -> MoveResult:
        if final is None:
            s = self.joint_states.latest()
            final = None if s is None else tuple(s.position)
        return MoveResult(state, code, message, planning_time, execution_time, moved, final, plan_id=plan_id,
                          trajectory_end=end)

    def _finish(self, rid: str, handle: MoveHandle, gh) -> None:
        """Turn the terminal status and result of goal ``gh`` into the handle's MoveResult, once
        this core's joint state is as new as the node's final one. Runs off the actionlib thread."""
        with self._lock:
            if self._handles.pop(rid, None) is None and handle.done():
                return
        result = gh.get_result()
        final_time = float(getattr(result, "final_time", 0.0) or 0.0) if result is not None else 0.0

        def finish() -> None:
            if final_time > 0.0:
                if self.joint_states.wait_for_sample(final_time - 1e-6, self.state_sync_timeout) is None:
                    latest = self.joint_states.latest()
                    rospy.logwarn(f"RosCore: joint state still at t = {latest.time if latest else None} "
                                  f"after the move ended at t = {final_time:.3f}")
            move_result = self._move_result(gh, result)
            if getattr(gh.comm_state_machine.action_goal.goal, "plan_only", False) and move_result.trajectory_end:
                handle._set_trajectory_end(move_result.trajectory_end)   # where the stored plan ends
            handle._finish(move_result)

        threading.Thread(target=finish, name=f"{rid}-finish", daemon=True).start()

    def _move_result(self, gh, result) -> MoveResult:
        status = gh.get_goal_status()
        text = gh.get_goal_status_text()
        if result is not None and result.state in ("SUCCEEDED", "ABORTED", "ERROR"):
            return self._result(S[result.state], C(int(result.error_code)), result.message, bool(result.moved),
                                float(getattr(result, "planning_time", 0.0)),
                                float(getattr(result, "execution_time", 0.0)),
                                tuple(result.final_joint_positions) or None, getattr(result, "plan_id", ""),
                                tuple(getattr(result, "trajectory_end", ())) or None)
        if status == GoalStatus.RECALLED:
            return self._result(S.ABORTED, C.CANCELLED, "cancelled before the node started it")
        if status == GoalStatus.REJECTED:
            return self._result(S.ABORTED, C.INVALID_INPUT, text or "rejected by the commander node")
        return self._result(S.ABORTED, C.INTERNAL,
                            f"the commander node ended the goal (status {status}) without a result: {text}")

    def _watch_moves(self) -> None:
        """End moves whose node has gone away (their result can never arrive): the move action
        disconnected, or its status heartbeat silent for ``lost_node_timeout`` wall seconds."""
        unacked_since: Dict[str, float] = {}
        while not self._closed and not rospy.is_shutdown():
            time.sleep(0.1)
            with self._lock:
                active = list(self._handles.items())
            now = time.monotonic()
            for rid in [r for r in unacked_since if r not in self._handles]:
                unacked_since.pop(rid, None)
            problem = self._heartbeat.problem()
            if not active or not problem:
                continue
            for rid, (handle, gh) in active:
                # A goal the node has not acknowledged yet may have been sent while the client
                # was (re)connecting to a restarted node: give it lost_node_timeout to show up.
                if gh is not None and gh.get_comm_state() == actionlib.CommState.WAITING_FOR_GOAL_ACK \
                        and now - unacked_since.setdefault(rid, now) < self.lost_node_timeout:
                    continue
                with self._lock:
                    self._handles.pop(rid, None)
                handle._finish(self._result(S.ABORTED, C.EXECUTION_FAILED,
                                            f"lost the commander node {self.ns}: {problem}"))


def trajectory_omitted(to_goal: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """``to_goal`` (request -> Move goal) for a goal whose result leaves its trajectory out: a
    core reads the outcome, final state and plan id of a result, never its points, and a
    trajectory of a few hundred points costs milliseconds to receive on every move."""
    def convert(request: Any) -> Any:
        goal = to_goal(request)
        goal.omit_trajectory = True
        return goal
    return convert


def plan_only_goal(to_goal: Callable[[Any], Any], start_state) -> Callable[[Any], Any]:
    """``to_goal`` (request -> Move goal) for a plan_only goal from ``start_state`` (None: the
    measured state); a start state that is not a list of finite numbers raises naming it."""
    def convert(request: Any) -> Any:
        goal = to_goal(request)
        goal.plan_only = True
        if start_state is not None:
            goal.start_state = [float(v) for v in finite_vector(start_state, None, "start_state", error=TargetError)]
        return goal
    return convert


def _on_feedback(handle: MoveHandle, feedback) -> None:
    """The handle's phase from the node's feedback (move: an int phase; servo, track: a phase
    name), and a tracking move's TrackFeedback."""
    tracking = feedback_from_msg(feedback)
    if tracking is not None and hasattr(handle, "_set_feedback"):
        handle._set_feedback(tracking)
    phase = getattr(feedback, "phase", None)
    if isinstance(phase, str):
        handle._set_phase(MovePhase.STOPPING if phase == "STOPPING" else MovePhase.EXECUTING)
    elif phase == MoveFeedback.EXECUTING:
        end = getattr(feedback, "trajectory_end", ())
        if end:   # the first EXECUTING feedback: where the trajectory ends (for planning ahead)
            handle._set_trajectory_end(end)
        handle._set_phase(MovePhase.EXECUTING)
    elif phase == MoveFeedback.PLANNING:
        handle._set_phase(MovePhase.PLANNING)
