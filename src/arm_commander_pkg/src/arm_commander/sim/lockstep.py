"""Keeping the simulation in step with a streaming velocity controller starved of CPU.

At a real-time factor above 1 in one process (the in-process core) the simulation thread competes
for the CPU (and the interpreter lock) with the loops that command it. On a loaded machine a servo
loop can miss its time slice for tens of milliseconds of wall time, a multiple of that in sim
time: its velocity command goes stale, the arm brakes or runs on an old velocity, and a tracking
loop lags behind its moving target in sim time whatever its budgets (all in sim time) are.

A real robot does not wait for its controller; a simulation may. With ``max_wait > 0`` the
simulation thread, before a step in velocity mode, waits (at most ``max_wait`` wall seconds per
command) for the next velocity command once the newest one is older than ``lag`` s of sim time,
while that command is non-zero and not yet stale. So sim time advances no further than ``lag``
past the servo loop, however slow the machine. A command that never comes costs one wait: then
the sim steps on and the stale command brakes the arm as usual. ``max_wait = 0`` (the default):
never wait, as a real controller.
"""
from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np

from arm_commander.sim.velocity_control import VelocityIntegrator

__all__ = ["VelocityLockstep"]


class VelocityLockstep:
    """See the module docstring. `commanded()` from any thread; `wait()` in the sim thread only."""

    def __init__(self, lag: float, max_wait: float = 0.0) -> None:
        self.lag = float(lag)
        self.max_wait = float(max_wait)
        self._event = threading.Event()
        self._given_up = float("nan")   # command time of the command whose successor never came
        self.waits = 0                  # how often the sim waited, and how long in all [s wall]
        self.waited = 0.0

    def commanded(self) -> None:
        """A velocity command was queued (call after queueing it)."""
        self._event.set()

    def due(self, integrator: VelocityIntegrator, now: float) -> bool:
        """The sim should wait for a new command before stepping past `now`."""
        if self.max_wait <= 0 or integrator.command_time == self._given_up:
            return False
        age = now - integrator.command_time
        return age > self.lag and not integrator.stale(now) and bool(np.any(integrator.target != 0))

    def wait(self, integrator: VelocityIntegrator, now: float, pending: Callable[[], bool]) -> bool:
        """Before a step at sim time `now`: wait for a command if due (`pending()`: requests are
        queued, run them first). True if it waited (the caller re-anchors its pacing)."""
        if not self.due(integrator, now):
            return False
        self._event.clear()
        if pending():
            return False
        start = time.monotonic()
        if not self._event.wait(self.max_wait):
            self._given_up = integrator.command_time
        self.waits += 1
        self.waited += time.monotonic() - start
        return True
