"""Planning the next move of a Sequence while the current one executes (task_trees/behaviours/
plan_ahead.py) over the REAL in-process core (planning library + PyBullet SimDriver). Plans are
counted with the core's PlanStore counters."""
from __future__ import annotations

import math
import time

import py_trees
import pytest
from py_trees.common import Status

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.inprocess.core import InProcessCore
from task_trees.behaviours import plan_ahead
from task_trees.behaviours.move import DoMoveJointPose, DoMoveXYZ

WAIT = 60.0
START = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]
S = GeneralCommanderStates


def _pose(offsets):
    return [s + d for s, d in zip(START, offsets, strict=True)]


@pytest.fixture(scope="module")
def core():
    c = InProcessCore(real_time_factor=4.0, initial_positions=START)
    yield c
    c.shutdown(10.0)


@pytest.fixture
def commander(core):
    gc = GeneralCommander(core, name="plan_ahead_tree", command_timeout=120.0)
    gc.set_scaling(1.0, 1.0)
    assert gc.wait_for_ready_to_move(WAIT)
    assert gc.move_to_joint_pose(START, wait=True).state is S.SUCCEEDED
    gc.reset_state()
    core.move_context.plans.clear()
    yield gc
    gc.abort_move(wait=True, timeout=10.0)


def run(root, timeout=WAIT, on_tick=None):
    deadline = time.monotonic() + timeout
    root.tick_once()
    while root.status == Status.RUNNING:
        assert time.monotonic() < deadline, f"{root.name} still RUNNING after {timeout} s"
        time.sleep(0.01)
        if on_tick is not None:
            on_tick()
        root.tick_once()
    return root.status


def test_the_next_move_of_a_sequence_runs_pre_planned(core, commander):
    store = core.move_context.plans
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]))
    # A relative target (x, y kept): resolved ahead at the first move's planned end pose.
    second = DoMoveXYZ("second", arm_commander=commander, position=[None, None, 0.55])
    root = py_trees.composites.Sequence("moves", memory=True, children=[first, second])
    planned, ahead = store.planned, store.ahead_hits
    assert run(root) == Status.SUCCESS, (first.failure_message, second.failure_message)
    assert store.ahead_hits == ahead + 1, "the second move was not executed from its pre-plan"
    assert store.planned == planned + 2   # the first move, and the second one once (ahead)
    assert abs(commander.pose_in_frame_as_xyzrpy()[2] - 0.55) < 5e-3


def test_a_pre_planned_move_whose_condition_now_says_skip_is_dropped(core, commander):
    store = core.move_context.plans
    flags = {"run": True}
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([-0.3, 0.0, 0.0, 0.0, 0.0, 0.0]))
    skipped = DoMoveJointPose("skipped", lambda: flags["run"], arm_commander=commander,
                              joint_pose=_pose([-0.3, 0.2, 0.0, 0.0, 0.0, 0.0]), plan_ahead=True)
    last = DoMoveJointPose("last", arm_commander=commander, joint_pose=_pose([-0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
    root = py_trees.composites.Sequence("moves", memory=True, children=[first, skipped, last])
    planned = store.planned

    def after_the_offer():   # the condition changes once the move was planned ahead
        if store.planned >= planned + 2:
            flags["run"] = False

    ahead = store.ahead_hits
    assert run(root, on_tick=after_the_offer) == Status.SUCCESS
    assert skipped.status == Status.SUCCESS   # skipped (SUCCESS_IF_FALSE)
    assert commander.current_joint_positions_as_list()[1] == pytest.approx(START[1], abs=1e-2), \
        "the skipped move's pre-plan was executed"
    assert store.ahead_hits == ahead   # neither the dropped pre-plan nor another one ran
    assert commander.current_joint_positions_as_list()[0] == pytest.approx(-0.1, abs=1e-2)


def test_switched_off_nothing_is_planned_ahead(core, commander):
    store = core.move_context.plans
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]))
    second = DoMoveJointPose("second", arm_commander=commander, joint_pose=_pose([0.2, 0.1, 0.0, 0.0, 0.0, 0.0]))
    root = py_trees.composites.Sequence("moves", memory=True, children=[first, second])
    plan_ahead.ENABLED = False
    try:
        ahead = store.ahead_hits
        assert run(root) == Status.SUCCESS
        assert store.ahead_hits == ahead
    finally:
        plan_ahead.ENABLED = True


def test_target_functions_are_called_ahead_only_when_declared_pure(core, commander):
    store = core.move_context.plans
    calls = []

    def target():
        calls.append(len(calls))
        return _pose([0.1, 0.1, 0.0, 0.0, 0.0, 0.0])

    def sequence(**kwargs):
        return py_trees.composites.Sequence("moves", memory=True, children=[
            DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])),
            DoMoveJointPose("second", arm_commander=commander, joint_pose=target, **kwargs)])

    ahead = store.ahead_hits
    assert run(sequence()) == Status.SUCCESS
    assert calls == [0] and store.ahead_hits == ahead   # a function: resolved at its tick only
    assert commander.move_to_joint_pose(START, wait=True).state is S.SUCCEEDED
    commander.reset_state()
    calls.clear()
    assert run(sequence(plan_ahead=True)) == Status.SUCCESS
    assert calls == [0, 1] and store.ahead_hits == ahead + 1
    with pytest.raises(TypeError, match="plan_ahead"):
        DoMoveJointPose("bad", arm_commander=commander, joint_pose=START, plan_ahead="yes")
