"""The published BasicTaskTreesManager: an application's own tree ticked in a thread (no commander)."""
from __future__ import annotations

import threading

import py_trees
import pytest

from task_trees.task_trees_manager import BasicTaskTreesManager

WAIT = 10.0


class Counter(py_trees.behaviour.Behaviour):
    def __init__(self, name="counter", fail_at=None):
        super().__init__(name)
        self.count, self.fail_at, self.ticked = 0, fail_at, threading.Event()
        self.terminated = []

    def update(self):
        self.count += 1
        if self.count >= 3:
            self.ticked.set()
        if self.fail_at is not None and self.count >= self.fail_at:
            raise RuntimeError("broken behaviour")
        return py_trees.common.Status.RUNNING

    def terminate(self, new_status):
        self.terminated.append(new_status)


class CountingManager(BasicTaskTreesManager):
    def __init__(self, behaviour):
        super().__init__()
        self.pre = 0
        self._install_bt_and_spin(py_trees.trees.BehaviourTree(behaviour), spin_period_ms=5, startup_wait_sec=0)

    def _pre_tick_handler(self, tree):
        self.pre += 1


def test_the_tree_ticks_until_shutdown_and_then_stops():
    behaviour = Counter()
    manager = CountingManager(behaviour)
    try:
        assert behaviour.ticked.wait(WAIT)
        assert manager.ticking and manager.pre >= 3
        manager.the_blackboard.task = "a task"
        assert manager.the_blackboard.task == "a task"
    finally:
        assert manager.shutdown() is True
    assert not manager.ticking and manager.to_shutdown
    count = behaviour.count
    assert threading.Event().wait(0.1) is False and behaviour.count == count
    assert py_trees.common.Status.INVALID in behaviour.terminated
    manager.spin()      # returns at once after shutdown


def test_a_raising_tick_stops_the_ticking_loudly(caplog):
    behaviour = Counter(fail_at=3)
    manager = CountingManager(behaviour)
    try:
        assert behaviour.ticked.wait(WAIT)
        manager._thread.join(WAIT)
        assert not manager.ticking
        assert "a tick raised" in caplog.text and "broken behaviour" in caplog.text
    finally:
        manager.shutdown()


@pytest.mark.parametrize("bt, period, message", [
    (None, 10, "bt must be a py_trees.trees.BehaviourTree, got None"),
    ("tree", 10, "got 'tree'"),
    ("ok", float("nan"), "spin_period_ms"),
    ("ok", -1, "spin_period_ms"),
])
def test_bad_install_arguments_are_named(bt, period, message):
    manager = BasicTaskTreesManager()
    tree = py_trees.trees.BehaviourTree(Counter()) if bt == "ok" else bt
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        manager._install_bt_and_spin(tree, spin_period_ms=period, startup_wait_sec=0)
    assert not manager.ticking
    manager.shutdown()
