"""Pacing simulated time against the wall clock by a real-time factor.

With factor f > 0, sim time t should be reached at wall time w0 + (t - t0) / f; the loop
sleeps when it is ahead. When it falls far behind (a long render, an overloaded machine) the
anchor is moved instead of running a burst of catch-up steps, so that sim time never jumps
ahead of the factor afterwards. f <= 0 means as fast as possible (no sleeping).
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
