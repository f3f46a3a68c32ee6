"""Where the heavy planning calls run: in a worker process (default) or in the calling thread.

Both backends take a :class:`~..planning.scene.SceneSnapshot` with every call, so the caller's
scene may keep changing while a plan runs (the plan sees the scene as it was when it started),
and both honour a :class:`CancelToken` for the call in flight only: cancelling one move never
cancels another client's plan that happens to use the same backend.

* :class:`WorkerBackend` wraps the planning library's
  :class:`~..planning.worker.PlanningWorker` (a persistent process): OMPL's ``solve()`` holds
  the GIL for the whole search, so planning in-process would starve the simulation and commander
  threads. Requests are serialised; a cancel ends the call within the worker's kill grace
  (0.3 s: a worker that does not stop by then is killed and replaced in the background).
* :class:`LocalBackend` plans in the calling thread on its own copy of the scene (unit tests,
  tools); it holds the GIL while planning.
"""
from __future__ import annotations

import threading
from typing import Any, Callable, List, Optional

from arm_commander.api.states import CommanderErrorCode
from arm_commander.moves.resolve import MoveError
from arm_commander.planning.planner import MotionPlanner, PlannerOptions
from arm_commander.planning.scene import PlanningScene, SceneSnapshot

__all__ = ["CancelToken", "PlanningBackend", "LocalBackend", "WorkerBackend"]


class CancelToken:
    """A one-shot cancellation flag with callbacks (thread-safe); ``is_set`` like an Event."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self._lock = threading.Lock()
        self._callbacks: List[Callable[[], None]] = []

    def set(self) -> None:
        with self._lock:
            if self._event.is_set():
                return
            self._event.set()
            callbacks = list(self._callbacks)
        for fn in callbacks:
            fn()

    def is_set(self) -> bool:
        return self._event.is_set()

    def wait(self, timeout: float) -> bool:
        return self._event.wait(timeout)

    def on_set(self, fn: Callable[[], None]) -> Callable[[], None]:
        """Call ``fn()`` when the token is set (at once if it is); returns a remover."""
        with self._lock:
            if not self._event.is_set():
                self._callbacks.append(fn)

                def remove() -> None:
                    with self._lock:
                        if fn in self._callbacks:
                            self._callbacks.remove(fn)
                return remove
        fn()
        return lambda: None


class PlanningBackend:
    """Interface: ``plan`` and ``cartesian_path`` on a scene snapshot, cancellable per call."""

    def plan(self, snapshot: SceneSnapshot, start, goal, constraints, token: CancelToken, **overrides):
        """MotionPlanner.plan on the snapshot's scene; returns the PlanResult."""
        raise NotImplementedError

    def cartesian_path(self, snapshot: SceneSnapshot, start, waypoints, token: CancelToken, **kwargs):
        """compute_cartesian_path on the snapshot's scene; returns the CartesianResult."""
        raise NotImplementedError

    def close(self) -> None:
        """Release processes and resources."""

    @property
    def alive(self) -> bool:
        return True


class LocalBackend(PlanningBackend):
    """Plans in the calling thread (one call at a time)."""

    def __init__(self, robot, options: Optional[PlannerOptions] = None) -> None:
        self._robot = robot
        self._options = options
        self._lock = threading.Lock()
        self._scene: Optional[PlanningScene] = None
        self._planner: Optional[MotionPlanner] = None

    def _scene_for(self, snapshot: SceneSnapshot) -> PlanningScene:
        if self._scene is None:
            self._scene = PlanningScene.from_snapshot(self._robot, snapshot)
            self._planner = MotionPlanner(self._scene, self._options)
        elif self._scene.version != snapshot.version or snapshot.version == 0:
            self._scene.apply_snapshot(snapshot)
        return self._scene

    def plan(self, snapshot, start, goal, constraints, token, **overrides):
        with self._lock:
            self._scene_for(snapshot)
            return self._planner.plan(start, goal, constraints, cancel=token.is_set, **overrides)

    def cartesian_path(self, snapshot, start, waypoints, token, **kwargs):
        from arm_commander.planning.cartesian import compute_cartesian_path

        kwargs.pop("timeout", None)  # a thread cannot be timed out; the path is bounded by its steps
        with self._lock:
            scene = self._scene_for(snapshot)
            return compute_cartesian_path(scene, start, waypoints, cancel=token.is_set, **kwargs)


class _SnapshotView:
    """What PlanningWorker reads of a scene (``version``, ``snapshot()``), for a given snapshot."""

    def __init__(self, snapshot: SceneSnapshot) -> None:
        self.current = snapshot

    @property
    def version(self) -> int:
        return self.current.version

    def snapshot(self) -> SceneSnapshot:
        return self.current


class WorkerBackend(PlanningBackend):
    """Plans in a :class:`~..planning.worker.PlanningWorker` process (started here)."""

    def __init__(self, robot, initial: SceneSnapshot, options: Optional[PlannerOptions] = None,
                 **worker_kwargs: Any) -> None:
        from arm_commander.planning.worker import PlanningWorker

        self._view = _SnapshotView(initial)
        self._worker = PlanningWorker(robot, self._view, options=options, **worker_kwargs)
        self._lock = threading.Lock()
        self._inflight: Optional[CancelToken] = None

    @property
    def alive(self) -> bool:
        return self._worker.is_alive

    @property
    def worker(self):
        return self._worker

    def _call(self, token: CancelToken, snapshot: SceneSnapshot, fn: Callable[[], Any]) -> Any:
        while not self._lock.acquire(timeout=0.02):  # another call in flight: wait, cancellably
            if token.is_set():
                raise MoveError(CommanderErrorCode.CANCELLED, "cancelled while waiting for the planning worker")
        try:
            self._view.current = snapshot
            self._inflight = token
            remove = token.on_set(lambda: self._cancel_if_current(token))
            try:
                return fn()
            finally:
                self._inflight = None
                remove()
        finally:
            self._lock.release()

    def _cancel_if_current(self, token: CancelToken) -> None:
        # At once; the worker also polls the token itself (it is passed with the request), so a
        # cancel landing while the request starts is not lost, and a worker that does not stop
        # within its kill grace is replaced: the call returns CANCELLED within about 0.3 s.
        if self._inflight is token:
            self._worker.cancel()

    def plan(self, snapshot, start, goal, constraints, token, **overrides):
        return self._call(token, snapshot,
                          lambda: self._worker.plan(start, goal, constraints, cancel=token.is_set, **overrides))

    def cartesian_path(self, snapshot, start, waypoints, token, **kwargs):
        timeout = float(kwargs.pop("timeout", 60.0))
        return self._call(token, snapshot, lambda: self._worker.cartesian_path(
            start, waypoints, timeout=timeout, cancel=token.is_set, **kwargs))

    def close(self) -> None:
        self._worker.close()
