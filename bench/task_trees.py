"""Benchmark of the task execution layer (task_trees).

Figures:
    * Tick cost of a 100-node tree: a Sequence root over 9 Sequences of 10 ConditionalBehaviours
      each (conditions: a bound method, a dict form with a keyword argument and a list AND of
      both; every node is ticked on every tick), ticked through py_trees' BehaviourTree.tick()
      as the task manager does. Microseconds per tick (median, p95) and per node. In-run
      baseline: the same tree of bare py_trees behaviours whose update() calls the same
      predicates directly (what one would write without ConditionalBehaviour), ticked in
      alternating blocks with the conditional tree in the same process; the figure that leads
      is the ratio of the medians, conditional / bare (target <= 1.2, quiet or loaded); also
      the ratio to a tree of py_trees' Success leaves (no predicate work at all).
    * Tick cost of the same tree inside the A.3 skeleton of a TaskManager (guard branch, task
      branch, handlers), i.e. what one tick of a manager with that task costs (median).
    * Submit-to-WORKING latency: TaskManager.submit_task() to the task's WORKING transition, for
      a demo task over the REAL in-process GeneralCommander (task_trees.demo.tasks), manager
      ticking at 20 Hz, submitted at a random phase of the tick (so about half a period plus
      the tick itself on average; target: median <= 60 ms).
    * Cancel-to-arm-stopped latency: Task.cancel() of a WORKING MoveJointTask while the arm moves
      (joint speed > 0.1 rad/s) to the first recorded joint state with every joint below 1e-3
      rad/s, in wall seconds and in robot (simulated) seconds, with the in-process commander.

Run: scripts/with-env.sh python bench/task_trees.py [--tick-only]
"""
from __future__ import annotations

import itertools
import math
import pathlib
import random
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import py_trees  # noqa: E402
from py_trees.common import Status  # noqa: E402

from benchlib import percentile, print_table, write_result  # noqa: E402


def _import_task_trees_package():
    """This file's name is the package's name: when bench/ is on sys.path (python bench/task_trees.py,
    run_all) `import task_trees` would find this file. Import the real package with bench/ off the
    path, keep its submodules, and leave this module registered under the name it was imported as
    (run_all takes the module from sys.modules); main() re-registers the real package."""
    this = sys.modules.get(__name__)
    saved_path = list(sys.path)
    sys.path[:] = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]
    if __name__ == "task_trees":
        del sys.modules["task_trees"]
    try:
        import task_trees.behaviours.base  # noqa: F401
        import task_trees.demo.tasks  # noqa: F401
        import task_trees.manager.task  # noqa: F401
        import task_trees.manager.task_manager  # noqa: F401
        package = sys.modules["task_trees"]
    finally:
        sys.path[:] = saved_path
        if __name__ == "task_trees" and this is not None:
            sys.modules["task_trees"] = this
    return package


_TASK_TREES = _import_task_trees_package()
ConditionalBehaviour = sys.modules["task_trees.behaviours.base"].ConditionalBehaviour
Task = sys.modules["task_trees.manager.task"].Task
TaskStates = sys.modules["task_trees.manager.task"].TaskStates
TaskManager = sys.modules["task_trees.manager.task_manager"].TaskManager
build_demo_manager = sys.modules["task_trees.demo.tasks"].build_demo_manager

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


def _tree_of(leaf) -> py_trees.behaviour.Behaviour:
    """The benchmark's shape: a root Sequence of 9 Sequences of 10 leaves (100 nodes), leaf (g, i)
    made by ``leaf(name, k)`` with k = (g + i) % 3 choosing one of three condition forms."""
    groups = [py_trees.composites.Sequence(f"group_{g}", memory=False,
                                           children=[leaf(f"leaf_{g}_{i}", (g + i) % 3) for i in range(10)])
              for g in range(9)]
    root = py_trees.composites.Sequence("bench_root", memory=False, children=groups)
    assert sum(1 for _ in root.iterate()) == 100
    return root


def hundred_node_tree() -> py_trees.behaviour.Behaviour:
    facts = _Facts()
    forms = [facts.ready, {"_fn": facts.above, "threshold": 0.1}, [facts.ready, {"_fn": facts.above, "threshold": 0.2}]]
    return _tree_of(lambda name, k: ConditionalBehaviour(name, forms[k]))


class _BareLeaf(py_trees.behaviour.Behaviour):
    """The baseline leaf: a bare py_trees behaviour doing the same work as a ConditionalBehaviour
    of the benchmark tree (its predicates called directly, SUCCESS either way)."""

    def __init__(self, name: str, checks) -> None:
        super().__init__(name)
        self.checks = checks

    def update(self) -> Status:
        for fn, kwargs in self.checks:
            if not fn(**kwargs):
                return Status.SUCCESS
        return Status.SUCCESS


def bare_hundred_node_tree() -> py_trees.behaviour.Behaviour:
    """The baseline: hundred_node_tree() with bare py_trees leaves calling the same predicates."""
    facts = _Facts()
    forms = [[(facts.ready, {})], [(facts.above, {"threshold": 0.1})],
             [(facts.ready, {}), (facts.above, {"threshold": 0.2})]]
    return _tree_of(lambda name, k: _BareLeaf(name, forms[k]))


def success_hundred_node_tree() -> py_trees.behaviour.Behaviour:
    """A second baseline: the same shape with py_trees' own Success leaves (no predicate work)."""
    return _tree_of(lambda name, k: py_trees.behaviours.Success(name))


def bench_tick() -> dict:
    """Conditional and bare trees side by side: blocks of ticks alternate between them, so all
    see the same machine load; medians of the per-tick times, ratio conditional / bare (and
    conditional / a tree of py_trees Success leaves)."""
    trees = {}
    for label, build in (("conditional", hundred_node_tree), ("bare", bare_hundred_node_tree),
                         ("success", success_hundred_node_tree)):
        trees[label] = py_trees.trees.BehaviourTree(build())
        trees[label].setup()
    times: dict[str, list[float]] = {label: [] for label in trees}
    block = 50
    for _ in range(N_TICKS // block):
        for label, tree in trees.items():
            tick, samples = tree.tick, times[label]
            for _ in range(block):
                t0 = time.perf_counter()
                tick()
                samples.append(time.perf_counter() - t0)
    for tree in trees.values():
        assert tree.root.status == Status.SUCCESS
    median = percentile(times["conditional"], 50) * 1e6
    bare = percentile(times["bare"], 50) * 1e6
    return {"tick_ratio_conditional_over_bare": median / bare,
            "tick_100_nodes_median_us": median, "tick_100_nodes_p95_us": percentile(times["conditional"], 95) * 1e6,
            "tick_per_node_median_us": median / 100.0,
            "bare_tick_100_nodes_median_us": bare, "bare_tick_100_nodes_p95_us": percentile(times["bare"], 95) * 1e6,
            "tick_ratio_conditional_over_success_leaves": median / (percentile(times["success"], 50) * 1e6),
            "loadavg_1min": _loadavg()}


def _loadavg() -> float:
    try:
        return float(pathlib.Path("/proc/loadavg").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return math.nan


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
    sys.modules["task_trees"] = _TASK_TREES   # later benchmarks of run_all import the real package
    figures = {}
    figures.update(bench_tick())
    if "--tick-only" not in sys.argv[1:]:
        figures.update(bench_manager_tick())
        figures.update(bench_commander())
    rows = [(k, v, TARGETS.get(k)) for k, v in figures.items() if not k.startswith("_")]
    if "--tick-only" not in sys.argv[1:]:   # a partial run keeps the last full result file
        write_result("task_trees", figures)
    print_table("task_trees", rows)


TARGETS = {"tick_ratio_conditional_over_bare": "<= 1.2 (same run)",
           "tick_100_nodes_median_us": "<= 5000 (10 % of a 20 Hz tick)",
           "submit_to_working_median_s": "<= 0.06 (20 Hz tick)",
           "cancel_to_arm_stopped_median_robot_s": "<= 1.0"}


def bench_commander() -> dict:
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.inprocess.core import InProcessCore
    from cgras.cell import cell_description

    start = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
    core = InProcessCore(cell=cell_description(), real_time_factor=REAL_TIME_FACTOR, initial_positions=start)
    manager = None
    try:
        gc = GeneralCommander(core, name="bench")
        gc.set_scaling(1.0, 1.0)   # as before the config's default scaling (0.1); build_demo_manager sets 0.5 velocity
        gc.wait_for_ready_to_move(60)
        manager = build_demo_manager(gc, name=f"bench{next(_names)}", tick_rate_hz=20.0, velocity_scaling=0.5)
        manager.start()
        rng = random.Random(7)
        latencies = [_submit_to_working(manager, gc, rng) for _ in range(20)]
        stops = [_cancel_to_stopped(manager, gc, core, sign) for sign in (1, -1, 1, -1, 1, -1)]
    finally:
        if manager is not None:
            manager.shutdown(10)
        core.shutdown(10)
    wall = [w for w, _r, _t in stops]
    robot = [r for _w, r, _t in stops]
    to_task = [t for _w, _r, t in stops]
    return {"submit_to_working_median_s": percentile(latencies, 50),
            "submit_to_working_max_s": max(latencies),
            "manager_tick_rate_hz": 20.0,
            "cancel_to_task_cancelled_median_s": percentile(to_task, 50),
            "cancel_to_arm_stopped_median_wall_s": percentile(wall, 50),
            "cancel_to_arm_stopped_max_wall_s": max(wall),
            "cancel_to_arm_stopped_median_robot_s": percentile(robot, 50),
            "sim_real_time_factor": REAL_TIME_FACTOR,
            "cancel_samples": len(stops)}


def _submit_to_working(manager, gc, rng) -> float:
    # A random phase: submitting right after the previous task's last tick would always wait a
    # whole period.
    time.sleep(rng.uniform(0.0, manager.tick_period))
    task = Task("MoveJointTask", {"joints": gc.current_joint_positions_as_list()})
    working = []
    task.add_listener(lambda t: working.append(time.monotonic()) if t.get_state() is TaskStates.WORKING else None)
    t0 = time.monotonic()
    manager.submit_task(task)
    if not task.wait_for_completion(60):
        raise RuntimeError(f"{task} did not complete")
    if not working:
        raise RuntimeError(f"{task} never became WORKING: {task.result}")
    return working[0] - t0


def _cancel_to_stopped(manager, gc, core, sign: int) -> tuple:
    """(wall s, robot s) from Task.cancel() to the first joint state with all |v| < 1e-3, and
    wall s to the task's CANCELLED state."""
    q = gc.current_joint_positions_as_list()
    q[0] += sign * 2.5
    task = manager.submit_task(Task("MoveJointTask", {"joints": q}))
    deadline = time.monotonic() + 60
    while max(abs(v) for v in core.joint_states.latest().velocity) < 0.3:
        if time.monotonic() > deadline or task.is_complete():
            raise RuntimeError(f"the arm did not reach 0.3 rad/s: {task}")
        time.sleep(0.005)
    stopped: list = []

    def on_sample(sample) -> None:
        if not stopped and max(abs(v) for v in sample.velocity) < 1e-3:
            stopped.append((time.monotonic(), sample.time))

    remove = core.joint_states.add_listener(on_sample)
    try:
        robot_t0 = core.robot_time()
        t0 = time.monotonic()
        task.cancel()
        if not task.wait_for_completion(60) or task.get_state() is not TaskStates.CANCELLED:
            raise RuntimeError(f"cancel failed: {task} {task.result}")
        t_task = time.monotonic() - t0
        while not stopped and time.monotonic() - t0 < 30:
            time.sleep(0.002)
    finally:
        remove()
    if not stopped:
        raise RuntimeError("the arm did not come to rest within 30 s of the cancel")
    gc.wait_for_busy_end(30)
    return stopped[0][0] - t0, stopped[0][1] - robot_t0, t_task


if __name__ == "__main__":
    main()
