"""The published task_trees manager interface (issue 11) over OUR TaskManager, with the REAL
in-process UR10 core (planning library + PyBullet SimDriver in this process): subclasses written
as the published demos write them (`TaskTreesManager` / `GuardedTaskTreesManager`,
`_set_initialize_branch`, `_add_priority_branch`, `_add_task_branch`, `_install_bt_and_spin`,
`spin`, `the_blackboard`), `BasicTask(param)`, `submit_task` -> bool, `wait_for_completion()`
without a timeout, and the priority-branch fix: a task started while an idle priority branch
exists runs to SUCCEEDED, and a priority branch whose condition becomes true still pre-empts.
"""
from __future__ import annotations

import logging
import math
import signal
import threading
import time

import numpy as np
import py_trees
import pytest

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.inprocess.core import InProcessCore
from task_trees.behaviours.move import DoMoveJointPose
from task_trees.manager.task import Task
from task_trees.manager.task_manager import TaskManager
from task_trees.states import COMPLETION_STATES, TaskStates
from task_trees.task_trees_manager import BasicTask, GuardedTaskTreesManager, TaskTreesManager
from task_trees_testing import wait_until

WAIT = 60.0
START = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
AWAY = [0.6, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
RESET = [-0.4, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
S = GeneralCommanderStates


@pytest.fixture(scope="module")
def core():
    core = InProcessCore(real_time_factor=4.0, planning_backend="local", initial_positions=START)
    yield core
    core.shutdown(10.0)


@pytest.fixture
def commander(core):
    gc = GeneralCommander(core, name="published", command_timeout=120.0)
    assert gc.wait_for_ready_to_move(WAIT)
    assert gc.move_to_joint_pose(START, wait=True).state is S.SUCCEEDED
    gc.reset_state()
    gc.set_max_velocity_scaling_factor(0.3)
    yield gc
    gc.abort_move(wait=True, timeout=10.0)


def joints_near(gc, target, tol=0.02) -> bool:
    return float(np.max(np.abs(np.array(gc.current_joint_positions_as_list()) - np.array(target)))) < tol


# -- the application classes, written as the published demos write them --------------------------
class MoveAwayTask(BasicTask):
    def __init__(self):
        super(MoveAwayTask, self).__init__()


class MoveToTask(BasicTask):
    """A task whose param is the joint target (published: `super().__init__(named_pose)`)."""

    def __init__(self, joints):
        super(MoveToTask, self).__init__(joints)


class ResetOnRequestManager(TaskTreesManager):
    """timeout_move.py's shape: an init branch, a conditional priority branch, task branches."""

    def __init__(self, arm_commander, spin_period_ms=20):
        super(ResetOnRequestManager, self).__init__(arm_commander)
        self.reset_requested = threading.Event()
        self._set_initialize_branch(py_trees.composites.Sequence("init_branch", memory=True, children=[
            DoMoveJointPose("init_pose", True, arm_commander=self.arm_commander, joint_pose=START)]))
        self._add_priority_branch(py_trees.composites.Sequence("reset_branch", memory=True, children=[
            DoMoveJointPose("reset_pose", self.reset_requested.is_set, arm_commander=self.arm_commander,
                            joint_pose=RESET)]))
        self._add_task_branch(py_trees.composites.Sequence("move_away_branch", memory=True, children=[
            DoMoveJointPose("away", True, arm_commander=self.arm_commander, joint_pose=AWAY),
            DoMoveJointPose("back", True, arm_commander=self.arm_commander, joint_pose=START)]), MoveAwayTask)
        self._add_task_branch(py_trees.composites.Sequence("move_to_branch", memory=True, children=[
            DoMoveJointPose("to_param", True, arm_commander=self.arm_commander,
                            joint_pose=lambda: self.the_blackboard.task.get_param())]), MoveToTask)
        self._install_bt_and_spin(self.bt, spin_period_ms, startup_wait_sec=0.1)


class EStopManager(GuardedTaskTreesManager):
    """estop_move.py's shape: a guarded manager whose task moves far and back."""

    def __init__(self, arm_commander, spin_period_ms=20, guard_reset=True):
        super(EStopManager, self).__init__(arm_commander, guard_reset=guard_reset)
        self._add_task_branch(py_trees.composites.Sequence("move_away_branch", memory=True, children=[
            DoMoveJointPose("away", True, arm_commander=self.arm_commander, joint_pose=AWAY),
            DoMoveJointPose("back", True, arm_commander=self.arm_commander, joint_pose=START)]), MoveAwayTask)
        self._install_bt_and_spin(self.bt, spin_period_ms, startup_wait_sec=0)


def shut(manager) -> None:
    manager.shutdown()
    assert not manager.task_manager.running


# -- the priority-branch fix -----------------------------------------------------------------------
def test_a_task_started_beside_an_idle_priority_branch_runs_to_succeeded(commander):
    before = signal.getsignal(signal.SIGINT)
    manager = ResetOnRequestManager(commander)
    try:
        task = MoveAwayTask()
        started = time.monotonic()
        assert manager.submit_task(task) is True
        assert task.wait_for_completion() is TaskStates.SUCCEEDED, task.result
        print(f"MoveAwayTask (two moves) SUCCEEDED in {time.monotonic() - started:.1f} s")
        assert joints_near(commander, START)
        assert manager.get_submitted_task() is task
        # the priority branch stayed idle: its move never ran
        reset_move = manager.task_manager.skeleton.priority_branches[0].decorated.children[0]
        assert reset_move.command_id is None
        # a task whose param is the target, read through the_blackboard as published programs do
        assert manager.submit_task(to := MoveToTask(AWAY))
        assert to.get_param() == AWAY and to.parameters == {"param": AWAY}
        assert to.wait_for_completion() is TaskStates.SUCCEEDED, to.result
        assert joints_near(commander, AWAY)
    finally:
        shut(manager)
    assert signal.getsignal(signal.SIGINT) == before


def test_the_same_with_our_task_manager_and_a_commander_priority_branch(commander):
    """Our own API: a commander behaviour as a priority branch (FAILURE_IF_FALSE under the root)."""
    request = threading.Event()
    manager = TaskManager("idle_priority", tick_rate_hz=50.0, arm_commander=commander)
    manager.register_task("Away", lambda: py_trees.composites.Sequence("away", memory=True, children=[
        DoMoveJointPose("away", arm_commander=commander, joint_pose=AWAY),
        DoMoveJointPose("back", arm_commander=commander, joint_pose=START)]))
    manager.add_priority_branch("reset", DoMoveJointPose("reset", request.is_set, arm_commander=commander,
                                                         joint_pose=RESET))
    manager.start()
    try:
        task = manager.submit_task(Task("Away"))
        assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED, task.result
    finally:
        assert manager.shutdown(10.0)


def test_a_priority_branch_whose_condition_becomes_true_preempts_the_task(commander, caplog):
    manager = ResetOnRequestManager(commander)
    try:
        assert wait_until(lambda: manager.task_manager.skeleton.init_branch.done, WAIT)
        task = MoveAwayTask()
        assert manager.submit_task(task)
        assert task.wait_for_working() is TaskStates.WORKING
        assert wait_until(lambda: commander.get_commander_state() is S.BUSY, WAIT)
        with caplog.at_level(logging.WARNING, logger="task_trees.published"):
            manager.reset_requested.set()
            assert task.wait_for_completion() is TaskStates.ABORTED
        assert "preempted by branch 'priority_reset_branch'" in task.result
        assert "pre-empts task" in caplog.text
        # the priority branch's own move then runs to the reset pose
        assert wait_until(lambda: joints_near(commander, RESET), WAIT)
        # its condition stays true: the branch keeps running (a no-op move at RESET), and a new
        # task alternates with it as published (the branch steps aside until the task is done)
        # instead of being pre-empted at once
        later = MoveAwayTask()
        assert manager.submit_task(later)
        assert later.wait_for_completion() is TaskStates.SUCCEEDED, later.result
        assert wait_until(lambda: joints_near(commander, RESET), WAIT)   # and then the branch again
        manager.reset_requested.clear()
    finally:
        shut(manager)


# -- submit_task, the_blackboard, spin, install ---------------------------------------------------
def test_submit_task_returns_false_with_the_reason_logged(commander, caplog):
    manager = ResetOnRequestManager(commander)
    try:
        assert not manager.the_blackboard.exists("task")     # published: no task submitted yet
        task = MoveAwayTask()
        assert manager.submit_task(task)
        with caplog.at_level(logging.ERROR, logger="task_trees.published"):
            assert manager.submit_task(MoveAwayTask()) is False
        assert "is SUBMITTED" in caplog.text or "is WORKING" in caplog.text
        assert wait_until(lambda: manager.the_blackboard.exists("task"), WAIT)
        assert manager.the_blackboard.task is task    # the published root key 'task'
        assert py_trees.blackboard.Blackboard.get("/task") is task
        assert task.cancel(wait=True) is True
        assert task.get_state() is TaskStates.CANCELLED and task.get_state() in COMPLETION_STATES
        with caplog.at_level(logging.ERROR, logger="task_trees.published"):
            assert manager.submit_task(task) is False     # a task is submitted once
        assert "cannot be submitted" in caplog.text
        with pytest.raises(TypeError, match="expected a BasicTask"):
            manager.submit_task("MoveAwayTask")
    finally:
        shut(manager)


def test_spin_returns_on_shutdown_and_install_errors_are_clear(commander):
    manager = ResetOnRequestManager(commander)
    spinner = threading.Thread(target=manager.spin, daemon=True)
    spinner.start()
    time.sleep(0.2)
    assert spinner.is_alive()
    shut(manager)
    spinner.join(10.0)
    assert not spinner.is_alive() and manager.to_shutdown

    class Bad(TaskTreesManager):
        pass

    bad = Bad(commander, name="bad_install", handle_sigint=False)
    with pytest.raises(ValueError, match="task_class is required"):
        bad._add_task_branch(py_trees.behaviours.Success("x"))
    with pytest.raises(ValueError, match="pass self.bt"):
        bad._install_bt_and_spin(py_trees.trees.BehaviourTree(py_trees.behaviours.Success("y")))
    bad._set_initialize_branch(py_trees.behaviours.Success("init"))
    with pytest.raises(ValueError, match="once only"):
        bad._set_initialize_branch(py_trees.behaviours.Success("init2"))
    with pytest.raises(ValueError, match="spin_period_ms"):
        bad._install_bt_and_spin(bad.bt, 0)
    with pytest.raises(ValueError, match="arm_commander is required"):
        Bad(None)


# -- GuardedTaskTreesManager: the published polarity -------------------------------------------------
def test_global_guard_false_aborts_the_task_and_latches_until_reset(commander, core):
    manager = EStopManager(commander)
    estop = threading.Event()
    manager.set_global_guard_condition_fn(lambda: not estop.is_set())   # True = all is well (published)
    try:
        task = MoveAwayTask()
        assert manager.submit_task(task)
        assert wait_until(lambda: max(abs(v) for v in core.joint_states.latest().velocity) > 0.1, WAIT)
        estop.set()
        assert task.wait_for_completion() is TaskStates.GUARD_ABORTED
        assert manager.is_global_guard_activated() and manager.global_guard_activated
        assert commander.wait_for_busy_end(WAIT) is S.ABORTED
        assert manager.submit_task(MoveAwayTask()) is False
        assert manager.reset_guard() is False          # the condition is still False
        estop.clear()
        assert manager.task_manager.wait_for_ticks(3, WAIT) and manager.is_global_guard_activated()  # latched
        assert manager.reset_guard() is True and not manager.is_global_guard_activated()
        again = MoveAwayTask()
        assert manager.submit_task(again)
        assert again.wait_for_completion() is TaskStates.SUCCEEDED, again.result
    finally:
        shut(manager)


def test_task_guard_false_aborts_the_task_and_guard_reset_false_rearms(commander):
    manager = EStopManager(commander, guard_reset=False)
    blocked = threading.Event()
    manager.set_task_guard_condition_fn(lambda: not blocked.is_set())
    try:
        task = MoveAwayTask()
        assert manager.submit_task(task)
        assert task.wait_for_working() is TaskStates.WORKING
        blocked.set()
        assert task.wait_for_completion() is TaskStates.GUARD_ABORTED, task.result
        assert manager.is_task_guard_activated() and not manager.is_global_guard_activated()
        assert manager.submit_task(MoveAwayTask()) is False
        blocked.clear()                                   # guard_reset=False: deactivates by itself
        assert wait_until(lambda: not manager.is_task_guard_activated(), WAIT)
        assert commander.wait_for_busy_end(WAIT) in (S.ABORTED, S.READY, S.SUCCEEDED)
        again = MoveAwayTask()
        assert manager.submit_task(again)
        assert again.wait_for_completion() is TaskStates.SUCCEEDED, again.result
    finally:
        shut(manager)
    with pytest.raises(TypeError, match="must be a function"):
        manager.set_global_guard_condition_fn(True)


# -- BasicTask -----------------------------------------------------------------------------------------
def test_basic_task_param_state_and_result_idioms(commander, caplog):
    with caplog.at_level(logging.WARNING, logger="task_trees.published"):
        plain = BasicTask("named_poses.home")
    assert plain.name == "BasicTask" and plain.get_param() == "named_poses.home"
    assert "is the task's param" in caplog.text
    assert BasicTask(name="Named").name == "Named"
    assert MoveAwayTask().name == "MoveAwayTask" and MoveAwayTask().get_time_since_submit() == -1
    assert plain.cancel() is False                       # not submitted (published)
    with pytest.raises(TypeError, match="timeout="):
        plain.wait_for_completion(5.0)

    class SetsItsState(BasicTask):
        pass

    class StateManager(TaskTreesManager):
        """A task branch that reports through the published idioms: it sets task.state/result."""

        def __init__(self, arm_commander):
            super().__init__(arm_commander, handle_sigint=False)
            self._add_task_branch(py_trees.composites.Sequence("report", memory=True, children=[
                py_trees.behaviours.SetBlackboardVariable(name="set_result", variable_name="task.result",
                                                          variable_value="done by the tree", overwrite=True),
                py_trees.behaviours.SetBlackboardVariable(name="set_succeeded", variable_name="task.state",
                                                          variable_value=TaskStates.SUCCEEDED, overwrite=True),
            ]), SetsItsState)
            self._install_bt_and_spin(self.bt, 20, startup_wait_sec=0)

    manager = StateManager(commander)
    try:
        task = SetsItsState()
        assert manager.submit_task(task)
        assert task.wait_for_completion() is TaskStates.SUCCEEDED
        assert task.result == "done by the tree"
        with caplog.at_level(logging.WARNING, logger="task_trees.task"):
            task.state = TaskStates.FAILED                   # completion states are final here
        assert task.state is TaskStates.SUCCEEDED and "refused" in caplog.text
        task.result = "overwritten"
        assert task.result == "overwritten"
    finally:
        shut(manager)
    assert task.update_state(TaskStates.ABORTED) is False


def test_wait_without_timeout_returns_when_the_manager_shuts_down(commander):
    manager = ResetOnRequestManager(commander)
    task = MoveAwayTask()
    assert manager.submit_task(task)
    assert task.wait_for_working() is TaskStates.WORKING
    threading.Timer(0.5, manager.shutdown).start()
    assert task.wait_for_completion() is TaskStates.ABORTED
    assert "shut down" in task.result
    assert wait_until(lambda: manager.to_shutdown, WAIT)
