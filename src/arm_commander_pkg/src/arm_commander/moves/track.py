"""Tracking sessions: a servo session that holds the end-effector at a pose in a moving frame.

Each cycle (the servo loop of :mod:`~.servo`, one joint state each) a :class:`TrackSession`

1. resolves the target (the relative pose in the request's frame, the frame extrapolated to the
   joint state's robot time, :mod:`~.frame_motion`): the frame removed, or its newest pose older
   than ``stale_after``, ends it ABORTED (UNKNOWN_NAME, "target frame 'obj_3' stale for 0.62 s");
2. takes the target's own twist (finite difference of its pose over FEED_FORWARD_DT) as the
   feed-forward: a target faster than TRACKABLE_FRACTION of the speed caps, or needing joint
   speeds beyond that fraction of their limits, ends it (INVALID_INPUT: the arm cannot track it);
3. every REACH_PERIOD, checks the target ``lookahead`` seconds ahead: within the arm's reach,
   inside the workspace walls, with an IK solution (else UNREACHABLE, naming which);
4. commands feed-forward + ``gain`` x pose error (the feedback part capped to what the speed caps
   leave), which the servo machinery turns into joint velocities with its own stop conditions
   (singularity, joint limit or collision ahead, robot stops);
5. reports :class:`~arm_commander.api.tracking.TrackFeedback` on the handle: converged once both
   errors stayed within the tolerances for ``settle_time``.

The same checks (1-3) run before anything moves, so a goal that cannot be tracked is refused at
once with the reason. A cancel (the caller's stop) ends it SUCCEEDED when it had converged, else
ABORTED/CANCELLED. ``timeout``: ABORTED/TIMEOUT when not converged within it.
"""
from __future__ import annotations

import threading
from typing import Dict, Optional, Tuple

import numpy as np

from arm_commander.api.handles import MoveResult
from arm_commander.api.poses import TargetError
from arm_commander.api.requests import ServoRequest
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.api.tracking import TRACKABLE_FRACTION, TrackFeedback, TrackHandle, TrackRequest
from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import check_transform
from arm_commander.moves.servo import ServoIO, ServoSession, joint_rates
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.kinematics import solve_ik
from arm_commander.planning.state_checker import reach_sphere

__all__ = ["TrackSession", "TrackTarget", "start_tracking"]

S, C = GeneralCommanderStates, CommanderErrorCode
End = Tuple[GeneralCommanderStates, CommanderErrorCode, str]

#: Time step of the target's finite-difference twist [s].
FEED_FORWARD_DT = 0.05
#: How often the target ahead is checked for reach, walls and IK [s of robot time].
REACH_PERIOD = 0.1


class TrackTarget:
    """The target of one tracking request over a move group's frames (thread-safe via its lock)."""

    def __init__(self, group, request: TrackRequest, link: str) -> None:
        self.group = group
        self.request = request
        self.link = link
        self.frame = request.reference_frame
        self.centre, self.radius, self.joint = reach_sphere(group.robot, link)

    def check_frame(self) -> Optional[End]:
        """Why the reference frame cannot be tracked at all (unknown, moves with the arm), or None."""
        kind = self.group.frames.kind(self.frame)
        if kind is None:
            return S.ABORTED, C.UNKNOWN_NAME, f"track_pose: unknown frame {self.frame!r}"
        if kind in ("robot", "attached") and self.frame != self.group.planning_frame:
            return S.ABORTED, C.INVALID_INPUT, (f"track_pose: frame {self.frame!r} moves with the arm; "
                                                "track a pose in a frame of the world")
        return None

    def lost(self, now: float) -> Optional[End]:
        """The target frame disappeared or is stale at robot time ``now`` (None: it is fine)."""
        with self.group.locked():
            frames = self.group.frames
            if not frames.has(self.frame):
                return S.ABORTED, C.UNKNOWN_NAME, f"target frame {self.frame!r} disappeared (removed)"
            moving = frames.moving_ancestor(self.frame) if frames.kind(self.frame) == "custom" else None
            if moving is None:
                return None
            age = now - frames.motion(moving).stamp
        if age > self.request.stale_after:
            via = "" if moving == self.frame else f" (its moving parent {moving!r})"
            return S.ABORTED, C.UNKNOWN_NAME, (f"target frame {self.frame!r} stale for {age:.2f} s{via}: no update "
                                               f"within stale_after {self.request.stale_after:g} s")
        return None

    def pose(self, relative: np.ndarray, q, at: float) -> np.ndarray:
        """The target (4x4, planning frame) at robot time ``at``."""
        with self.group.locked():
            return self.group.frames.pose(self.frame, q, at) @ relative

    def twist(self, relative: np.ndarray, q, at: float) -> Tuple[np.ndarray, np.ndarray]:
        """(target pose now, its twist [v, w] in the planning frame)."""
        T0 = self.pose(relative, q, at)
        T1 = self.pose(relative, q, at + FEED_FORWARD_DT)
        v = (T1[:3, 3] - T0[:3, 3]) / FEED_FORWARD_DT
        w = tf.rotation_vector(T1[:3, :3] @ T0[:3, :3].T) / FEED_FORWARD_DT
        return T0, np.concatenate((v, w))

    def too_fast(self, twist: np.ndarray, q) -> Optional[End]:
        """Why the arm cannot follow a target moving with ``twist`` from ``q`` (None: it can)."""
        r = self.request
        speed, turn = float(np.linalg.norm(twist[:3])), float(np.linalg.norm(twist[3:]))
        lin, ang = TRACKABLE_FRACTION * r.max_linear_speed, TRACKABLE_FRACTION * r.max_angular_speed
        pct = f"{TRACKABLE_FRACTION:.0%}"
        if speed > lin:
            return S.ABORTED, C.INVALID_INPUT, (f"target frame {self.frame!r} moves at {speed:.3f} m/s, faster than "
                                                f"the arm can track ({lin:.3f} m/s: {pct} of max_linear_speed "
                                                f"{r.max_linear_speed:g} m/s)")
        if turn > ang:
            return S.ABORTED, C.INVALID_INPUT, (f"target frame {self.frame!r} turns at {turn:.3f} rad/s, faster than "
                                                f"the arm can track ({ang:.3f} rad/s: {pct} of max_angular_speed "
                                                f"{r.max_angular_speed:g} rad/s)")
        robot = self.group.robot
        qd = joint_rates(robot.jacobian(q, self.link), twist)
        ratio = np.abs(qd) / (TRACKABLE_FRACTION * 0.9 * robot.velocity_limits)
        worst = int(np.argmax(ratio))
        if ratio[worst] > 1.0:
            return S.ABORTED, C.INVALID_INPUT, (
                f"target frame {self.frame!r} ({speed:.3f} m/s) needs {robot.joint_names[worst]} at "
                f"{abs(qd[worst]):.2f} rad/s, more than the arm can track ({pct} of 0.9 x its limit "
                f"{robot.velocity_limits[worst]:.2f} rad/s)")
        return None

    def unreachable(self, T: np.ndarray, q, ahead: float) -> Optional[End]:
        """Why the target ``T`` (``ahead`` s from now) cannot be reached (None: it can)."""
        p = T[:3, 3]
        when = f"{ahead:g} s ahead" if ahead > 0 else "now"
        where = f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f})"
        distance = float(np.linalg.norm(p - self.centre))
        if distance > self.radius:
            return S.ABORTED, C.UNREACHABLE, (f"the target leaves the reachable workspace: {where} {when} is "
                                              f"{distance:.3f} m from {self.joint}, beyond the arm's reach of "
                                              f"{self.radius:.3f} m")
        walls = self.group.workspace_walls()
        if walls is not None and not (np.all(p >= np.asarray(walls[0])) and np.all(p <= np.asarray(walls[1]))):
            return S.ABORTED, C.UNREACHABLE, (f"the target leaves the reachable workspace: {where} {when} is outside "
                                              f"the workspace walls {list(walls[0])} .. {list(walls[1])}")
        result = solve_ik(self.group.robot, T, self.link, seed=np.asarray(q, dtype=float))
        if not result.success:
            return S.ABORTED, C.UNREACHABLE, (f"the target leaves the reachable workspace: no IK solution for "
                                              f"{where} {when} ({result.message})")
        return None


class TrackSession(ServoSession):
    """One tracking request in its own thread (see the module docstring)."""

    def __init__(self, handle: TrackHandle, request: TrackRequest, io: ServoIO, group) -> None:
        link = request.link or group.end_effector_link
        servo = ServoRequest((0.0,) * 6, frame=None, link=link, duration=None,
                             max_linear_speed=request.max_linear_speed, max_angular_speed=request.max_angular_speed,
                             singularity_threshold=request.singularity_threshold,
                             collision_lookahead=request.collision_lookahead, description=request.description)
        super().__init__(handle, servo, io)
        self.track = request
        self.target = TrackTarget(group, request, link)
        self._relative = check_transform(request.pose, "track_pose pose", error=InvalidInputError)
        self._target_lock = threading.Lock()
        self._within_since: Optional[float] = None
        self._version = 0           # of the relative target: a cycle on an older one reports nothing
        self._ever = False
        self._next_reach = -np.inf
        self._last_errors = (float("nan"), float("nan"))

    def update_target(self, pose) -> None:
        """A new relative target (4x4 in the request's frame): not converged until it is reached."""
        T = check_transform(pose, "track_update pose", error=InvalidInputError)
        with self._target_lock:
            self._relative = T
            self._version += 1
            self._within_since = None
            fb = self.handle._feedback  # type: ignore[attr-defined]
            self.handle._set_feedback(TrackFeedback(False, fb.ever_converged, fb.position_error,  # type: ignore[attr-defined]
                                                    fb.orientation_error, fb.target_speed, fb.time, self._version))

    # -------------------------------------------------------------- hooks of ServoSession
    def _precheck(self, sample) -> Optional[End]:
        bad = self.target.check_frame() or self.target.lost(sample.time)
        if bad is not None:
            return bad
        q = np.asarray(sample.position, dtype=float)
        try:
            T, twist = self.target.twist(self._relative, q, sample.time)
            ahead = self.target.pose(self._relative, q, sample.time + self.track.lookahead)
        except ValueError as exc:   # a parent of the frame is gone
            return S.ABORTED, C.UNKNOWN_NAME, f"target frame {self.track.reference_frame!r}: {exc}"
        return (self.target.too_fast(twist, q) or self.target.unreachable(T, q, 0.0)
                or self.target.unreachable(ahead, q, self.track.lookahead))

    def _cancel_result(self) -> End:
        p, r = self._last_errors
        if self._ever:
            return S.SUCCEEDED, C.SUCCESS, (f"tracking stopped by the caller after converging (errors now "
                                            f"{p * 1000:.1f} mm, {r:.3f} rad)")
        return S.ABORTED, C.CANCELLED, "tracking stopped by the caller before it converged"

    def _command_twist(self, sample, q: np.ndarray, t_start: float):
        now, r = sample.time, self.track
        zero = np.zeros(6)
        lost = self.target.lost(now)
        if lost is not None:
            return zero, lost
        with self._target_lock:
            relative, version = self._relative, self._version
        try:
            T, ff = self.target.twist(relative, q, now)
        except ValueError as exc:
            return zero, (S.ABORTED, C.UNKNOWN_NAME, f"target frame {r.reference_frame!r} disappeared: {exc}")
        fast = self.target.too_fast(ff, q)
        if fast is not None:
            return zero, fast
        if now >= self._next_reach:
            self._next_reach = now + REACH_PERIOD
            far = self.target.unreachable(self.target.pose(relative, q, now + r.lookahead), q, r.lookahead)
            if far is not None:
                return zero, far
        E = self.io.robot.frame_pose(q, self.target.link)
        e_p = T[:3, 3] - E[:3, 3]
        e_r = tf.rotation_vector(T[:3, :3] @ E[:3, :3].T)
        self._converge(version, now, float(np.linalg.norm(e_p)), float(np.linalg.norm(e_r)),
                       float(np.linalg.norm(ff[:3])))
        if r.timeout is not None and not self._ever and now - t_start > r.timeout:
            return zero, (S.ABORTED, C.TIMEOUT, f"tracking did not converge within timeout {r.timeout:g} s "
                          f"(errors {self._last_errors[0] * 1000:.1f} mm, {self._last_errors[1]:.3f} rad)")
        v = ff[:3] + _capped(r.gain * e_p, r.max_linear_speed - float(np.linalg.norm(ff[:3])))
        w = ff[3:] + _capped(r.gain * e_r, r.max_angular_speed - float(np.linalg.norm(ff[3:])))
        return np.concatenate((v, w)), None

    def _converge(self, version: int, now: float, position_error: float, orientation_error: float,
                  speed: float) -> None:
        r = self.track
        with self._target_lock:
            if version != self._version:
                return
            if position_error <= r.position_tolerance and orientation_error <= r.orientation_tolerance:
                if self._within_since is None:
                    self._within_since = now
            else:
                self._within_since = None
            converged = self._within_since is not None and now - self._within_since >= r.settle_time
            self._ever = self._ever or converged
            self._last_errors = (position_error, orientation_error)
            self.handle._set_feedback(TrackFeedback(converged, self._ever, position_error,  # type: ignore[attr-defined]
                                                    orientation_error, speed, now, version))


def _capped(v: np.ndarray, limit: float) -> np.ndarray:
    """``v`` scaled down to norm ``limit`` (>= 0)."""
    n, limit = float(np.linalg.norm(v)), max(0.0, float(limit))
    return v if n <= limit or n == 0.0 else v * (limit / n)


def start_tracking(request_id: str, request: TrackRequest, group, io: ServoIO,
                   on_session=None) -> TrackHandle:
    """A running TrackSession for ``request`` over ``group`` (a MoveGroup) and ``io``; its handle.
    A malformed request (or an unknown link) ends the handle at once, nothing moves.
    ``on_session(session)`` runs before the session starts (a node registers it there)."""
    holder: Dict[str, TrackSession] = {}
    handle = TrackHandle(request_id, request, cancel_fn=lambda: holder["session"].cancel(),
                         target_fn=lambda T: holder["session"].update_target(T))
    try:
        if not isinstance(request, TrackRequest):
            raise TargetError(f"track: expected a TrackRequest, got {type(request).__name__}")
        request.validated()
        link = request.link or group.end_effector_link
        if link not in group.robot.link_names:
            handle._finish(MoveResult(S.ABORTED, C.UNKNOWN_NAME, f"track_pose: unknown link {link!r}"))
            return handle
        session = TrackSession(handle, request, io, group)
    except (TargetError, ValueError) as exc:
        handle._finish(MoveResult(S.ABORTED, C.INVALID_INPUT, str(exc)))
        return handle
    holder["session"] = session
    if on_session is not None:
        on_session(session)
    session.start()
    return handle
