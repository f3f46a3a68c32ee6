"""Servoing: a twist of the end-effector turned into a stream of short joint commands.

One :class:`ServoSession` per :class:`arm_commander.api.requests.ServoRequest`. Each cycle (``period`` of robot
time, driven by the arriving joint states) it

1. expresses the twist (given along the axes of the request's frame, re-read every cycle, so a
   twist in the end-effector's own frame turns with it) in the planning frame, scaled down to the
   speed caps;
2. maps it to joint velocities with the damped least-squares inverse of the link's Jacobian,
   scaled down uniformly to the joint velocity limits;
3. stops (ABORTED) when the smallest singular value of the Jacobian falls below the
   singularity threshold, when the configuration ``collision_lookahead`` seconds ahead is in
   collision (naming what), outside the joint limits or outside the workspace walls;
4. otherwise streams one point ``horizon`` seconds after the sample's robot time (the command's
   stamp), so the arm moves smoothly at the commanded speed whatever the loop's latency (up to
   the horizon) and stops by itself within the horizon if the stream ends.

The session ends SUCCEEDED after ``duration``; ABORTED on cancel, deadman (no twist update for
``deadman_timeout`` wall seconds when no duration is given), a stop condition or a robot stop
(protective / emergency stop, program stopped: the reason named). It always ends with an empty
command (brake to rest) and waits until the arm is at rest before reporting.

A core's ``prepare`` hook runs first in the session's thread (the commander node switches the
driver from its trajectory controller to its velocity controller there) and ``release`` last,
however the session ends (switching back), so the driver is never left servoing.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from arm_commander.api.handles import MoveHandle, MovePhase, MoveResult
from arm_commander.api.poses import parse_twist
from arm_commander.api.requests import ServoRequest
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates

__all__ = ["ServoSession", "ServoIO", "joint_rates"]

S, C = GeneralCommanderStates, CommanderErrorCode

#: Cycle of the servo loop [s of robot time].
PERIOD = 0.02
#: How far ahead each streamed point lies [s]; the arm stops within it if the stream stops.
HORIZON = 0.1
#: Damping of the least-squares inverse.
DAMPING = 0.02


def joint_rates(J: np.ndarray, xdot: np.ndarray) -> np.ndarray:
    """Joint velocities for the twist ``xdot`` (planning frame) by the damped least-squares inverse of ``J``."""
    return J.T @ np.linalg.solve(J @ J.T + (DAMPING ** 2) * np.eye(6), xdot)


class ServoIO:
    """What a session needs from its core (plain callables, so any core can provide them)."""

    def __init__(self, *, robot, joint_states, frame_pose: Callable[[str, np.ndarray], np.ndarray],
                 state_problem: Callable[[np.ndarray], Optional[str]],
                 stream: Callable[..., None],
                 wait_until_at_rest: Callable[[float], bool],
                 prepare: Callable[[], str] = lambda: "",
                 release: Callable[[], str] = lambda: "",
                 robot_stopped: Callable[[], str] = lambda: "") -> None:
        """Args:
            robot: RobotModel. joint_states: the core's JointStateBuffer.
            frame_pose(frame, q): pose of a frame in the planning frame at q.
            state_problem(q): why q must not be reached ("" / None if it may).
            stream(names, positions, velocities, t, start_time=None): stream one point t seconds
                after robot time start_time (None: after its arrival); None positions: an empty
                command (brake to rest).
            wait_until_at_rest(timeout): block until the arm is at rest.
            prepare(): make the robot ready to stream (bounded); why not ("" = ready).
            release(): undo prepare (bounded); why it failed ("" = done). Called once prepare ran.
            robot_stopped(): why the robot cannot move now ("" = it can).
        """
        self.robot = robot
        self.joint_states = joint_states
        self.frame_pose = frame_pose
        self.state_problem = state_problem
        self.stream = stream
        self.wait_until_at_rest = wait_until_at_rest
        self.prepare = prepare
        self.release = release
        self.robot_stopped = robot_stopped


class ServoSession:
    """Runs one servo request in its own thread; see the module docstring."""

    def __init__(self, handle: MoveHandle, request: ServoRequest, io: ServoIO) -> None:
        self.handle = handle
        self.request = request
        self.io = io
        self._lock = threading.Lock()
        self._twist = np.asarray(request.twist, dtype=float)
        self._last_update = time.monotonic()
        self._stop = threading.Event()
        self._prepared = False
        self._thread = threading.Thread(target=self._run, name=f"servo-{handle.request_id}", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def update_twist(self, twist: Sequence[float]) -> None:
        tw, _ = parse_twist(twist)
        with self._lock:
            self._twist = np.asarray(tw, dtype=float)
            self._last_update = time.monotonic()

    def cancel(self) -> None:
        self._stop.set()

    # -------------------------------------------------------------- loop
    def _run(self) -> None:
        req, io, robot = self.request, self.io, self.io.robot
        link = req.link or robot.end_effector_link
        start_sample = io.joint_states.latest()
        if start_sample is None:
            self._end(S.ERROR, C.NOT_READY, "servo: no joint state yet", moved=False)
            return
        stopped = io.robot_stopped()
        if stopped:
            self._end(S.ABORTED, C.EXECUTION_FAILED, f"servo aborted: {stopped}", moved=False)
            return
        refused = self._precheck(start_sample)
        if refused is not None:
            self._end(*refused, moved=False)
            return
        problem = io.prepare()
        if problem:
            self._end(S.ERROR, C.NOT_READY, f"servo: {problem}", moved=False)
            return
        self._prepared = True
        t_start = self._start_time(start_sample)
        last = t_start - PERIOD
        self.handle._set_phase(MovePhase.EXECUTING)
        moved = False
        names = robot.joint_names
        try:
            while True:
                if self._stop.is_set():
                    state, code, message = self._cancel_result()
                    self._brake_and_end(state, code, message, moved)
                    return
                sample = io.joint_states.wait_for_sample(last + PERIOD - 1e-6, 0.5)
                if sample is None:
                    continue
                last = sample.time
                stopped = io.robot_stopped()
                if stopped:
                    self._brake_and_end(S.ABORTED, C.EXECUTION_FAILED, f"servo aborted: {stopped}", moved)
                    return
                q = np.asarray(sample.position, dtype=float)
                twist, end = self._command_twist(sample, q, t_start)
                if end is not None:
                    self._brake_and_end(end[0], end[1], end[2], moved)
                    return
                qd, problem = self._joint_velocity(q, twist, link)
                if problem:
                    self._brake_and_end(S.ABORTED, C.COLLISION if "collision" in problem else C.UNREACHABLE,
                                        f"servo stopped: {problem}", moved)
                    return
                # The point is HORIZON after the *sample's* robot time (not after its arrival at
                # the driver): the command is anchored on that sample's position, so the loop's
                # latency (large in sim seconds at high real-time factors) does not shorten the
                # step and slow the arm down; the arm still stops within HORIZON if the stream ends.
                io.stream(names, q + qd * HORIZON, qd, HORIZON, sample.time)
                moved = moved or bool(np.any(qd != 0))
        except Exception as exc:  # never leave the arm streaming without a stop
            self._brake_and_end(S.ERROR, C.INTERNAL, f"servo failed: {type(exc).__name__}: {exc}", moved)

    def _start_time(self, start_sample) -> float:
        """Robot time the session's duration counts from: the newest joint state after prepare.
        The controller switch takes wall time, seconds of robot time at a high real-time factor
        (counted from before it, a 1 s servo could end before its first command)."""
        after = self.io.joint_states.latest()
        return start_sample.time if after is None else max(start_sample.time, after.time)

    # -------------------------------------------------------------- hooks (a tracking session overrides them)
    def _precheck(self, sample) -> Optional[Tuple[GeneralCommanderStates, CommanderErrorCode, str]]:
        """Why the session must not start at all (state, code, message), or None."""
        return None

    def _cancel_result(self) -> Tuple[GeneralCommanderStates, CommanderErrorCode, str]:
        return S.ABORTED, C.CANCELLED, "servo cancelled"

    def _command_twist(self, sample, q: np.ndarray, t_start: float
                       ) -> Tuple[np.ndarray, Optional[Tuple[GeneralCommanderStates, CommanderErrorCode, str]]]:
        """(twist of this cycle, None) or (anything, (state, code, message)) to end the session."""
        req = self.request
        if req.duration is not None and sample.time - t_start >= req.duration:
            return self._twist, (S.SUCCEEDED, C.SUCCESS, f"servoed for {req.duration:g} s")
        with self._lock:
            twist = self._twist.copy()
            idle = time.monotonic() - self._last_update
        if req.duration is None and idle > req.deadman_timeout:
            return twist, (S.ABORTED, C.TIMEOUT, f"servo deadman: no twist update for "
                           f"{idle:.2f} s (deadman_timeout {req.deadman_timeout} s)")
        return twist, None

    def _joint_velocity(self, q: np.ndarray, twist: np.ndarray, link: str):
        req, io, robot = self.request, self.io, self.io.robot
        R = np.eye(3) if req.frame is None else io.frame_pose(req.frame, q)[:3, :3]
        v, w = R @ twist[:3], R @ twist[3:]
        nv, nw = float(np.linalg.norm(v)), float(np.linalg.norm(w))
        scale = min(1.0, req.max_linear_speed / nv if nv > 0 else 1.0, req.max_angular_speed / nw if nw > 0 else 1.0)
        xdot = np.concatenate((v, w)) * scale
        J = robot.jacobian(q, link)
        sigma = np.linalg.svd(J, compute_uv=False)
        if sigma[-1] < req.singularity_threshold:
            return None, (f"near a singularity (smallest singular value of the Jacobian of {link} "
                          f"{sigma[-1]:.4f} < {req.singularity_threshold})")
        qd = joint_rates(J, xdot)
        ratio = float(np.max(np.abs(qd) / (0.9 * robot.velocity_limits)))
        if ratio > 1.0:
            qd = qd / ratio
        ahead = q + qd * req.collision_lookahead
        bad = [f"{n}={a:.4f}" for n, a, lo, hi in zip(robot.joint_names, ahead, robot.lower, robot.upper, strict=False)
               if not lo <= a <= hi]
        if bad:
            return None, "joint limit ahead: " + ", ".join(bad)
        problem = io.state_problem(ahead)
        if problem:
            return None, f"{problem} {req.collision_lookahead:g} s ahead"
        return qd, ""

    def _brake_and_end(self, state, code, message: str, moved: bool) -> None:
        self.handle._set_phase(MovePhase.STOPPING)
        try:
            self.io.stream(self.io.robot.joint_names, None, None, 0.0)
        finally:
            rest = self.io.wait_until_at_rest(10.0)
            if not rest:
                message += "; the arm did not come to rest within 10 s"
            self._end(state, code, message, moved)

    def _end(self, state, code, message: str, moved: bool) -> None:
        if self._prepared:
            self._prepared = False
            problem = self.io.release()
            if problem:
                message += f"; {problem}"
                if state is S.SUCCEEDED:
                    state, code = S.ERROR, C.EXECUTION_FAILED
        s = self.io.joint_states.latest()
        self.handle._finish(MoveResult(state, code, message, 0.0, 0.0, moved,
                                       None if s is None else tuple(s.position)))
