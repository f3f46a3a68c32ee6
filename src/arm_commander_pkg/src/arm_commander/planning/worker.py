"""Planning in a persistent worker process, so the caller's threads keep running while it plans.

Why: ``solve()`` of the OMPL bindings holds the GIL for the whole search and calls back into
Python for every state, so in-process planning starves every other thread of the process (a ROS
node's callbacks, timers, action feedback) for the duration of the plan. ``bench/planning.py``
measures it: while plans ran in-process, a 1 ms timer thread of the parent was late by 0.3-0.7 s
at the 99th percentile (up to 1 s: the bindings stay in C++ with the GIL for long stretches, e.g.
while the nearest-neighbour structure of a large tree is rebuilt); while the same plans ran in a
worker it was late by 1-3 ms at the 99th percentile, like an idle process on the shared machine.

:class:`PlanningWorker` starts one process (``python -m`` :mod:`.worker_process` by default: no
forked ROS/thread state, and unlike multiprocessing's ``spawn`` no re-import of ``__main__``)
that builds the robot model from a picklable :class:`RobotSpec` and holds a planning scene and a
:class:`~.planner.MotionPlanner`. The parent sends scene snapshots (only when the scene's version
changed) and plan / cartesian-path requests over a pipe; the reply is the planner's own result
dataclass. Cancellation is a shared flag (one byte of shared memory) polled by the planner's
termination condition and by the cartesian path before every step. Every wait has a timeout; a
worker that dies or stops answering is replaced by a new one and the call raises
:class:`PlanningWorkerError` saying what happened.

A cancelled request ends within ``cancel_kill_grace`` (0.3 s) whatever the worker is doing: if
the worker has not answered 'cancelled' by then (a computation that does not poll the cancel),
it is killed, the request returns its CANCELLED result at once, and a new worker is started in
the background; the next request waits for it (within its own timeout).
"""
from __future__ import annotations

import dataclasses
import logging
import multiprocessing
import os
import signal
import threading
import time
import traceback
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Tuple

from arm_commander.planning.errors import InvalidInputError, PlanningError
from arm_commander.planning.worker_process import MappedFlag, ProcessHandle, start_worker_process

__all__ = ["RobotSpec", "PlanningWorker", "PlanningWorkerError", "CANCEL_KILL_GRACE"]

#: Seconds a cancelled request may take to answer before its worker is killed and replaced.
CANCEL_KILL_GRACE = 0.3

_log = logging.getLogger(__name__)


class PlanningWorkerError(PlanningError):
    """The worker process failed (did not start, died, or did not answer in time)."""


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """Everything needed to rebuild the same ``RobotModel`` in another process."""

    urdf_path: str
    joint_names: Tuple[str, ...]
    end_effector_link: str
    acceleration_limits: Tuple[float, ...]
    velocity_limits: Tuple[float, ...]
    position_limits: Tuple[Tuple[float, float], ...]
    locked_joints: Tuple[Tuple[str, float], ...] = ()

    @classmethod
    def from_robot(cls, robot) -> "RobotSpec":
        if not robot.urdf_path:
            raise InvalidInputError("RobotSpec: the robot model was built from a URDF string; a worker needs a file")
        return cls(os.path.abspath(robot.urdf_path), tuple(robot.joint_names), robot.end_effector_link,
                   tuple(float(a) for a in robot.acceleration_limits),
                   tuple(float(v) for v in robot.velocity_limits),
                   tuple((float(lo), float(hi)) for lo, hi in zip(robot.lower, robot.upper, strict=False)),
                   tuple(sorted(robot.locked_joints.items())))

    def build(self):
        """The RobotModel (same limits as the original)."""
        from arm_commander.planning.robot_model import RobotModel

        return RobotModel.from_urdf(
            self.urdf_path, list(self.joint_names), self.end_effector_link, list(self.acceleration_limits),
            velocity_limits=dict(zip(self.joint_names, self.velocity_limits, strict=False)),
            position_limits=dict(zip(self.joint_names, self.position_limits, strict=False)),
            locked_positions=dict(self.locked_joints))


class _CancelFlag:
    """The cancel flag shared with the worker: one byte of shared memory with no lock. (A
    ``multiprocessing.Event`` has a lock, which the worker takes every time it polls: a worker
    killed while holding it would leave every later ``set`` of the parent blocked forever.)"""

    def __init__(self, ctx) -> None:
        self._value = ctx.RawValue("b", 0)

    def set(self) -> None:
        self._value.value = 1

    def clear(self) -> None:
        self._value.value = 0

    def is_set(self) -> bool:
        return bool(self._value.value)


# ----------------------------------------------------------------------------------------------
# Worker side
# ----------------------------------------------------------------------------------------------

def _worker_main(conn, cancel_event, spec: RobotSpec, snapshot, options) -> None:
    """Entry point of the worker process: build, report ready, serve requests until 'stop'."""
    # The parent owns shutdown (it sends 'stop' or closes the pipe); a SIGINT sent to the whole
    # process group by roslaunch or a terminal must not raise KeyboardInterrupt in here.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        from arm_commander.planning.planner import MotionPlanner
        from arm_commander.planning.scene import PlanningScene

        robot = spec.build()
        scene = PlanningScene.from_snapshot(robot, snapshot)
        planner = MotionPlanner(scene, options)
    except BaseException as exc:  # report why the worker cannot start, then exit
        conn.send(("failed", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
        return
    conn.send(("ready", os.getpid()))
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return  # the parent went away
        kind, request_id = message[0], message[1]
        try:
            if kind == "stop":
                conn.send(("stopped", request_id, None))
                return
            reply: object  # the scene version, a planner result or the pid, pickled back
            if kind == "scene":
                scene.apply_snapshot(message[2])
                reply = scene.version
            elif kind == "plan":
                start, goal, constraints, overrides = message[2:]
                reply = planner.plan(start, goal, constraints, cancel=cancel_event, **overrides)
            elif kind == "cartesian":
                from arm_commander.planning.cartesian import compute_cartesian_path

                start, waypoints, kwargs = message[2:]
                reply = compute_cartesian_path(scene, start, waypoints, cancel=cancel_event, **kwargs)
            elif kind == "ping":
                reply = os.getpid()
            else:
                raise InvalidInputError(f"planning worker: unknown request {kind!r}")
            conn.send(("ok", request_id, reply))
        except Exception as exc:
            # Exceptions with custom constructors do not unpickle reliably: send type and text.
            conn.send(("error", request_id, (isinstance(exc, InvalidInputError), type(exc).__name__, str(exc))))


# ----------------------------------------------------------------------------------------------
# Parent side
# ----------------------------------------------------------------------------------------------

class PlanningWorker:
    """A planning process serving one caller at a time (requests are serialised by a lock).

    Typical use::

        worker = PlanningWorker(robot, scene)      # starts the process (about a second)
        result = worker.plan(q_start, PoseGoal(T)) # scene changes are sent first, if any
        worker.cancel()                            # from another thread: the plan ends 'cancelled'
        worker.close()
    """

    def __init__(self, robot, scene=None, *, options=None, start_method: str = "subprocess",
                 start_timeout: float = 120.0, reply_margin: float = 10.0, cancel_grace: float = 5.0,
                 cancel_kill_grace: float = CANCEL_KILL_GRACE) -> None:
        """Args:
            robot: the RobotModel (rebuilt in the worker from its :class:`RobotSpec`).
            scene: the PlanningScene to mirror (its snapshot is sent whenever its version
                changes); None: an empty scene with no ACM.
            options: PlannerOptions of the worker's planner.
            start_method: "subprocess" (default: ``python -m`` :mod:`.worker_process`, which does
                not re-import the caller's ``__main__``), or multiprocessing's "spawn" / "forkserver".
            start_timeout: seconds to wait for the worker to build its model and scene.
            reply_margin: seconds a reply may take beyond the request's own time limit.
            cancel_grace: seconds to wait after cancelling a late request (its reply deadline
                passed) before killing it.
            cancel_kill_grace: seconds a request cancelled by its caller (or :meth:`cancel`) may
                take to answer before the worker is killed and replaced in the background.
        """
        if start_method not in ("subprocess", "spawn", "forkserver"):
            raise InvalidInputError(f"start_method: {start_method!r} (use 'subprocess', 'spawn' or 'forkserver': "
                                    "fork would copy the parent's threads and ROS state)")
        from arm_commander.planning.planner import PlannerOptions

        self._robot = robot
        self._spec = RobotSpec.from_robot(robot)
        self._scene = scene
        self._options = (options or PlannerOptions()).validated()
        # Literal names, so the context's type (with Process and Pipe) is known.
        self._ctx = multiprocessing.get_context("spawn") if start_method == "spawn" else \
            multiprocessing.get_context("forkserver")
        self._cancel = MappedFlag() if start_method == "subprocess" else _CancelFlag(self._ctx)
        self._lock = threading.Lock()
        self._start_timeout = float(start_timeout)
        self._reply_margin = float(reply_margin)
        self._cancel_grace = float(cancel_grace)
        self._cancel_kill_grace = float(cancel_kill_grace)
        self._closed = False
        self._started = False
        self._process: BaseProcess | ProcessHandle | None = None
        self._conn: Connection | None = None
        self._synced_version: int | None = None
        self._next_id = 0
        self.restarts = 0
        self._start()

    # -- lifecycle -----------------------------------------------------------------------------

    def _snapshot(self):
        from arm_commander.planning.scene import PlanningScene

        scene = self._scene if self._scene is not None else PlanningScene(self._robot)
        return scene.snapshot()

    def _start(self) -> None:
        snapshot = self._snapshot()
        process: BaseProcess | ProcessHandle
        if isinstance(self._cancel, MappedFlag):
            parent, process = start_worker_process((self._spec, snapshot, self._options), self._cancel)
        else:
            parent, child = self._ctx.Pipe()
            process = self._ctx.Process(target=_worker_main, name="planning-worker", daemon=True,
                                        args=(child, self._cancel, self._spec, snapshot, self._options))
            process.start()
            child.close()
        deadline = time.monotonic() + self._start_timeout
        while True:
            if parent.poll(0.05):
                try:
                    message = parent.recv()
                except (EOFError, OSError):
                    message = ("failed", f"the process exited with code {process.exitcode}")
                break
            if not process.is_alive():
                message = ("failed", f"the process exited with code {process.exitcode}")
                break
            if time.monotonic() > deadline:
                message = ("failed", f"not ready within start_timeout {self._start_timeout} s")
                break
        if message[0] != "ready":
            process.kill()
            process.join(1.0)
            parent.close()
            raise PlanningWorkerError(f"planning worker did not start: {message[1]}")
        self._process, self._conn = process, parent
        self._synced_version = snapshot.version
        if self._started:
            self.restarts += 1
        self._started = True

    def _stop_process(self, kill: bool) -> None:
        process, conn = self._process, self._conn
        self._process = self._conn = None
        if process is None or conn is None:  # both are set together by _start
            return
        if not kill and process.is_alive():
            try:
                conn.send(("stop", -1))
                process.join(2.0)
            except (OSError, ValueError, BrokenPipeError):
                pass
        if process.is_alive():
            process.kill()
            process.join(2.0)
        try:
            conn.close()
        except OSError:
            pass

    def restart(self) -> None:
        """Replace the worker process by a new one (the scene is sent again)."""
        with self._lock:
            self._restart_locked()

    def _restart_locked(self) -> None:
        self._stop_process(kill=True)
        self._start()

    def _kill_and_restart_later(self) -> None:
        """Kill the worker now (milliseconds) and start its replacement in another thread, which
        takes the request lock once the current request has returned."""
        self._stop_process(kill=True)
        threading.Thread(target=self._restart_in_background, name="planning-worker-restart", daemon=True).start()

    def _restart_in_background(self) -> None:
        with self._lock:
            if self._closed or self.is_alive:
                return
            try:
                self._start()
            except PlanningWorkerError as exc:  # the next request tries again and reports it
                _log.warning("%s", exc)

    def close(self) -> None:
        """Stop the worker process (idempotent)."""
        self._closed = True
        with self._lock:
            self._stop_process(kill=False)

    def __enter__(self) -> "PlanningWorker":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self._closed = True
            self._stop_process(kill=True)
        except Exception:
            pass

    @property
    def pid(self) -> int | None:
        return self._process.pid if self._process is not None else None

    @property
    def requests_sent(self) -> int:
        """How many requests (scene syncs included) were sent to worker processes so far."""
        return self._next_id

    @property
    def is_alive(self) -> bool:
        return self._process is not None and self._process.is_alive()

    # -- requests ------------------------------------------------------------------------------

    def set_scene(self, scene) -> None:
        """Mirror another PlanningScene from now on (sent with the next request)."""
        self._scene = scene
        self._synced_version = None

    def cancel(self) -> None:
        """Stop the request in progress (its result has status CANCELLED, within
        ``cancel_kill_grace``); safe from any thread."""
        self._cancel.set()

    def plan(self, start, goal, constraints=None, *, timeout: float | None = None, cancel=None, **overrides):
        """Plan in the worker; returns the :class:`~.planner.PlanResult`.

        ``overrides`` are PlannerOptions fields; ``timeout`` (default: the time limit plus
        ``reply_margin``) bounds the wait for the reply. ``cancel`` (an Event-like with
        ``is_set`` or a callable) cancels this request only, even if it was set before the
        request started; :meth:`cancel` stops whatever request is in progress.
        """
        time_limit = float(overrides.get("time_limit", self._options.time_limit))
        start = self._robot.check_configuration(start, "start")
        return self._request("plan", (start, goal, constraints, dict(overrides)),
                             time_limit + self._reply_margin if timeout is None else timeout, cancel)

    def cartesian_path(self, start, waypoints, *, timeout: float = 30.0, cancel=None, **kwargs):
        """compute_cartesian_path in the worker; returns the CartesianResult."""
        start = self._robot.check_configuration(start, "start")
        return self._request("cartesian", (start, list(waypoints), dict(kwargs)), timeout, cancel)

    def ping(self, timeout: float = 10.0) -> int:
        """The worker's pid, once it answers (a liveness check)."""
        return self._request("ping", (), timeout)

    def _request(self, kind: str, payload: tuple, timeout: float, cancel=None):
        from arm_commander.planning.plan_types import cancel_fn

        cancelled = cancel_fn(cancel)
        # Bounded and cancellable: the lock may be held by a request in flight or by the start
        # of a replacement worker.
        t0, deadline = time.monotonic(), time.monotonic() + max(0.0, timeout)
        while not self._lock.acquire(timeout=0.02):
            if kind in ("plan", "cartesian") and cancelled():
                return self._cancelled_reply(kind, payload, time.monotonic() - t0, "before it started")
            if time.monotonic() > deadline:
                raise PlanningWorkerError(f"planning worker busy: the {kind} request could not start within "
                                          f"{timeout:.3g} s")
        try:
            if not self.is_alive:
                self._restart_locked()
            self._sync_scene(timeout)
            self._cancel.clear()
            return self._exchange(kind, payload, timeout, cancelled)
        finally:
            self._lock.release()

    def _sync_scene(self, timeout: float) -> None:
        if self._scene is None or self._scene.version == self._synced_version:
            return
        snapshot = self._scene.snapshot()
        self._exchange("scene", (snapshot,), timeout)
        self._synced_version = snapshot.version

    def _exchange(self, kind: str, payload: tuple, timeout: float, cancelled=lambda: False):
        self._next_id += 1
        request_id = self._next_id
        conn, process = self._conn, self._process
        if conn is None or process is None:  # callers start the process first; a failed start raised
            raise PlanningWorkerError(f"planning worker not running for the {kind} request")
        try:
            conn.send((kind, request_id) + payload)
        except (OSError, BrokenPipeError, ValueError) as exc:
            code = process.exitcode
            self._restart_locked()
            raise PlanningWorkerError(f"planning worker unreachable ({exc}, exit code {code}); restarted") from None
        t0 = time.monotonic()
        deadline = t0 + timeout
        cancelled_at = None  # when the reply deadline passed and we cancelled
        # When the caller's cancel (or cancel()) was seen; a scene sync or ping is not cancellable.
        cancel_seen_at = None
        cancellable = kind in ("plan", "cartesian")
        while True:
            if cancelled() and not self._cancel.is_set():
                self._cancel.set()  # forwarded within one poll period (20 ms)
            if cancellable and cancel_seen_at is None and cancelled_at is None and self._cancel.is_set():
                cancel_seen_at = time.monotonic()
            # Short polls: the wait itself releases the GIL, and a dead worker is noticed quickly.
            if conn.poll(0.02):
                answered, reply = self._receive(conn, process, kind, request_id, timeout, cancelled_at is not None)
                if answered:
                    return reply
                continue
            if not process.is_alive():
                code = process.exitcode
                self._restart_locked()
                raise PlanningWorkerError(f"planning worker died during the {kind} request (exit code {code}); "
                                          "restarted")
            now = time.monotonic()
            if cancel_seen_at is not None and now > cancel_seen_at + self._cancel_kill_grace:
                # The computation does not poll the cancel (or not often enough): the caller
                # gets its CANCELLED result now, the worker is replaced behind it.
                self._kill_and_restart_later()
                return self._cancelled_reply(kind, payload, now - t0, f"the worker did not stop within "
                                             f"{self._cancel_kill_grace:.3g} s and was replaced")
            if cancelled_at is None and now > deadline:
                self._cancel.set()  # ask politely first: the planner stops within an iteration
                cancelled_at = now
            elif cancelled_at is not None and now > cancelled_at + self._cancel_grace:
                self._kill_and_restart_later()
                raise PlanningWorkerError(f"planning worker did not answer the {kind} request within "
                                          f"{timeout:.3g} s (+{self._cancel_grace:.3g} s after cancelling); "
                                          "killed, a new one is starting")

    def _receive(self, conn: Connection, process: "BaseProcess | ProcessHandle", kind: str, request_id: int,
                 timeout: float, timed_out: bool) -> Tuple[bool, object]:
        """(True, the reply) for the answer to ``request_id``; (False, None) for a late answer to
        an earlier request. Raises the worker's error, or PlanningWorkerError if it died."""
        try:
            status, reply_id, reply = conn.recv()
        except (EOFError, OSError):
            code = process.exitcode
            self._restart_locked()
            raise PlanningWorkerError(f"planning worker died during the {kind} request "
                                      f"(exit code {code}); restarted") from None
        if reply_id != request_id:
            return False, None  # a late reply to a request that timed out earlier
        if status == "error":
            is_input, name, text = reply
            raise (InvalidInputError if is_input else PlanningError)(f"{text} (raised by {name} in the worker)")
        if timed_out and getattr(reply, "status", None) == "cancelled":
            # We cancelled it because the reply deadline passed, not the caller.
            from arm_commander.planning.planner import PlanStatus

            reply = dataclasses.replace(reply, status=PlanStatus.TIMEOUT,
                                        reason=f"timeout (no reply within {timeout:.3g} s)")
        return True, reply

    def _cancelled_reply(self, kind: str, payload: tuple, elapsed: float, why: str):
        """The CANCELLED result of a plan or cartesian request the worker did not answer."""
        import numpy as np

        reason = f"cancelled ({why})"
        names = tuple(self._robot.joint_names)
        if kind == "plan":
            from arm_commander.planning.planner import PlanResult, PlanStatus

            planner = payload[3].get("planner", self._options.planner)
            return PlanResult(False, np.zeros((0, len(names))), elapsed, planner, reason, PlanStatus.CANCELLED, names)
        from arm_commander.planning.cartesian import CartesianResult, CartesianStatus

        start = np.asarray(payload[0], dtype=float).reshape(1, -1)
        return CartesianResult(start, 0.0, CartesianStatus.CANCELLED, reason, joint_names=names, planning_time=elapsed)
