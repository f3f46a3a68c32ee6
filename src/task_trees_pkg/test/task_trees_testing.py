"""Real (non-commander) behaviours and helpers for the task_trees tests.

They exercise the ConditionalBehaviour machinery; none stands in for a GeneralCommander. The
commander tests share `ur10_core`: the real in-process core (planning library + PyBullet).
"""
from __future__ import annotations

import math
import threading
import time
from typing import Callable, Optional

import py_trees
from py_trees.common import Status

from task_trees.behaviours.base import ConditionalBehaviour


class Work(ConditionalBehaviour):
    """RUNNING for `ticks` ticks then SUCCESS (ticks=None: RUNNING until `release` is set, then
    SUCCESS). Counts activations and records every terminate() status."""

    def __init__(self, name: str, condition_fn=True, policy=None, *, ticks: Optional[int] = 2,
                 release: Optional[threading.Event] = None, log: Optional[list] = None, **kwargs) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.ticks = ticks
        self.release = release
        self.log = log if log is not None else []
        self.activations = 0
        self.terminations: list[Status] = []
        self._count = 0

    def initialise(self) -> None:
        super().initialise()
        self._count = 0

    def update_when_satisfied(self) -> Status:
        if self._count == 0:
            self.activations += 1
            self.log.append(self.name)
        self._count += 1
        if self.ticks is not None:
            return Status.SUCCESS if self._count > self.ticks else Status.RUNNING
        return Status.SUCCESS if self.release is not None and self.release.is_set() else Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        self.terminations.append(new_status)


class Boom(py_trees.behaviour.Behaviour):
    """A plain py_trees behaviour (not conditional) whose update raises: the tick thread must survive."""

    def update(self) -> Status:
        raise RuntimeError("boom in a plain behaviour")


def wait_until(predicate: Callable[[], bool], timeout: float = 10.0, interval: float = 0.01) -> bool:
    """Poll `predicate` until true or `timeout` s; True if it became true."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return predicate()


def tick(root: py_trees.behaviour.Behaviour, times: int = 1) -> Status:
    for _ in range(times):
        root.tick_once()
    return root.status


#: The UR10's joint positions the commander tests start from (the in-process core's default arm).
UR10_START = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]


def ur10_core():
    """A module fixture's body (``core = pytest.fixture(scope="module", name="core")(ur10_core)``):
    the real in-process core at UR10_START, 4x real time, shut down after the module."""
    from arm_commander.inprocess.core import InProcessCore

    with InProcessCore(real_time_factor=4.0, initial_positions=UR10_START) as core:
        yield core
