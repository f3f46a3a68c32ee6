"""The commander behaviours and the move library over the REAL in-process GeneralCommander core
(planning library + PyBullet SimDriver in this process, fast real-time factor).

One core serves the module (it takes a few seconds to start); each test gets its own
GeneralCommander on it and starts from the same joint configuration. Arm-stopped checks read the
core's recorded joint states: the last samples must show every joint below 1e-3 rad/s.
"""
from __future__ import annotations

import contextlib
import itertools
import math
import threading
import time

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.inprocess.core import InProcessCore
from cgras.cell import cell_description
from task_trees.behaviours.move import (
    DoMoveDisplaceXYZ,
    DoMoveJointPose,
    DoMoveMultiPose,
    DoMoveMultiXYZ,
    DoMoveNamedPose,
    DoMovePose,
    DoMoveXYZ,
    DoMoveXYZRPY,
    DoRotate,
    DoServo,
)
from task_trees.manager.task import Task, TaskStates
from task_trees.manager.task_manager import TaskManager
from task_trees.scene.model import TaskSceneModel
from task_trees_testing import wait_until

WAIT = 60.0
REST = 1e-3                  # rad/s
POS_TOL = 5e-3               # m
JOINT_TOL = 1e-2             # rad
START = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
_names = itertools.count()

S = GeneralCommanderStates


@pytest.fixture(scope="module")
def core():
    core = InProcessCore(cell=cell_description(), real_time_factor=4.0, initial_positions=START)
    yield core
    core.shutdown(10.0)


@pytest.fixture
def commander(core):
    gc = GeneralCommander(core, name=f"test{next(_names)}", command_timeout=120.0)
    gc.set_scaling(1.0, 1.0)  # tests run at full speed; commanders start at the robot config's 0.1
    assert gc.wait_for_ready_to_move(WAIT)
    outcome = gc.move_to_joint_pose(START, wait=True)
    assert outcome.state is S.SUCCEEDED, outcome
    gc.reset_state()
    yield gc
    gc.abort_move(wait=True, timeout=10.0)


# -- helpers ---------------------------------------------------------------------------------
def run(behaviour: py_trees.behaviour.Behaviour, timeout: float = WAIT, period: float = 0.01) -> Status:
    """Tick `behaviour` (as a root) until it is no longer RUNNING, bounded by `timeout` s."""
    deadline = time.monotonic() + timeout
    behaviour.tick_once()
    while behaviour.status == Status.RUNNING:
        assert time.monotonic() < deadline, f"{behaviour.name} still RUNNING after {timeout} s"
        time.sleep(period)
        behaviour.tick_once()
    return behaviour.status


def xyz(gc) -> np.ndarray:
    return np.array(gc.pose_in_frame_as_xyzrpy()[:3])


def rpy(gc) -> np.ndarray:
    return np.array(gc.pose_in_frame_as_xyzrpy()[3:])


def joints(gc) -> np.ndarray:
    return np.array(gc.current_joint_positions_as_list())


def angle_diff(a, b) -> np.ndarray:
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


def arm_speed(core) -> float:
    sample = core.joint_states.latest()
    return max(abs(v) for v in sample.velocity)


def assert_stopped(core, recording, target_joints=None) -> None:
    """The arm comes to rest (bounded wait) and the recorded joint states end below REST."""
    assert core.wait_until_at_rest(10.0, REST), f"arm still moving at {arm_speed(core)} rad/s"
    samples = recording.stop()
    assert samples, "no joint state recorded"
    assert max(abs(v) for v in samples[-1].velocity) < REST
    assert max(max(abs(v) for v in s.velocity) for s in samples) > 0.05, "the arm never moved"
    if target_joints is not None:   # stopped on the way, not at the target
        assert np.max(np.abs(np.array(samples[-1].position) - np.array(target_joints))) > 0.1


def far_joints(gc) -> list:
    q = gc.current_joint_positions_as_list()
    q[0] += 2.5
    return q


@contextlib.contextmanager
def manager_running(gc, tasks: dict, *, scene=None, priority=(), tick_rate_hz: float = 50.0):
    manager = TaskManager(f"cb{next(_names)}", tick_rate_hz=tick_rate_hz, arm_commander=gc, scene=scene)
    for name, subtree in tasks.items():
        manager.register_task(name, subtree)
    for name, subtree in priority:
        manager.add_priority_branch(name, subtree)
    manager.start()
    try:
        yield manager
    finally:
        assert manager.shutdown(10.0)


SCENE = {
    "named_poses": {"stow": [0.3, -1.4, 1.4, -1.57, -1.57, 0.0]},
    "positions": {"lower": [None, None, 1.15]},
    "rotations": {"tilted": [3.0, 0.0, None]},
    "poses": {"beside": [0.60, 0.25, 1.20, math.pi, 0.0, -math.pi / 2]},
}


# -- every move behaviour: constant, scene name, function ------------------------------------
def test_named_pose_constant_reaches_the_commanders_pose(commander):
    behaviour = DoMoveNamedPose("home", arm_commander=commander, named_pose="home")
    assert run(behaviour) == Status.SUCCESS, behaviour.failure_message
    home = commander.get_named_pose("home")
    assert np.max(angle_diff(joints(commander), [home[n] for n in commander.core.joint_names()])) < JOINT_TOL
    assert commander.get_commander_state() is S.READY   # tidy_up reset the final state


def test_named_pose_from_the_task_scene_and_from_a_function(commander):
    scene = TaskSceneModel(SCENE)
    chosen = {"name": "stow"}
    calls = []

    def pose_name():
        calls.append(chosen["name"])
        return chosen["name"]

    with manager_running(commander, {"T": lambda: DoMoveNamedPose("go", arm_commander=commander,
                                                                  named_pose=pose_name)}, scene=scene) as manager:
        task = manager.submit_task(Task("T"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
        assert np.max(angle_diff(joints(commander), SCENE["named_poses"]["stow"])) < JOINT_TOL
        chosen["name"] = "home"   # tick-time binding: the next run reads the function again
        task = manager.submit_task(Task("T"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
    home = commander.get_named_pose("home")
    assert np.max(angle_diff(joints(commander), [home[n] for n in commander.core.joint_names()])) < JOINT_TOL
    assert calls == ["stow", "home"]   # once per activation, not per tick


def test_joint_pose_partial_target_takes_current_values_afresh_each_run(commander):
    target = [None, None, None, None, None, 0.6]
    behaviour = DoMoveJointPose("wrist", arm_commander=commander, joint_pose=target)
    assert run(behaviour) == Status.SUCCESS, behaviour.failure_message
    q1 = joints(commander)
    assert abs(q1[5] - 0.6) < JOINT_TOL and np.max(angle_diff(q1[:5], START[:5])) < JOINT_TOL
    moved = list(START)
    moved[0] = 0.4
    assert commander.move_to_joint_pose(moved, wait=True).state is S.SUCCEEDED
    commander.reset_state()
    assert run(behaviour) == Status.SUCCESS, behaviour.failure_message
    q2 = joints(commander)
    assert abs(q2[0] - 0.4) < JOINT_TOL and abs(q2[5] - 0.6) < JOINT_TOL   # pan kept from the new state
    assert target == [None, None, None, None, None, 0.6] and behaviour.joint_pose is target


def test_xyz_partial_target_from_the_scene_keeps_current_xy_across_runs(commander):
    scene = TaskSceneModel(SCENE)
    with manager_running(commander, {"T": lambda: DoMoveXYZ("lower", arm_commander=commander,
                                                            position="lower")}, scene=scene) as manager:
        start_xy = xyz(commander)[:2]
        task = manager.submit_task(Task("T"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
        p = xyz(commander)
        assert abs(p[2] - 1.15) < POS_TOL and np.max(np.abs(p[:2] - start_xy)) < POS_TOL
        assert commander.move_displacement(dx=-0.1, wait=True).state is S.SUCCEEDED
        commander.reset_state()
        shifted_xy = xyz(commander)[:2]
        assert commander.move_to_position(z=1.3, wait=True).state is S.SUCCEEDED
        commander.reset_state()
        task = manager.submit_task(Task("T"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
        p = xyz(commander)
        assert abs(p[2] - 1.15) < POS_TOL and np.max(np.abs(p[:2] - shifted_xy)) < POS_TOL
    assert scene.position("lower") == [None, None, 1.15]   # the scene's value was not completed in place


def test_pose_rotation_and_xyzrpy_from_scene_names(commander):
    scene = TaskSceneModel(SCENE)

    def subtree():
        return py_trees.composites.Sequence("poses", memory=True, children=[
            DoMovePose("beside", arm_commander=commander, pose="beside"),
            DoRotate("tilt", arm_commander=commander, rotation="tilted"),
            DoMoveXYZRPY("lower_tilted", arm_commander=commander, position="lower", rotation="tilted"),
        ])

    with manager_running(commander, {"T": subtree}, scene=scene) as manager:
        task = manager.submit_task(Task("T"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
    p, r = xyz(commander), rpy(commander)
    assert np.max(np.abs(p - [0.60, 0.25, 1.15])) < POS_TOL
    assert angle_diff(r[0], 3.0) < 1e-2 and angle_diff(r[1], 0.0) < 1e-2 and angle_diff(r[2], -math.pi / 2) < 1e-2


def test_displacement_with_a_function_and_multi_waypoints_do_not_grow(commander):
    dz = {"value": -0.05}
    down = DoMoveDisplaceXYZ("down", arm_commander=commander, dz=lambda: dz["value"])
    z0 = xyz(commander)[2]
    assert run(down) == Status.SUCCESS, down.failure_message
    assert abs(xyz(commander)[2] - (z0 - 0.05)) < POS_TOL
    dz["value"] = 0.05
    assert run(down) == Status.SUCCESS, down.failure_message
    assert abs(xyz(commander)[2] - z0) < POS_TOL

    base = xyz(commander)
    positions = [[None, None, base[2] - 0.05], [base[0] - 0.05, None, None]]
    multi = DoMoveMultiXYZ("square", arm_commander=commander, positions=positions)
    for _ in range(2):
        assert run(multi) == Status.SUCCESS, multi.failure_message
        assert "move_to_multi_positions(2)" in commander.get_latest_outcome().description
        assert positions == [[None, None, base[2] - 0.05], [base[0] - 0.05, None, None]]
    p = xyz(commander)
    assert abs(p[2] - (base[2] - 0.05)) < POS_TOL and abs(p[0] - (base[0] - 0.05)) < POS_TOL

    pose_now = commander.pose_in_frame_as_xyzrpy()
    poses = [[None, None, pose_now[2] + 0.05, None, None, None], pose_now]
    multi_pose = DoMoveMultiPose("up_and_back", arm_commander=commander, poses=poses)
    for _ in range(2):
        assert run(multi_pose) == Status.SUCCESS, multi_pose.failure_message
        assert "move_to_multi_poses(2)" in commander.get_latest_outcome().description
        assert len(poses) == 2 and poses[0][:2] == [None, None]
    assert np.max(np.abs(xyz(commander) - pose_now[:3])) < POS_TOL


def test_servo_moves_for_its_duration(commander):
    z0 = xyz(commander)[2]
    servo = DoServo("rise", arm_commander=commander, twist=[0.0, 0.0, 0.05, 0.0, 0.0, 0.0], duration=1.0)
    assert run(servo) == Status.SUCCESS, servo.failure_message
    assert 0.02 < xyz(commander)[2] - z0 < 0.08


# -- failures ---------------------------------------------------------------------------------
def test_error_outcomes_are_failures_with_the_commanders_message(commander):
    unknown = DoMoveNamedPose("nowhere", arm_commander=commander, named_pose="nowhere")
    assert run(unknown) == Status.FAILURE
    assert "ABORTED" in unknown.failure_message and "UNKNOWN_NAME" in unknown.failure_message
    assert "'nowhere'" in unknown.failure_message
    far = DoMoveXYZ("far", arm_commander=commander, position=[5.0, 5.0, 5.0])
    assert run(far) == Status.FAILURE
    assert "UNREACHABLE" in far.failure_message and commander.get_commander_state() is S.READY
    assert np.max(angle_diff(joints(commander), START)) < JOINT_TOL   # nothing moved


def test_exception_in_a_bound_function_fails_the_task_and_the_tree_keeps_ticking(commander):
    def broken_target():
        raise ZeroDivisionError("target computation divided by zero")

    with manager_running(commander, {
            "Broken": lambda: DoMoveJointPose("broken", arm_commander=commander, joint_pose=broken_target),
            "Fine": lambda: DoMoveNamedPose("fine", arm_commander=commander, named_pose="home")}) as manager:
        task = manager.submit_task(Task("Broken"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.FAILED
        assert "ZeroDivisionError" in task.result and "divided by zero" in task.result
        ticks = manager.tick_count
        assert manager.wait_for_ticks(5, WAIT) and manager.tick_count > ticks
        nxt = manager.submit_task(Task("Fine"))
        assert nxt.wait_for_completion(WAIT) and nxt.get_state() is TaskStates.SUCCEEDED, nxt.result


# -- interruption -----------------------------------------------------------------------------
def test_interruption_aborts_the_command_without_waiting_for_the_arm(commander, core):
    commander.set_max_velocity_scaling_factor(0.25)
    target = far_joints(commander)
    behaviour = DoMoveJointPose("long", arm_commander=commander, joint_pose=target)
    recording = core.record_joint_states()
    behaviour.tick_once()
    assert behaviour.status == Status.RUNNING
    assert wait_until(lambda: (behaviour.tick_once() or True) and arm_speed(core) > 0.1, WAIT)
    command = behaviour.command_id
    behaviour.stop(Status.INVALID)          # what a preempting tree does
    after_stop = commander.get_outcome(command)
    assert after_stop.state is S.BUSY       # stop() only requested the abort: the arm is still braking
    assert commander.wait_for_busy_end(WAIT) is S.ABORTED
    outcome = commander.get_outcome(command)
    assert outcome.state is S.ABORTED and outcome.error_code is CommanderErrorCode.CANCELLED
    assert_stopped(core, recording, target)


def test_priority_branch_preempts_a_running_move(commander, core):
    commander.set_max_velocity_scaling_factor(0.25)
    active = threading.Event()

    class Gate(py_trees.behaviour.Behaviour):
        """A priority branch: RUNNING while `active` is set, FAILURE otherwise."""

        def update(self):
            return Status.RUNNING if active.is_set() else Status.FAILURE

    target = far_joints(commander)
    with manager_running(commander, {"Long": lambda: DoMoveJointPose("long", arm_commander=commander,
                                                                     joint_pose=target)},
                         priority=[("gate", Gate("gate"))]) as manager:
        recording = core.record_joint_states()
        task = manager.submit_task(Task("Long"))
        assert wait_until(lambda: arm_speed(core) > 0.1, WAIT)
        active.set()
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.ABORTED
        assert "preempted by branch 'gate'" in task.result
        assert commander.wait_for_busy_end(WAIT) is S.ABORTED
        assert commander.get_latest_outcome().error_code is CommanderErrorCode.CANCELLED
        assert_stopped(core, recording, target)


def test_guard_trip_aborts_a_running_move_and_refuses_tasks_until_reset(commander, core):
    commander.set_max_velocity_scaling_factor(0.25)
    target = far_joints(commander)
    with manager_running(commander, {"Long": lambda: DoMoveJointPose("long", arm_commander=commander,
                                                                     joint_pose=target)}) as manager:
        recording = core.record_joint_states()
        task = manager.submit_task(Task("Long"))
        assert wait_until(lambda: arm_speed(core) > 0.1, WAIT)
        manager.trip_guard("test e-stop")
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.GUARD_ABORTED
        assert "test e-stop" in task.result
        assert commander.wait_for_busy_end(WAIT) is S.ABORTED
        assert_stopped(core, recording, target)
        from task_trees.manager.task_manager import TaskRefused
        with pytest.raises(TaskRefused, match="global guard tripped"):
            manager.submit_task(Task("Long"))
        assert manager.reset_guard()


def test_cancel_of_a_moving_task_stops_the_arm(commander, core):
    commander.set_max_velocity_scaling_factor(0.25)
    target = far_joints(commander)
    with manager_running(commander, {"Long": lambda: DoMoveJointPose("long", arm_commander=commander,
                                                                     joint_pose=target)}) as manager:
        recording = core.record_joint_states()
        task = manager.submit_task(Task("Long"))
        assert wait_until(lambda: arm_speed(core) > 0.1, WAIT)
        assert task.cancel(wait=True, timeout=WAIT) is TaskStates.CANCELLED
        assert commander.wait_for_busy_end(WAIT) is S.ABORTED
        assert_stopped(core, recording, target)


def test_functions_may_return_constants_or_scene_names(commander):
    scene = TaskSceneModel(SCENE)
    heights = iter([1.25, 1.10])

    def subtree():
        return py_trees.composites.Sequence("by_function", memory=True, children=[
            DoMovePose("to_beside", arm_commander=commander, pose=lambda: "beside"),
            DoMoveXYZ("to_height", arm_commander=commander, position=lambda: [None, None, next(heights)]),
        ])

    with manager_running(commander, {"T": subtree}, scene=scene) as manager:
        task = manager.submit_task(Task("T"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
        assert np.max(np.abs(xyz(commander) - [0.60, 0.25, 1.25])) < POS_TOL
        task = manager.submit_task(Task("T"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
        assert np.max(np.abs(xyz(commander) - [0.60, 0.25, 1.10])) < POS_TOL
