"""Pacing simulated time against the wall clock by a real-time factor, and the /clock's bound.

With factor f > 0, sim time t should be reached at wall time w0 + (t - t0) / f; the loop
sleeps when it is ahead. When it falls far behind (a long render, an overloaded machine) the
anchor is moved instead of running a burst of catch-up steps, so that sim time never jumps
ahead of the factor afterwards. f <= 0 means as fast as possible (no sleeping).

`ClockGate` bounds the /clock messages per wall second when the sim runs fast (`clock_max_wall_rate`).
"""
from __future__ import annotations

import time
from typing import Callable, Optional

# Behind by more than this much wall time: re-anchor instead of catching up.
MAX_LAG = 0.1


class Pacer:
    """Sleeps the simulation loop so that sim time runs at `real_time_factor` times wall time."""

    def __init__(self, real_time_factor: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        self.factor = float(real_time_factor)
        self._clock = clock
        self._sleep = sleep
        self._wall0: Optional[float] = None
        self._sim0 = 0.0

    @property
    def unlimited(self) -> bool:
        return self.factor <= 0

    def anchor(self, sim_time: float) -> None:
        """Start pacing from `sim_time` now."""
        self._wall0 = self._clock()
        self._sim0 = sim_time

    def wait_until(self, sim_time: float) -> None:
        """Return when the wall clock has caught up with `sim_time` (at once if unlimited)."""
        if self.unlimited:
            return
        if self._wall0 is None:
            self.anchor(sim_time)
            return
        target = self._wall0 + (sim_time - self._sim0) / self.factor
        now = self._clock()
        if now < target:
            self._sleep(target - now)
        elif now - target > MAX_LAG:
            self.anchor(sim_time)


class ClockGate:
    """Which clock steps publish /clock: at most `max_wall_rate` a wall second, plus every step
    that `must` publish (the driver's joint-state steps).

    /clock goes to every node with /use_sim_time, and each of them (rospy: a callback, a lock
    and a condition per message) pays for every message: at 500 Hz of sim time and a real-time
    factor of 15 that is 7500 messages a wall second per node, more CPU than the simulation
    itself. What consumers need is a monotonic clock whose sim-time resolution is finer than
    the periods they wait for (tree ticks, timers, action time budgets: 20 ms and longer here):
    up to `max_wall_rate / clock_rate` times real time every clock step still publishes (500 Hz,
    2 ms); faster, a step publishes when 1 / max_wall_rate wall s have passed since the last
    /clock, and always before a joint state, so the resolution stays within one joint-state
    period (8 ms) and every joint state's stamp is at or before the /clock that precedes it.
    ``max_wall_rate`` 0: every clock step publishes (no bound).
    """

    def __init__(self, max_wall_rate: float, clock: Callable[[], float] = time.monotonic):
        self.min_interval = 1.0 / max_wall_rate if max_wall_rate > 0 else 0.0
        self._clock = clock
        self._last: Optional[float] = None

    def admit(self, must: bool) -> bool:
        """True if this clock step publishes (then it counts as the last publication)."""
        if self.min_interval <= 0.0:
            return True
        now = self._clock()
        if not must and self._last is not None and now - self._last < self.min_interval:
            return False
        self._last = now
        return True
