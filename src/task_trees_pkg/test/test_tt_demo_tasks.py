"""The demo task set (task_trees.demo.tasks) and the task service over the REAL in-process
commander: parameters bound at tick time, validators naming bad values with nothing moved, and
a cancelled task reported only once the arm is at rest."""
from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.inprocess.core import InProcessCore
from cgras.cell import cell_description
from task_trees.demo import tasks as demo_tasks
from task_trees.manager.task import TaskStates
from task_trees.manager.task_service import TaskService
from task_trees.views import tabulate
from task_trees_testing import wait_until

WAIT = 60.0
START = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
STOW = [0.3, -1.4, 1.4, -1.57, -1.57, 0.0]


@pytest.fixture(scope="module")
def core():
    core = InProcessCore(cell=cell_description(), real_time_factor=4.0, initial_positions=START)
    yield core
    core.shutdown(10.0)


@pytest.fixture
def service(core, tmp_path):
    gc = GeneralCommander(core, name="demo_test", command_timeout=120.0)
    gc.set_scaling(1.0, 1.0)  # tests run at full speed; commanders start at the robot config's 0.1
    assert gc.wait_for_ready_to_move(WAIT)
    assert gc.move_to_joint_pose(START, wait=True).state is GeneralCommanderStates.SUCCEEDED
    gc.reset_state()
    scene_file = tmp_path / "scene.yaml"
    scene_file.write_text(f"named_poses:\n  stow: {STOW}\n")
    manager = demo_tasks.build_demo_manager(gc, name=f"demo_{tmp_path.name[-8:].replace('-', '_')}",
                                            tick_rate_hz=50.0, scene_config=str(scene_file))
    manager.start()
    done = []
    finished = threading.Event()

    def on_done(task, status):
        done.append((status, core.arm_at_rest(1e-3), gc.get_commander_state()))
        finished.set()

    svc = TaskService(manager, on_done=on_done, monitor_rate_hz=50.0, stop_timeout=10.0)
    svc.start()
    svc.gc, svc.done, svc.finished = gc, done, finished
    yield svc
    svc.shutdown(10.0)
    manager.shutdown(10.0)
    gc.abort_move(wait=True, timeout=10.0)


def finish(svc, name, parameters):
    svc.finished.clear()
    task = svc.submit(name, parameters)
    assert svc.finished.wait(WAIT), f"{task} did not complete"
    return task, svc.done[-1][0]


def test_the_tasks_move_the_arm_to_their_parameters(service):
    gc = service.gc
    task, status = finish(service, "MoveNamedPoseTask", '{"named_pose": "stow"}')
    assert status.state == "SUCCEEDED", status.result
    assert np.allclose(gc.current_joint_positions_as_list(), STOW, atol=1e-2)
    task, status = finish(service, "MoveJointTask", '{"joints": [null, null, null, null, null, 0.5]}')
    assert status.state == "SUCCEEDED", status.result
    q = gc.current_joint_positions_as_list()
    assert abs(q[5] - 0.5) < 1e-2 and np.allclose(q[:5], STOW[:5], atol=1e-2)
    z0 = gc.pose_in_frame_as_xyzrpy()[2]
    task, status = finish(service, "MoveXYZTask", f'{{"position": [null, null, {z0 - 0.05}], "cartesian": true}}')
    assert status.state == "SUCCEEDED", status.result
    assert abs(gc.pose_in_frame_as_xyzrpy()[2] - (z0 - 0.05)) < 5e-3
    task, status = finish(service, "MoveSequenceTask", '{"named_poses": ["home", "stow"]}')
    assert status.state == "SUCCEEDED", status.result
    assert np.allclose(gc.current_joint_positions_as_list(), STOW, atol=1e-2)


@pytest.mark.parametrize("name,parameters,fragment", [
    ("MoveNamedPoseTask", '{"named_pose": "nowhere"}', "unknown named pose 'nowhere' (known: home, stow, zero)"),
    ("MoveNamedPoseTask", '{"pose": "home"}', "missing parameter(s) named_pose"),
    ("MoveJointTask", '{"joints": [0, 0, 0]}', "joints: expected a list of 6 numbers or nulls, got [0, 0, 0]"),
    ("MoveJointTask", '{"joints": [0, 0, 0, 0, 0, "x"]}', "joints[5]: expected a finite number or null, got 'x'"),
    ("MoveXYZTask", '{"position": [0.5, 0.1, 1.0], "cartesian": "yes"}', "cartesian: expected true or false"),
    ("MoveSequenceTask", '{"named_poses": ["home", 3]}', "named_poses[1]: expected a pose name, got 3"),
    ("MoveSequenceTask", '{"named_poses": []}', "expected a list of 1 to 4 pose names"),
])
def test_bad_parameters_are_invalid_naming_the_value_and_nothing_moves(service, name, parameters, fragment):
    before = service.gc.get_latest_outcome()
    task, status = finish(service, name, parameters)
    assert status.state == "INVALID" and fragment in status.result, status.result
    after = service.gc.get_latest_outcome()
    assert getattr(after, "command_id", None) == getattr(before, "command_id", None)   # no command issued


def test_a_cancelled_move_is_reported_once_the_arm_is_at_rest(service, core):
    gc = service.gc
    gc.set_max_velocity_scaling_factor(0.25)
    service.finished.clear()
    far = list(START)
    far[0] += 2.5
    task = service.submit("MoveJointTask", f'{{"joints": {far}}}')
    assert wait_until(lambda: max(abs(v) for v in core.joint_states.latest().velocity) > 0.1, WAIT)
    service.cancel(task)
    assert service.finished.wait(WAIT)
    status, at_rest, commander_state = service.done[-1]
    assert status.state == "CANCELLED" and task.get_state() is TaskStates.CANCELLED
    assert at_rest and commander_state is not GeneralCommanderStates.BUSY
    assert abs(gc.current_joint_positions_as_list()[0] - far[0]) > 0.1   # stopped on the way


def test_the_demo_tree_tabulates_its_tasks_with_bound_parameters(service):
    text = tabulate.as_text(service.manager.tree.root)
    for needle in ("task_MoveNamedPoseTask", "DoMoveNamedPose", "named_pose=task.parameters['named_pose']()",
                   "move_xyz_linear", "wants_cartesian", "move_to_pose_3", "ValidateTaskParameters"):
        assert needle in text, needle
