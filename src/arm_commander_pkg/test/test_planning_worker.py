"""Planning in a worker process: plans, follows scene changes, cancels, survives a crash."""
from __future__ import annotations

import os
import signal
import threading

import numpy as np
import pytest

from arm_commander.geometry.transforms import make_transform
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.planner import JointGoal, MotionPlanner, PlanStatus, PoseGoal
from arm_commander.planning.worker import PlanningWorker, PlanningWorkerError, RobotSpec

DOWN = np.diag([1.0, -1.0, -1.0])
Q_OVER_TANK = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])
TARGET = make_transform((0.75, 0.1, 0.85), DOWN)  # camera over the tank, looking down


@pytest.fixture()
def scene(config, robot):
    """A floor only, not the conftest's cell scene."""
    s = config.planning_scene(robot)
    s.add_box("floor", (4.0, 4.0, 0.02), make_transform((0, 0, -0.01)))
    return s


@pytest.fixture()
def worker(robot, scene):
    w = PlanningWorker(robot, scene)
    yield w
    w.close()


def disconnected_goal():
    q = Q_OVER_TANK.copy()
    q[1] += 2 * np.pi  # another connected component of free space: the search cannot succeed
    return q


def test_robot_spec_rebuilds_the_same_model(robot):
    again = RobotSpec.from_robot(robot).build()
    assert again.joint_names == robot.joint_names and again.end_effector_link == robot.end_effector_link
    np.testing.assert_array_equal(again.lower, robot.lower)
    np.testing.assert_array_equal(again.acceleration_limits, robot.acceleration_limits)


def test_worker_plans_like_the_library(worker, scene, robot):
    assert worker.is_alive and worker.ping() == worker.pid != os.getpid()
    result = worker.plan(Q_OVER_TANK, PoseGoal(TARGET))
    assert result.success, result.reason
    np.testing.assert_allclose(robot.frame_pose(result.path[-1]), TARGET, atol=1e-6)
    local = MotionPlanner(scene).plan(Q_OVER_TANK, PoseGoal(TARGET))
    np.testing.assert_allclose(result.path[-1], local.path[-1], atol=1e-9)  # same IK, same goal choice


def test_worker_under_a_process_wide_socket_timeout(robot, scene):
    """rospy.init_node sets socket.setdefaulttimeout(60): sockets made after it are non-blocking
    at the descriptor, which the worker's child shares; its first empty read then failed with
    EAGAIN and it quit (every plan in the commander node: 'planning worker died')."""
    import socket

    old = socket.getdefaulttimeout()
    socket.setdefaulttimeout(60.0)
    try:
        w = PlanningWorker(robot, scene)
    finally:
        socket.setdefaulttimeout(old)
    try:
        threading.Event().wait(0.5)      # the child is idle in its first read
        assert w.ping() == w.pid
        result = w.plan(Q_OVER_TANK, PoseGoal(TARGET))
        assert result.success, result.reason
        assert w.restarts == 0
    finally:
        w.close()


def test_worker_follows_scene_changes(worker, scene):
    assert worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).success
    scene.add_sphere("buoy", 0.08, TARGET[:3, 3])
    result = worker.plan(Q_OVER_TANK, PoseGoal(TARGET))
    assert result.status is PlanStatus.INVALID_GOAL and "buoy" in result.reason
    scene.remove_object("buoy")
    assert worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).success


def test_cartesian_path_in_the_worker(worker, robot):
    q = worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).path[-1]
    result = worker.cartesian_path(q, [TARGET @ make_transform((0.0, 0.0, 0.1))])
    assert result.success and result.fraction == 1.0


def test_cancel_from_another_thread(worker, scene):
    assert scene.is_state_valid(disconnected_goal()).valid
    timer = threading.Timer(0.3, worker.cancel)
    timer.start()
    result = worker.plan(Q_OVER_TANK, JointGoal(disconnected_goal()), time_limit=60.0)
    timer.cancel()
    assert result.status is PlanStatus.CANCELLED and result.reason == "cancelled"
    assert worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).success  # the next request is not cancelled


def test_per_request_cancel_set_before_the_request(worker):
    event = threading.Event()
    event.set()  # already set: this request ends at once, the next one is unaffected
    result = worker.plan(Q_OVER_TANK, JointGoal(disconnected_goal()), time_limit=60.0, cancel=event)
    assert result.status is PlanStatus.CANCELLED
    assert worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).success


def test_reply_deadline_turns_into_timeout(worker):
    result = worker.plan(Q_OVER_TANK, JointGoal(disconnected_goal()), time_limit=60.0, timeout=0.5)
    assert result.status is PlanStatus.TIMEOUT and "no reply within" in result.reason


def test_crash_during_a_request_is_reported_and_the_worker_restarts(worker):
    pid = worker.pid
    threading.Timer(0.3, os.kill, (pid, signal.SIGKILL)).start()
    with pytest.raises(PlanningWorkerError, match="died"):
        worker.plan(Q_OVER_TANK, JointGoal(disconnected_goal()), time_limit=60.0)
    assert worker.restarts == 1 and worker.pid != pid
    assert worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).success


def test_bad_input_is_raised_in_the_parent(worker):
    with pytest.raises(InvalidInputError, match="expected 6"):
        worker.plan([0.0, 1.0], PoseGoal(TARGET))
    with pytest.raises(InvalidInputError, match="gripper"):
        worker.plan(Q_OVER_TANK, PoseGoal(TARGET, link="gripper"))
    assert worker.plan(Q_OVER_TANK, PoseGoal(TARGET)).success


def test_fork_is_refused(robot):
    with pytest.raises(InvalidInputError, match="fork"):
        PlanningWorker(robot, start_method="fork")


# A program written like the published examples: everything at module level, no main guard.
MODULE_LEVEL_SCRIPT = '''
from arm_commander.api.general_commander import GeneralCommander
from arm_commander.inprocess.core import InProcessCore

core = InProcessCore(cell=None, real_time_factor=0.0)
commander = GeneralCommander(core)
assert commander.wait_for_ready_to_move(60.0)
print("backend", type(core.move_group.backend).__name__, flush=True)
outcome = commander.move_to_joint_pose([0.2, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
print("outcome", outcome.state.name, outcome.message, flush=True)
core.shutdown()
'''


def test_a_script_that_builds_a_commander_at_module_level(tmp_path):
    """The worker does not re-import the script's __main__ (multiprocessing's spawn did: the
    worker built a commander of its own and the script's start failed with PlanningWorkerError)."""
    import subprocess
    import sys
    import time

    script = tmp_path / "module_level_move.py"
    script.write_text(MODULE_LEVEL_SCRIPT)
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=180)
    print(f"script ran {time.monotonic() - t0:.1f} s wall, exit {done.returncode}")
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    assert "outcome SUCCEEDED" in done.stdout, done.stdout[-2000:]
    assert "backend WorkerBackend" in done.stdout and "PlanningWorkerError" not in done.stderr
