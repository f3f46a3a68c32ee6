"""`BasicTaskTreesManager`, the published base class for an application that builds its whole
behaviour tree itself (no task branches, no priority branches): it ticks the given tree at a fixed
period in a thread and offers the published `the_blackboard`, `spin`, `shutdown` and `stop`.

What it adds over the published one: the tick thread stops within a bounded time on `shutdown`
(the published `tick_tock` thread was a daemon left running), an exception raised by a tick is
logged and stops the ticking (published: it killed the thread silently), and the SIGINT handler is
installed only from the main thread over Python's default one, and restored by `shutdown`.
"""
from __future__ import annotations

import logging
import signal
import threading
import time
from typing import Any, Optional

import py_trees

from arm_commander.validation.checks import finite_float, short_repr

__all__ = ["BasicTaskTreesManager"]

_log = logging.getLogger("task_trees.manager")


class BasicTaskTreesManager:
    """Subclass it, build `py_trees.trees.BehaviourTree` and call `_install_bt_and_spin(bt)`."""

    def __init__(self) -> None:
        self.to_shutdown = False
        self.bt: Optional[py_trees.trees.BehaviourTree] = None
        self.the_blackboard = py_trees.blackboard.Client(name=type(self).__name__)
        self.the_blackboard.register_key(key="task", access=py_trees.common.Access.WRITE)
        self._stop_event = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._sigint_installed = False
        if threading.current_thread() is threading.main_thread() \
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, self.stop)
            self._sigint_installed = True

    def _install_bt_and_spin(self, bt: py_trees.trees.BehaviourTree, spin_period_ms: float = 10,
                             startup_wait_sec: float = 3.0) -> None:
        """Install `bt` and tick it every `spin_period_ms` in a thread (after `startup_wait_sec`)."""
        if not isinstance(bt, py_trees.trees.BehaviourTree):
            raise ValueError(f"{type(self).__name__}._install_bt_and_spin: bt must be a "
                             f"py_trees.trees.BehaviourTree, got {short_repr(bt)}")
        if self._thread is not None:
            raise ValueError(f"{type(self).__name__}._install_bt_and_spin: a tree is already installed")
        period = finite_float(spin_period_ms, "spin_period_ms", positive=True, maximum=60000.0) / 1000.0
        wait = finite_float(startup_wait_sec, "startup_wait_sec", non_negative=True, maximum=600.0)
        self.bt = bt
        if wait > 0:
            time.sleep(wait)
        self._thread = threading.Thread(target=self._tick_loop, args=(period,),
                                        name=f"{type(self).__name__}-tick", daemon=True)
        self._thread.start()

    def _tick_loop(self, period: float) -> None:
        assert self.bt is not None
        next_tick = time.monotonic()
        while not self._stop_event.is_set():
            try:
                self._pre_tick_handler(self.bt)
                self.bt.tick()
                self._post_tick_handler(self.bt)
            except Exception:  # noqa: BLE001 - reported, then the ticking stops (a broken tree)
                _log.exception("%s: a tick raised; the tree stops ticking", type(self).__name__)
                return
            next_tick += period
            delay = next_tick - time.monotonic()
            if delay < 0:           # overran: no burst of catch-up ticks
                next_tick, delay = time.monotonic(), 0.0
            self._stop_event.wait(delay)

    def _pre_tick_handler(self, tree: py_trees.trees.BehaviourTree) -> None:
        """Called before every tick (override)."""

    def _post_tick_handler(self, tree: py_trees.trees.BehaviourTree) -> None:
        """Called after every tick (override)."""

    @property
    def ticking(self) -> bool:
        """True while the tick thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def spin(self) -> None:
        """Block until `shutdown` (published), checking every second; returns at once (warning)
        when no tree ticks."""
        if not self.ticking and not self.to_shutdown:
            _log.warning("%s.spin(): no tree is ticking (call _install_bt_and_spin first)", type(self).__name__)
            return
        while not self._stop_event.wait(1.0):
            if not self.ticking:
                break

    def shutdown(self, timeout: float = 5.0) -> bool:
        """Stop ticking (waiting at most `timeout` s), stop the tree; False if the thread did not stop."""
        self.to_shutdown = True
        self._stop_event.set()
        stopped = True
        if self._thread is not None:
            self._thread.join(timeout)
            stopped = not self._thread.is_alive()
        if stopped and self.bt is not None:
            self.bt.root.stop(py_trees.common.Status.INVALID)
            self.bt.shutdown()
        if self._sigint_installed and threading.current_thread() is threading.main_thread():
            if signal.getsignal(signal.SIGINT) == self.stop:
                signal.signal(signal.SIGINT, signal.default_int_handler)
            self._sigint_installed = False
        return stopped

    def stop(self, *args: Any, **kwargs: Any) -> None:
        """The SIGINT handler (published): shut down and exit."""
        _log.warning("%s: SIGINT received, shutting down", type(self).__name__)
        self.shutdown()
        raise SystemExit(0)
