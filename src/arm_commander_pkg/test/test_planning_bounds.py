"""Every planning request is bounded and every long computation is cancellable (issue 10, 4a).

Real parts throughout: the UR10 model (Pinocchio), OMPL in a real planning worker process, the
CGRAS cell. Bounds: the inputs of the issue (a waypoint or displacement 1e6 m away, a cartesian
step of 1e-9 m, a planning time of 1e9 s, too many waypoints) are refused with an error naming
the value and the bound, without a request reaching the worker. Cancels: a cancelled long plan
returns, a worker that does not poll its cancel (stopped with SIGSTOP) is killed and replaced,
and the next request is served. Measured latencies are printed (``-s``) for the record; the
asserted bounds are generous (shared machine), the design target is 0.5 s.
"""
from __future__ import annotations

import os
import pathlib
import signal
import statistics
import threading
import time

import numpy as np
import pytest

from arm_commander.api.poses import TargetError
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode as C
from arm_commander.geometry.transforms import make_transform
from arm_commander.moves.backends import CancelToken
from arm_commander.moves.move_group import MoveError, MoveGroup
from arm_commander.moves.timing import time_path
from arm_commander.planning.cartesian import CartesianStatus, compute_cartesian_path
from arm_commander.planning.collision import Box
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.planner import JointGoal, PlannerOptions, PlanStatus, PoseGoal
from arm_commander.planning.worker import PlanningWorker
from arm_commander.validation.planning_limits import (
    MAX_CARTESIAN_STEPS,
    MAX_PLANNING_TIME,
    MAX_WAYPOINTS,
    MIN_CARTESIAN_STEP,
)
from cgras.cell import cell_description

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = str(ROOT / "config" / "robots" / "ur10_camera.yaml")
CELL = str(ROOT / "config" / "cgras_cell.yaml")
START = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
Q_OVER_TANK = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])
DOWN = np.diag([1.0, -1.0, -1.0])
TARGET = make_transform((0.75, 0.1, 0.85), DOWN)
QUICK = 5.0  # s: a refusal or a cancel must come well within this (measured: milliseconds / < 0.5 s)
TRIES = 10


def disconnected_goal():
    q = Q_OVER_TANK.copy()
    q[1] += 2 * np.pi  # another connected component of free space: the search runs to its limit
    return q


def report(what, latencies):
    print(f"\n[latency] {what}: median {statistics.median(latencies) * 1000:.0f} ms, max "
          f"{max(latencies) * 1000:.0f} ms over {len(latencies)} tries "
          f"({', '.join(f'{x * 1000:.0f}' for x in latencies)} ms)")


# ------------------------------------------------------------------ the request (API) bounds
@pytest.mark.parametrize("make, needles", [
    (lambda: MoveRequest.named("home", planning_time=1e9), ["planning_time", "1e+09", "60"]),
    (lambda: MoveRequest.position(z=1.0, cartesian=True, cartesian_step=1e-9), ["cartesian_step", "1e-09", "0.0001"]),
    (lambda: MoveRequest.multi_positions([[0.5, 0.1, 1.0]] * (MAX_WAYPOINTS + 1)), ["1001", "1000"]),
    (lambda: MoveRequest.multi_poses([[0.5, 0.1, 1.0, 0.0, 0.0, 0.0]] * (MAX_WAYPOINTS + 1)), ["1001", "1000"]),
])
def test_request_bounds_name_the_value_and_the_bound(make, needles):
    with pytest.raises(TargetError) as info:
        make()
    for needle in needles:
        assert needle in str(info.value), (needle, str(info.value))


def test_requests_at_the_bounds_are_accepted():
    MoveRequest.named("home", planning_time=MAX_PLANNING_TIME)
    MoveRequest.displacement_of(dz=0.1, cartesian_step=MIN_CARTESIAN_STEP)
    assert len(MoveRequest.multi_positions([[0.5, 0.1, 1.0]] * MAX_WAYPOINTS).targets) == MAX_WAYPOINTS


def test_planner_options_bound_the_time_limit(robot):
    with pytest.raises(InvalidInputError, match="time_limit.*maximum of 60"):
        PlannerOptions(time_limit=1e9).validated()
    assert PlannerOptions(time_limit=MAX_PLANNING_TIME).validated().time_limit == 60.0


# ------------------------------------------------------------------ the planning library's bounds
def test_cartesian_library_refuses_huge_paths_before_a_step(scene, robot):
    q = Q_OVER_TANK
    T = robot.frame_pose(q)
    far, metre = T.copy(), T.copy()
    far[0, 3] += 1e6
    metre[2, 3] -= 1.0
    cases = [(dict(waypoints=[far]), ["interpolation steps", str(MAX_CARTESIAN_STEPS)]),
             (dict(waypoints=[metre], eef_step=MIN_CARTESIAN_STEP), ["10000 interpolation steps", "0.0001"]),
             (dict(waypoints=[metre], eef_step=1e-9), ["eef_step", "1e-09", "0.0001"]),
             (dict(waypoints=[T] * (MAX_WAYPOINTS + 1)), ["1001 waypoints", "1000"])]
    for kwargs, needles in cases:
        t0 = time.perf_counter()
        with pytest.raises(InvalidInputError) as info:
            compute_cartesian_path(scene, q, **kwargs)
        elapsed = time.perf_counter() - t0
        print(f"\n[refusal] library {needles[0]!r}: {elapsed * 1000:.1f} ms")
        assert elapsed < QUICK
        for needle in needles:
            assert needle in str(info.value), (needle, str(info.value))


# ------------------------------------------------------------------ the move pipeline's bounds
@pytest.fixture(scope="module")
def mg():
    group = MoveGroup.from_robot_config(CONFIG, cell_description(CELL), backend="worker")
    yield group
    group.close()


def _zigzag(p, count):
    """``count`` reachable waypoints alternating 0.4 m apart (a 0.4 * count m long path)."""
    return [[p[0], p[1] + (0.2 if i % 2 else -0.2), p[2]] for i in range(count)]


def test_move_group_refuses_the_issue_inputs_before_planning(mg):
    p = mg.frame_pose("ee_tip", None, START)[:3, 3]
    worker = mg.backend.worker
    cases = [
        (MoveRequest.multi_positions([[1e6, 0.0, 1.0]]), C.UNREACHABLE, ["1000000", "unreachable", "reach of 1.902"]),
        (MoveRequest.displacement_of(dx=1e6), C.UNREACHABLE, ["unreachable", "reach of 1.902"]),
        (MoveRequest.displacement_of(dx=1e6, cartesian=False), C.UNREACHABLE, ["unreachable", "reach"]),
        (MoveRequest.position(1e6, 0.0, 1.0), C.UNREACHABLE, ["1000000", "unreachable"]),
        (MoveRequest.multi_positions(_zigzag(p, 120)), C.INVALID_INPUT,
         ["m long, more than the maximum of 20 x the arm's reach"]),
        (MoveRequest.displacement_of(dz=-0.6, cartesian_step=1e-4), C.INVALID_INPUT,
         ["6000 interpolation steps", "maximum of 5000"]),
    ]
    for request, code, needles in cases:
        sent = worker.requests_sent
        t0 = time.perf_counter()
        with pytest.raises(MoveError) as info:
            mg.plan_move(request, START)
        elapsed = time.perf_counter() - t0
        print(f"\n[refusal] {request.description[:60]}: {elapsed * 1000:.1f} ms: {info.value.message[:120]}")
        assert info.value.code is code, info.value.message
        for needle in needles:
            assert needle in info.value.message, (needle, info.value.message)
        assert worker.requests_sent == sent, "the planning worker was asked"
        assert elapsed < QUICK
    # Within the bounds the same kinds plan.
    assert mg.plan_move(MoveRequest.displacement_of(dz=-0.05, cartesian_step=1e-3), START).fraction == 1.0
    assert worker.requests_sent > 0


def test_cancel_of_a_long_plan_in_the_move_group(mg):
    """A 60 s RRTstar plan (optimising to its limit) around a box that blocks the direct path,
    cancelled: the move ends CANCELLED at once, and the next move plans."""
    far = [-1.0, -1.3, 1.3, -1.5708, -1.5708, 0.0]
    free = mg.plan_move(MoveRequest.joint(far), START)
    mid = mg.frame_pose("ee_tip", None, free.trajectory.positions[len(free.trajectory) // 2])[:3, 3]
    mg.add_object("wall", Box((0.14, 0.14, 0.14)), make_transform(mid), None, START)
    latencies = []
    try:
        for _ in range(TRIES):
            token = CancelToken()
            at = []
            timer = threading.Timer(0.4, lambda tok=token, at=at: (at.append(time.perf_counter()), tok.set()))
            timer.start()
            with pytest.raises(MoveError) as info:
                mg.plan_move(MoveRequest.joint(far, planner="RRTstar", planning_time=60.0), START, token)
            latencies.append(time.perf_counter() - at[0])
            timer.join()
            assert info.value.code is C.CANCELLED, info.value.message
            assert latencies[-1] < QUICK
        report(f"move group: cancel of a 60 s RRTstar plan ({mg.backend.worker.restarts} worker kills)", latencies)
        assert mg.plan_move(MoveRequest.joint(far), START).method == "planner"  # around the wall
    finally:
        mg.remove_object("wall")


def test_cancel_of_a_long_cartesian_path_in_the_move_group(mg):
    """A cartesian path at the step limit (5,000 steps of 0.1 mm, ~15 s of IK), cancelled."""
    latencies = []
    for _ in range(3):
        token = CancelToken()
        at = []
        timer = threading.Timer(0.4, lambda tok=token, at=at: (at.append(time.perf_counter()), tok.set()))
        timer.start()
        with pytest.raises(MoveError) as info:
            mg.plan_move(MoveRequest.displacement_of(dz=-0.45, cartesian_step=1e-4), START, token)
        latencies.append(time.perf_counter() - at[0])
        timer.join()
        assert info.value.code is C.CANCELLED, info.value.message
        assert latencies[-1] < QUICK
    report(f"move group: cancel of a 4,500-step cartesian path ({mg.backend.worker.restarts} worker kills so far)",
           latencies)


def test_the_timing_stage_polls_the_cancel(mg):
    path = np.linspace(START, START + 0.3, 400)
    with pytest.raises(MoveError) as info:
        time_path(mg.robot, path, MoveRequest.joint(list(START)), "ee_tip", lambda traj: None, cancelled=lambda: True)
    assert info.value.code is C.CANCELLED


# ------------------------------------------------------------------ the worker: cancel, kill, restart
@pytest.fixture()
def worker(config, robot):
    scene = config.planning_scene(robot)
    scene.add_box("floor", (4.0, 4.0, 0.02), make_transform((0, 0, -0.01)))
    w = PlanningWorker(robot, scene)
    yield w
    w.close()


def _cancel_after(delay, event, at, before=None):
    def fire():
        if before is not None:
            before()
        at.append(time.perf_counter())
        event.set()
    timer = threading.Timer(delay, fire)
    timer.start()
    return timer


def test_cancel_of_a_long_plan_in_the_worker(worker):
    latencies = []
    for _ in range(TRIES):
        event, at = threading.Event(), []
        timer = _cancel_after(0.3, event, at)
        result = worker.plan(Q_OVER_TANK, JointGoal(disconnected_goal()), time_limit=MAX_PLANNING_TIME, cancel=event)
        latencies.append(time.perf_counter() - at[0])
        timer.join()
        assert result.status is PlanStatus.CANCELLED and result.reason == "cancelled"
        assert latencies[-1] < QUICK
    report("worker: cancel of a 60 s plan (polled by OMPL)", latencies)
    assert worker.restarts == 0 and worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).success


def test_a_worker_that_does_not_poll_is_killed_replaced_and_serves_the_next_request(worker):
    latencies, restarts = [], []
    for i in range(5):
        pid = worker.pid
        event, at = threading.Event(), []
        # SIGSTOP: the worker is busy in a way that never polls the cancel (a stuck computation).
        timer = _cancel_after(0.3, event, at, before=lambda pid=pid: os.kill(pid, signal.SIGSTOP))
        if i % 2:
            start = worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).path[-1]
            result = worker.cartesian_path(start, [TARGET @ make_transform((0.0, 0.0, 0.3))], eef_step=1e-4,
                                           cancel=event)
            assert result.status is CartesianStatus.CANCELLED, result
        else:
            result = worker.plan(Q_OVER_TANK, JointGoal(disconnected_goal()), time_limit=MAX_PLANNING_TIME,
                                 cancel=event)
            assert result.status is PlanStatus.CANCELLED, result
        latencies.append(time.perf_counter() - at[0])
        timer.join()
        reason = result.stop_reason if i % 2 else result.reason
        assert "replaced" in reason and latencies[-1] < QUICK
        t0 = time.perf_counter()
        served = worker.plan(Q_OVER_TANK, PoseGoal(TARGET))  # waits for the replacement (its own timeout)
        restarts.append(time.perf_counter() - t0)
        assert served.success and worker.pid != pid and worker.restarts == i + 1
    report("worker: cancel of a stuck (SIGSTOPped) worker, kill included", latencies)
    report("worker: next request served after the kill (background restart)", restarts)
