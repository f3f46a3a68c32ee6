"""The sim's velocity lockstep (arm_commander.sim.lockstep): with `velocity_lockstep_wait` > 0 the
simulation thread, running as fast as it can, waits for a servo loop that has fallen behind in sim
time instead of running on; a command that never comes costs one bounded wait, then the stale
command brakes the arm as without the lockstep."""
from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import pytest

from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.controllers import STRICT
from arm_commander.sim.driver import SimDriver
from sim_test_helpers import URDF

TIMEOUT = 0.1        # the velocity command timeout (the lockstep's lag is half of it)


@pytest.fixture
def running_driver():
    started = []

    def start(wait: float) -> SimDriver:
        base = SimDriverConfig()
        config = base.replace(range_finder=dataclasses.replace(base.range_finder, frame=""),
                              camera=dataclasses.replace(base.camera, frame=""), real_time_factor=0.0,
                              robot_controller=dataclasses.replace(base.robot_controller,
                                                                   velocity_command_timeout=TIMEOUT,
                                                                   velocity_lockstep_wait=wait))
        d = SimDriver(config, URDF.read_text())
        stop = threading.Event()
        thread = threading.Thread(target=d.run, args=(stop.is_set,), daemon=True)
        thread.start()
        started.append((d, stop, thread))
        c = d.controllers
        assert d.switch_controllers([c.velocity], [c.trajectory], STRICT)[0]
        return d
    yield start
    for d, stop, thread in started:
        stop.set()
        thread.join(10)
        d.close()


def wait_for(predicate, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not predicate():
        time.sleep(0.001)
    return predicate()


def test_the_sim_waits_for_a_lagging_velocity_loop_and_gives_up_once(running_driver):
    d = running_driver(5.0)
    assert wait_for(lambda: d._claiming == d.controllers.velocity)
    start = d.measurement.position[5]
    commanded = -np.inf
    for _ in range(3):      # a slow servo loop: 0.2 s of wall time between its commands
        previous = commanded
        assert d.velocity_command([0, 0, 0, 0, 0, 0.3])[0]
        assert wait_for(lambda p=previous: d.velocity.command_time != p)
        commanded = d.velocity.command_time
        assert wait_for(lambda c=commanded: d.time >= c + TIMEOUT / 2)
        time.sleep(0.2)     # the sim (as fast as possible) would run on meanwhile
        assert commanded + TIMEOUT / 2 <= d.time <= commanded + TIMEOUT / 2 + 0.01, (commanded, d.time)
        assert not d.velocity.stale(d.time)
    assert d.lockstep.waits >= 2 and d.measurement.position[5] > start     # it moved, never braked
    # A zero command (the servo's brake) is not waited for: the sim runs on.
    assert d.velocity_command([0.0] * 6)[0]
    t = d.time
    assert wait_for(lambda: d.time > t + 0.3)


def test_a_command_that_never_comes_costs_one_wait_then_the_arm_brakes(running_driver):
    d = running_driver(0.3)
    assert wait_for(lambda: d._claiming == d.controllers.velocity)
    assert d.velocity_command([0, 0, 0, 0, 0, 0.3])[0]
    assert wait_for(lambda: np.isfinite(d.velocity.command_time))
    commanded = d.velocity.command_time
    assert wait_for(lambda: d.time > commanded + 0.3)     # gave up after 0.3 s wall, ran on
    assert d.lockstep.waits == 1
    assert wait_for(lambda: np.all(np.abs(d.measurement.velocity) < 1e-2))   # stale: braked


def test_without_the_lockstep_the_sim_never_waits(running_driver):
    d = running_driver(0.0)
    assert wait_for(lambda: d._claiming == d.controllers.velocity)
    assert d.velocity_command([0, 0, 0, 0, 0, 0.3])[0]
    assert wait_for(lambda: np.isfinite(d.velocity.command_time))
    commanded = d.velocity.command_time
    assert wait_for(lambda: d.time > commanded + 0.3)
    assert d.lockstep.waits == 0


class HeldWallClock:
    """A wall clock that stands still until moved on (the sim's own clock keeps running)."""

    def __init__(self) -> None:
        self.now = time.monotonic()

    def __call__(self) -> float:
        return self.now


def test_running_free_a_command_expires_in_wall_time_too(running_driver):
    # As fast as it can the sim runs many times real time: a stream's wall-clock latency (here
    # the wall clock held still) must not expire a command after timeout / factor wall s.
    d = running_driver(0.0)
    wall = HeldWallClock()
    d.velocity._wall_clock = wall
    assert wait_for(lambda: d._claiming == d.controllers.velocity)
    assert d.velocity.free_running
    assert d.velocity_command([0, 0, 0, 0, 0, 0.3])[0]
    assert wait_for(lambda: np.isfinite(d.velocity.command_time))
    commanded = d.velocity.command_time
    assert wait_for(lambda: d.time > commanded + 5 * TIMEOUT)      # far past the timeout in sim time
    assert not d.velocity.stale(d.time)
    assert abs(d.measurement.velocity[5] - 0.3) < 0.05              # still moving as commanded
    wall.now += 2 * TIMEOUT                                          # now old in wall time too
    assert wait_for(lambda: d.velocity.stale(d.time))
    assert wait_for(lambda: np.all(np.abs(d.measurement.velocity) < 1e-2))   # braked
