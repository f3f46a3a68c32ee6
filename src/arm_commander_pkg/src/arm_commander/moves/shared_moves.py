"""The move pipeline's side of a shared workspace (ROS-free): the other arms as obstacles before
planning, a reservation of the planned motion after it, a bounded wait and re-plan when another
arm is in the way, a moving zone reserved around a velocity-streamed motion (`StreamZone`), and
the arm's state fed continuously.

The workspace is anything with :class:`~arm_commander.planning.shared_workspace.SharedWorkspace`'s
interface: the in-process object itself, or the ROS client of the ``workspace_arbiter`` node
(:mod:`arm_commander.ros.workspace_client`), so the pipeline code is the same for both cores.
"""
from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence, Tuple

import numpy as np

from arm_commander.api.joint_states import JointStateSample
from arm_commander.api.states import CommanderErrorCode
from arm_commander.moves.backends import CancelToken
from arm_commander.moves.resolve import MoveError
from arm_commander.moves.servo import ServoIO
from arm_commander.planning.shared_workspace import WorkspaceConflict
from arm_commander.validation.checks import check_name, finite_float

__all__ = ["WorkspaceGate", "StreamZone", "StateFeed", "zoned_io", "CLOCK_STALL_TIMEOUT"]

C = CommanderErrorCode
_log = logging.getLogger(__name__)

#: [wall s] a wait for another arm ends when the robot clock has not advanced for this long.
CLOCK_STALL_TIMEOUT = 10.0


@dataclass
class WorkspaceGate:
    """One arm's access to a shared workspace, used by :class:`~.pipeline.MoveRun`.

    wait_timeout: how long a blocked move waits for the other arm [robot s] before it fails
    naming it. poll: the wall period of the wait loop's checks (cancel, clock) [s].
    """

    workspace: Any
    arm: str
    wait_timeout: float = 60.0
    poll: float = 0.25
    sphere_model: Any = None    # the arm's SphereModel: its stream zones are grown spheres, not sweeps

    def __post_init__(self) -> None:
        check_name(self.arm, "arm_name")
        self.wait_timeout = finite_float(self.wait_timeout, "workspace wait timeout", non_negative=True)
        self.poll = finite_float(self.poll, "workspace poll", positive=True)

    def plan_and_reserve(self, plan: Callable[[Sequence[Any]], Any], token: CancelToken,
                         robot_time: Callable[[], float]) -> Tuple[Any, Optional[str]]:
        """``plan(obstacles)`` (a MovePlan, or MoveError) with the other arms as obstacles, its
        trajectory reserved: (plan, reservation id; None for an empty motion). Blocked by another
        arm (a refused reservation, or a plan failing on its spheres), it waits for a change in
        the workspace and re-plans, up to ``wait_timeout`` robot seconds; then MoveError
        TIMEOUT naming the arm. A cancel ends the wait (MoveError CANCELLED)."""
        deadline = robot_time() + self.wait_timeout
        while True:
            since = self.workspace.version
            result = plan(self.workspace.obstacles_for(self.arm))
            blocked = self._try_reserve(result) if not isinstance(result, MoveError) else self._blocked_by(result)
            if not isinstance(blocked, tuple):
                return result, blocked
            self._wait(blocked, since, token, robot_time, deadline)

    def _try_reserve(self, plan) -> Any:
        if len(plan.trajectory) < 2:
            return None
        try:
            return self.workspace.reserve(self.arm, np.asarray(plan.trajectory.positions)).id
        except WorkspaceConflict as exc:
            return (exc.blocking_arm, str(exc))

    def _blocked_by(self, err: MoveError):
        other = None if err.code is C.CANCELLED else self.workspace.blocking_arm(err.message, self.arm)
        if other is None:
            raise err
        return (other, err.message)

    def _wait(self, blocked: Tuple[str, str], since: int, token: CancelToken,
              robot_time: Callable[[], float], deadline: float) -> None:
        other, why = blocked[0], blocked[1] if len(blocked[1]) <= 400 else blocked[1][:400] + " ..."
        _log.info("%s: waiting for arm %r: %s", self.arm, other, why)
        last_t, last_wall = robot_time(), time.monotonic()
        while True:
            if token.is_set():
                raise MoveError(C.CANCELLED, f"cancelled while waiting for arm {other!r}")
            now = robot_time()
            if now >= deadline:
                raise MoveError(C.TIMEOUT, f"blocked by arm {other!r} for {self.wait_timeout:g} s of robot time: {why}")
            if now > last_t:
                last_t, last_wall = now, time.monotonic()
            elif time.monotonic() - last_wall > CLOCK_STALL_TIMEOUT:
                raise MoveError(C.TIMEOUT, f"waiting for arm {other!r}: the robot clock stalled for "
                                f"{CLOCK_STALL_TIMEOUT:g} s ({why})")
            if self.workspace.wait_for_change(self.poll, since):
                return

    def release(self, reservation_id: Optional[str]) -> None:
        """Drop the move's reservation (never raises: a failed release is logged)."""
        if reservation_id is None:
            return
        try:
            self.workspace.release(self.arm, reservation_id)
        except Exception:
            _log.exception("%s: releasing reservation %s failed", self.arm, reservation_id)

    def stream_zone(self) -> "StreamZone":
        """A zone for one velocity-streamed session (servo, track) of this arm."""
        return StreamZone(self)


class StreamZone:
    """What a velocity-streamed motion (servo, track) reserves in a shared workspace.

    A streamed motion has no plan to reserve, so it reserves a *zone*: the arm's spheres where it
    is, each grown by the farthest any sphere moves when a joint turns ``span`` rad either way
    (with the gate's sphere model; without one, the sweep of the arm through that star of
    configurations, dearer to check). It
    is reserved before the stream starts (`begin`: refused, the session does not start, naming
    the other arm) and renewed around the arm as it moves (`check`, with each configuration the
    stream is about to reach, the servo's look-ahead); `end` releases it. While it holds, the
    other arms plan around it and cannot reserve into it. A renewal replaces the arm's
    reservation (one motion at a time), so a stream across the cell moves its zone along.

    A renewal never holds up the stream loop while the arm is still inside its zone: once the
    look-ahead leaves the zone's inner half, the renewal runs in a thread and the loop goes on;
    only a look-ahead outside the zone waits for it (bounded by ``wait``). A refused renewal ends
    the stream (the next `check` says why, naming the other arm).
    """

    def __init__(self, gate: WorkspaceGate, span: float = 0.2, wait: float = 5.0) -> None:
        self.gate = gate
        self.span = finite_float(span, "stream zone span", positive=True)
        self.wait = finite_float(wait, "stream zone wait", positive=True)
        self._lock = threading.Lock()
        self._centre: Optional[np.ndarray] = None
        self._id: Optional[str] = None
        self._failed = ""
        self._ended = False
        self._renewal: Optional[threading.Thread] = None

    def _star(self, q: np.ndarray) -> np.ndarray:
        steps = [q]
        for i in range(len(q)):
            for sign in (1.0, -1.0):
                corner = q.copy()
                corner[i] += sign * self.span
                steps += [corner, q]
        return np.array(steps)

    def _margin(self, q: np.ndarray) -> float:
        """How far any sphere of the arm moves over the star around ``q`` [m]."""
        model = self.gate.sphere_model
        moved = model.centres_many(self._star(q)) - model.centres(q)[None, :, :]
        return float(np.linalg.norm(moved, axis=2).max())

    def _reserve(self, q: np.ndarray) -> str:
        """Reserve around ``q`` (in any thread); why not ("")."""
        workspace, arm = self.gate.workspace, self.gate.arm
        try:
            if self.gate.sphere_model is not None:
                reservation_id = workspace.reserve(arm, q[None, :], margin=self._margin(q)).id
            else:
                reservation_id = workspace.reserve(arm, self._star(q)).id
        except WorkspaceConflict as exc:
            why = f"blocked by arm {exc.blocking_arm!r}: {exc}"
        except Exception as exc:  # the arbiter gone or slow: the stream must not go on unguarded
            why = f"the shared workspace did not answer: {type(exc).__name__}: {exc}"
        else:
            with self._lock:
                if not self._ended:
                    self._id, self._centre = reservation_id, q
                    return ""
            self.gate.release(reservation_id)   # the session ended meanwhile
            return ""
        with self._lock:
            self._failed = self._failed or why
        return why

    def _offset(self, at: np.ndarray) -> float:
        with self._lock:
            centre = self._centre
        return float("inf") if centre is None else float(np.max(np.abs(at - centre)))

    def begin(self, q: Sequence[float]) -> str:
        """Reserve the zone around ``q``; why not ("" = reserved)."""
        return self._reserve(np.asarray(q, dtype=float))

    def check(self, q: Sequence[float]) -> str:
        """Before the stream reaches ``q``: renew the zone around it once ``q`` has left the inner
        half; why the stream must stop ("" = it may go on)."""
        at = np.asarray(q, dtype=float)
        with self._lock:
            failed, renewal = self._failed, self._renewal
        if failed:
            return failed
        offset = self._offset(at)
        if offset <= self.span / 2.0:
            return ""
        if renewal is None or not renewal.is_alive():
            renewal = threading.Thread(target=self._reserve, args=(at,), name=f"{self.gate.arm}-zone", daemon=True)
            with self._lock:
                self._renewal = renewal
            renewal.start()
        if offset <= self.span:
            return ""
        renewal.join(self.wait)     # outside the zone: the stream may not go on before the renewal
        with self._lock:
            failed = self._failed
        if failed:
            return failed
        if renewal.is_alive() or self._offset(at) > self.span:
            return f"the zone around arm {self.gate.arm!r} was not renewed within {self.wait:g} s"
        return ""

    def end(self) -> None:
        """Release the zone (never raises). A renewal still running is waited for (bounded):
        its reservation would replace the arm's next motion's; one that outlasts the wait
        releases its own."""
        with self._lock:
            self._ended = True
            renewal = self._renewal
        if renewal is not None:
            renewal.join(self.wait)
        with self._lock:
            reservation_id, self._id, self._centre = self._id, None, None
        self.gate.release(reservation_id)


def zoned_io(io: ServoIO, zone: Optional[StreamZone]) -> ServoIO:
    """``io`` with `zone` reserved around the session's motion (None: ``io`` itself): reserved
    before the core's own prepare, renewed by the look-ahead's state check, released after the
    core's own release (and when the core's prepare fails)."""
    if zone is None:
        return io
    prepare, state_problem, release = io.prepare, io.state_problem, io.release

    def zoned_prepare() -> str:
        sample = io.joint_states.latest()
        if sample is None:
            return "no joint state yet"
        why = zone.begin(sample.position)
        if why:
            return why
        why = prepare()
        if why:
            zone.end()
        return why

    def zoned_state_problem(q) -> Optional[str]:
        return state_problem(q) or zone.check(q) or None

    def zoned_release() -> str:
        try:
            return release()
        finally:
            zone.end()

    return ServoIO(robot=io.robot, joint_states=io.joint_states, frame_pose=io.frame_pose,
                   state_problem=zoned_state_problem, stream=io.stream, wait_until_at_rest=io.wait_until_at_rest,
                   prepare=zoned_prepare, release=zoned_release, robot_stopped=io.robot_stopped)


class StateFeed:
    """Feeds an arm's joint states to the workspace: at most every ``period`` robot seconds while
    it moves, and always the state it comes to rest in (nothing when it does not move)."""

    def __init__(self, workspace: Any, arm: str, joint_names: Sequence[str], period: float = 0.05,
                 rest_velocity: float = 1e-3) -> None:
        self.workspace, self.arm = workspace, arm
        self.joint_names = tuple(joint_names)
        self.period, self.rest_velocity = float(period), float(rest_velocity)
        self._last_q: Optional[np.ndarray] = None
        self._last_t = -np.inf
        self._warned = False

    def __call__(self, sample: JointStateSample) -> None:
        if tuple(sample.names) != self.joint_names:
            index = {n: i for i, n in enumerate(sample.names)}
            if not all(n in index for n in self.joint_names):
                if not self._warned:   # the other arms would not see this one: say so, once
                    self._warned = True
                    _log.error("%s: joint states %s lack the arm's joints %s: the shared workspace does "
                               "not see this arm", self.arm, list(sample.names)[:8], list(self.joint_names))
                return
            q = np.array([sample.position[index[n]] for n in self.joint_names])
        else:
            q = np.asarray(sample.position, dtype=float)
        moved = self._last_q is None or float(np.max(np.abs(q - self._last_q))) > 1e-4
        resting = not sample.velocity or float(np.max(np.abs(sample.velocity))) < self.rest_velocity
        if moved and (resting or sample.time - self._last_t >= self.period or sample.time < self._last_t):
            try:   # never blocks the driver's thread: a busy workspace gets the next state instead
                if self.workspace.update_state(self.arm, q, wait=False) is False:
                    return
            except Exception:
                _log.exception("%s: workspace state update failed", self.arm)
                return
            self._last_q, self._last_t = q, sample.time
