"""The joint group velocity controller's motion in the sim, without ROS.

Commands are joint velocities (rad/s, the controller's joint order). Each step the velocity
moves towards the target within the acceleration limits, the target scaled by the speed
scaling (the real controller scales speedj by the slider too) and clamped to the velocity
limits; positions are integrated and braked at the joint limits.

A command holds until the next one or until it is stale (0 disables this); a stale command
counts as zero: the arm brakes. Stale means older than `timeout` s of sim time, and, while the
sim runs free (`free_running`: `SimDriver.run`, commands coming from other threads or processes),
also older than `timeout` s of wall time. The real JointGroupVelocityController keeps its last
command for ever; ur_robot_driver's speedj holds until the next command or the driver's receive
timeout, which is wall time (the robot's clock). A stream's latency is wall time too (transport,
scheduling, a loaded CPU), so a sim running free at a real-time factor f > 1 must not expire a
command after timeout / f wall s: the wall clock decides there (the arm runs on for up to
timeout * f sim s after a stream stops), the sim clock at f <= 1. Stepped by its caller
(`run_for`, `step`: tests and tools, whose commands are in step with sim time), sim time alone.
"""
from __future__ import annotations

import math
import time
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from arm_commander.sim.joint_limits import JointLimits


class VelocityCommandError(ValueError):
    """A command the controller does not execute (the message says why)."""


class VelocityIntegrator:
    """Reference of the joints under velocity control. Not thread-safe (sim thread only)."""

    def __init__(self, limits: JointLimits, timeout: float, wall_clock: Callable[[], float] = time.monotonic):
        """`timeout`: s (sim, and wall when free running: the module docstring); `wall_clock`: monotonic s."""
        self.limits = limits
        self.timeout = float(timeout)
        self._wall_clock = wall_clock
        self.free_running = False    # set by the loop that steps the sim on its own (SimDriver.run)
        self.command_wall_time = -math.inf
        n = len(limits.names)
        self.q = np.zeros(n)
        self.v = np.zeros(n)
        self.target = np.zeros(n)
        self.command_time = -math.inf
        self._moving_of: Optional[np.ndarray] = None   # the v that `_moving` was computed of
        self._moving = False

    def start(self, q, v) -> None:
        """Take over from the measured state with a zero command (as the controller's starting())."""
        self.q = np.asarray(q, float).copy()
        self.v = np.asarray(v, float).copy()
        self.target = np.zeros(len(self.q))
        self.command_time = -math.inf
        self.command_wall_time = -math.inf

    def command(self, velocities: Sequence[float], now: float) -> None:
        """A new target; VelocityCommandError for a wrong length or non-finite value."""
        values = list(velocities)
        n = len(self.limits.names)
        if len(values) != n:
            raise VelocityCommandError(f"Dimension of command ({len(values)}) does not match number of "
                                       f"joints ({n})! Not executing!")
        target = np.array(values, float)
        if not np.all(np.isfinite(target)):
            raise VelocityCommandError(f"command {values} has a non-finite velocity; not executing")
        self.target = np.clip(target, -self.limits.velocity, self.limits.velocity)
        self.command_time = now
        self.command_wall_time = self._wall_clock()

    def stale(self, now: float) -> bool:
        """True when the last command is older than the timeout in sim time (`now`) and, while
        free running, in wall time."""
        return (self.timeout > 0 and now - self.command_time > self.timeout
                and (not self.free_running or self._wall_clock() - self.command_wall_time > self.timeout))

    def step(self, now: float, dt: float, scale: float) -> Tuple[np.ndarray, np.ndarray]:
        """Advance by dt; (positions, velocities) to command."""
        lim = self.limits
        target = np.zeros_like(self.target) if self.stale(now) else self.target * scale
        dv = np.clip(target - self.v, -lim.acceleration * dt, lim.acceleration * dt)
        self.v = self.v + dv
        # Brake before a joint limit: v^2 <= 2 a d.
        room_up = np.maximum(lim.upper - self.q, 0.0)
        room_down = np.maximum(self.q - lim.lower, 0.0)
        vmax_up = np.sqrt(2 * lim.acceleration * room_up)
        vmax_down = np.sqrt(2 * lim.acceleration * room_down)
        self.v = np.clip(self.v, -vmax_down, vmax_up)
        self.q = np.clip(self.q + self.v * dt, lim.lower, lim.upper)
        return self.q.copy(), self.v.copy()

    @property
    def moving(self) -> bool:
        """Any joint with a non-zero reference velocity."""
        v = self.v    # asked every step (the status); v is only ever replaced, never changed in place
        if v is not self._moving_of:
            self._moving_of, self._moving = v, bool(np.abs(v).max(initial=0.0) > 1e-9)
        return self._moving

