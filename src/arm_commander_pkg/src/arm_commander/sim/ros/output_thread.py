"""`OutputThread`: the driver's output (a `DriverListener`) handed from the simulation loop to a
thread of its own, in order.

Publishing from the loop costs more than the physics when the sim runs fast: each message is
serialised and written to every subscriber's socket, and on loopback TCP the writer pays for
the receiving side too (about 20 to 60 us a message and subscriber on this kind of machine).
The socket writes release the GIL, so in a thread of their own they overlap the next steps.

Every listener call of the loop (joint states, /clock, feedback, results, status, logs) is
queued as it is and run by the output thread in the order the loop made it, so what a client
sees in what order does not change (a result still follows the joint states before it). The
objects handed over are the loop's fresh ones each step (measurements, feedback), never reused
by the loop.

The backlog is bounded in calls (`max_pending`) and in time (`max_latency` wall s since the
oldest queued call was made): beyond either the loop waits for the output thread, so the sim
slows down to what ROS carries and a joint state reaches its subscribers at most about
`max_latency` after the loop measured it (a servo loop answering it stays close to the sim).
Nothing that counts is dropped: a joint state the loop made is always published ("lost" would
be one made and never published; the benchmark counts gaps in the stamps). Only /clock is
coalesced: a /clock still queued when the next one comes is replaced by it (a clock's
subscribers need its newest time, not every tick; the /clock before a joint state is never one
replaced, as the joint state is queued after it).
"""
from __future__ import annotations

import collections
import sys
import threading
import time
import traceback
from typing import Any, Callable, Deque, Tuple

from arm_commander.sim.listener import DriverListener

# The loop runs pure Python and PyBullet, which never releases the GIL: another thread gets it
# at the interpreter's switch interval only (5 ms by default), which would let one message out
# per interval. 0.5 ms lets the output thread keep up at real-time factors of 20 and more.
SWITCH_INTERVAL = 0.0005
BACKLOG_WAIT = 0.0005   # s the loop sleeps while the backlog is over its bound
# Wall s the oldest queued call may wait. When the sim runs faster than ROS can carry its output,
# this is how stale every message is on arrival: at 4x real time 20 ms were 80 ms of sim time
# between a driver's result and the joint states a commander waits for. 5 ms leave the output
# thread as busy (it never waits while calls are queued); a paced sim is held closer still
# (latency_bound).
MAX_LATENCY = 0.005


def latency_bound(real_time_factor: float, joint_state_rate: float) -> float:
    """The output backlog's bound [wall s] for a sim paced at ``real_time_factor`` (<= 0: as fast
    as possible): MAX_LATENCY, or one joint-state period of sim time where that is shorter, so
    that a subscriber sees the sim at most one joint state late (at 4x real time and 125 Hz:
    2 ms). Unpaced there is no real time to keep close to, and the bound is the throughput's."""
    if real_time_factor <= 0 or joint_state_rate <= 0:
        return MAX_LATENCY
    return min(MAX_LATENCY, 1.0 / (joint_state_rate * real_time_factor))


class OutputThread:
    """Runs queued calls in its own thread, in order; `listener(target)` is the DriverListener
    that queues a driver's output for `target` (one thread may serve several drivers of a world)."""

    def __init__(self, max_pending: int = 200, name: str = "sim-output",
                 switch_interval: float = SWITCH_INTERVAL, max_latency: float = MAX_LATENCY):
        if max_pending < 1:
            raise ValueError(f"max_pending must be >= 1, got {max_pending!r}")
        if not max_latency > 0:
            raise ValueError(f"max_latency must be > 0 s, got {max_latency!r}")
        self.max_pending = int(max_pending)
        self.max_latency = float(max_latency)
        # (method, args, wall time queued, is a /clock call)
        self._items: Deque[Tuple[Callable[..., None], tuple, float, bool]] = collections.deque()
        self.coalesced = 0      # /clock calls replaced by a newer one before they ran
        self.waits = 0          # times the loop waited for the backlog to shrink
        self._wake = threading.Event()
        self._idle = True
        self._stopped = False
        if switch_interval > 0 and sys.getswitchinterval() > switch_interval:
            sys.setswitchinterval(switch_interval)
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ loop side

    def put(self, method: Callable[..., None], *args: Any) -> None:
        """Queue `method(*args)` (the loop waits while the backlog is over its bound)."""
        now = time.monotonic()
        self._wait_for_room(now)
        self._items.append((method, args, now, False))   # deque.append is atomic
        self._wake_up()

    def put_clock(self, method: Callable[..., None], *args: Any) -> None:
        """Queue a /clock call: it replaces the newest queued call if that is a /clock call of
        the same `method` not yet run (coalescing), else as `put`."""
        items = self._items
        now = time.monotonic()
        try:
            last = items[-1]
        except IndexError:
            last = None
        if last is not None and last[3] and last[0] == method:
            try:
                # The output thread only pops from the left: the newest entry is still there,
                # or the deque is empty (IndexError), never another call in its place.
                items[-1] = (method, args, last[2], True)
                self.coalesced += 1
                return
            except IndexError:
                pass
        self._wait_for_room(now)
        items.append((method, args, now, True))
        self._wake_up()

    def _wait_for_room(self, now: float) -> None:
        items = self._items
        while not self._stopped and self._thread.is_alive():
            try:
                oldest = items[0][2] if items else now
            except IndexError:      # emptied meanwhile by the output thread
                oldest = now
            if len(items) < self.max_pending and now - oldest <= self.max_latency:
                return
            self.waits += 1
            self._wake.set()
            time.sleep(BACKLOG_WAIT)
            now = time.monotonic()

    def _wake_up(self) -> None:
        if self._idle:
            self._idle = False
            self._wake.set()

    def listener(self, target: DriverListener) -> "QueuedListener":
        """The DriverListener to give a driver: its calls run for `target` in this thread."""
        return QueuedListener(self, target)

    @property
    def pending(self) -> int:
        """Calls queued and not yet run."""
        return len(self._items)

    def flush(self, timeout: float) -> bool:
        """Wait (at most `timeout` wall s) until every queued call has run; True if they have."""
        deadline = time.monotonic() + timeout
        while self._items or not self._idle:
            if time.monotonic() >= deadline or not self._thread.is_alive():
                return not self._items
            self._wake.set()
            time.sleep(0.001)
        return True

    def stop(self, timeout: float = 2.0) -> None:
        """Run what is queued (at most `timeout` s), then end the thread."""
        self.flush(timeout)
        self._stopped = True
        self._wake.set()
        self._thread.join(timeout)

    def _run(self) -> None:
        items = self._items
        while not self._stopped:
            while items:
                method, args, _, _ = items.popleft()
                try:
                    method(*args)
                except Exception:  # noqa: BLE001 - one failed publication must not end the output
                    sys.stderr.write(f"sim output: {getattr(method, '__name__', method)} failed:\n"
                                     f"{traceback.format_exc()}")
            self._idle = True
            if items:               # queued between the last pop and the flag
                self._idle = False
                continue
            self._wake.wait(0.1)
            self._wake.clear()


class QueuedListener(DriverListener):
    """A driver's listener whose calls `output` runs for `target` in the output thread."""

    def __init__(self, output: OutputThread, target: DriverListener):
        self._put = output.put
        self._put_clock = output.put_clock
        self._target = target

    def on_goal_accepted(self, goal_id) -> None:
        self._put(self._target.on_goal_accepted, goal_id)

    def on_goal_rejected(self, goal_id, code, message) -> None:
        self._put(self._target.on_goal_rejected, goal_id, code, message)

    def on_goal_finished(self, outcome) -> None:
        self._put(self._target.on_goal_finished, outcome)

    def on_goal_feedback(self, goal_id, feedback) -> None:
        self._put(self._target.on_goal_feedback, goal_id, feedback)

    def on_joint_state(self, time, names, measurement) -> None:
        self._put(self._target.on_joint_state, time, names, measurement)

    def on_clock(self, time) -> None:
        self._put_clock(self._target.on_clock, time)

    def on_range(self, time, distance) -> None:
        self._put(self._target.on_range, time, distance)

    def on_status(self, time, status) -> None:
        self._put(self._target.on_status, time, status)

    def on_command_status(self, time, accepted, message) -> None:
        self._put(self._target.on_command_status, time, accepted, message)

    def on_log(self, level, message) -> None:
        self._put(self._target.on_log, level, message)

    def on_robot_state(self, time, state) -> None:
        self._put(self._target.on_robot_state, time, state)

    def on_speed_scaling(self, time, factor) -> None:
        self._put(self._target.on_speed_scaling, time, factor)

    def on_io_states(self, time, io) -> None:
        self._put(self._target.on_io_states, time, io)
