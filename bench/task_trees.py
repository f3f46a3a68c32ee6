"""Benchmark of the task execution layer (task_trees).

Figures:
    * Tick cost of a 100-node tree: a Sequence root over 9 Sequences of 10 ConditionalBehaviours
      each (conditions: a bound method, a dict form with a keyword argument and a list AND of
      both; every node is ticked on every tick), ticked through py_trees' BehaviourTree.tick()
      as the task manager does. Microseconds per tick (median, p95) and per node.
    * Tick cost of the same tree inside the A.3 skeleton of a TaskManager (guard branch, task
      branch, handlers), i.e. what one tick of a manager with that task costs (median).
    * Submit-to-WORKING latency: TaskManager.submit_task() to the task's WORKING transition, for
      a demo task over the REAL in-process GeneralCommander (task_trees.demo_tasks), manager
      ticking at 20 Hz (bounded below by the tick period; target <= one period + 10 ms).
    * Cancel-to-arm-stopped latency: Task.cancel() of a WORKING MoveJointTask while the arm moves
      (joint speed > 0.1 rad/s) to the first recorded joint state with every joint below 1e-3
      rad/s, in wall seconds and in robot (simulated) seconds, with the in-process commander.

Run: scripts/with-env.sh python bench/task_trees.py
"""
from __future__ import annotations

import itertools
import math
import pathlib
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import py_trees  # noqa: E402
from py_trees.common import Status  # noqa: E402

from benchlib import percentile, print_table, write_result  # noqa: E402

from task_trees.behaviours_base import ConditionalBehaviour  # noqa: E402
from task_trees.task import Task, TaskStates  # noqa: E402
from task_trees.task_manager import TaskManager  # noqa: E402

N_TICKS = 3000
REAL_TIME_FACTOR = 4.0
_names = itertools.count()


class _Facts:
    """Condition sources of the benchmark tree (cheap, like reading a cached sensor value)."""

    def __init__(self) -> None:
        self.level = 0.5

    def ready(self) -> bool:
        return True

    def above(self, threshold: float) -> bool:
        return self.level > threshold


def hundred_node_tree() -> py_trees.behaviour.Behaviour:
    facts = _Facts()
    forms = [facts.ready, {"_fn": facts.above, "threshold": 0.1}, [facts.ready, {"_fn": facts.above, "threshold": 0.2}]]
    groups = []
    for g in range(9):
        leaves = [ConditionalBehaviour(f"leaf_{g}_{i}", forms[(g + i) % 3]) for i in range(10)]
        groups.append(py_trees.composites.Sequence(f"group_{g}", memory=False, children=leaves))
    root = py_trees.composites.Sequence("bench_root", memory=False, children=groups)
    assert sum(1 for _ in root.iterate()) == 100
    return root


def bench_tick() -> dict:
    root = hundred_node_tree()
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup()
    times = []
    for _ in range(N_TICKS):
        t0 = time.perf_counter()
        tree.tick()
        times.append(time.perf_counter() - t0)
    assert root.status == Status.SUCCESS
    median = percentile(times, 50) * 1e6
    return {"tick_100_nodes_median_us": median, "tick_100_nodes_p95_us": percentile(times, 95) * 1e6,
            "tick_per_node_median_us": median / 100.0}


def bench_manager_tick() -> dict:
    """One tick of a started TaskManager's tree while a task works in the 100-node subtree (kept
    RUNNING by a decorator), timed by pre/post tick handlers of the manager's own tree."""
    manager = TaskManager(f"bench{next(_names)}", tick_rate_hz=200.0)
    manager.register_task("BenchTask", py_trees.decorators.SuccessIsRunning("keep_running", hundred_node_tree()))
    manager.build()
    durations: list[float] = []
    started: list[float] = []
    manager.tree.add_pre_tick_handler(lambda _tree: started.append(time.perf_counter()))
    manager.tree.add_post_tick_handler(lambda _tree: durations.append(time.perf_counter() - started[-1]))
    manager.start()
    try:
        task = manager.submit_task(Task("BenchTask"))
        deadline = time.monotonic() + 10
        while task.get_state() is not TaskStates.WORKING and time.monotonic() < deadline:
            time.sleep(0.001)
        first = len(durations)
        manager.wait_for_ticks(400, 30.0)
        samples = durations[first:]
        nodes = sum(1 for _ in manager.tree.root.iterate())
        task.cancel(wait=True, timeout=10)
    finally:
        manager.shutdown(10)
    return {"manager_tick_with_100_node_task_median_us": percentile(samples, 50) * 1e6,
            "manager_tick_with_100_node_task_p95_us": percentile(samples, 95) * 1e6,
            "manager_tree_nodes": nodes}


def main() -> None:
    figures = {}
    figures.update(bench_tick())
    figures.update(bench_manager_tick())
    figures.update(bench_commander())
    rows = [(k, v, TARGETS.get(k)) for k, v in figures.items() if not k.startswith("_")]
    write_result("task_trees", figures)
    print_table("task_trees", rows)


TARGETS = {"tick_100_nodes_median_us": "<= 1000", "submit_to_working_median_s": "<= 0.06 (20 Hz tick)",
           "cancel_to_arm_stopped_median_wall_s": "<= 1.0"}


def bench_commander() -> dict:
    raise NotImplementedError("filled in below once the in-process core is available")


if __name__ == "__main__":
    main()
