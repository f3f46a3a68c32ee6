"""Planning the next move of a Sequence while the current one executes (task_trees/behaviours/
plan_ahead.py) over the REAL in-process core (planning library + PyBullet SimDriver). Plans are
counted with the core's PlanStore counters."""
from __future__ import annotations

import time

import py_trees
import pytest
from py_trees.common import Status

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from task_trees.behaviours import plan_ahead
from task_trees.behaviours.move import DoMoveJointPose, DoMoveXYZ
from task_trees.behaviours.utility import SimDetachObject
from task_trees_testing import UR10_START, ur10_core

WAIT = 60.0
START = UR10_START
S = GeneralCommanderStates


def _pose(offsets):
    return [s + d for s, d in zip(START, offsets, strict=True)]


core = pytest.fixture(scope="module", name="core")(ur10_core)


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


def test_a_behaviour_that_is_not_a_move_ends_the_look_ahead_and_never_runs_early(core, commander):
    """A detach (and removal) of a held tool between two moves: the look-ahead stops at it (the move
    after it is planned at its own tick), and the detach happens at its own tick, after the first
    move, once."""
    store = core.move_context.plans
    commander.add_box_to_scene("ahead_tool", [0.05, 0.05, 0.05], [0.0, 0.0, 0.0], [0, 0, 0],
                               reference_frame=commander.get_end_effector_link())
    commander.attach_object_to_end_effector("ahead_tool")
    detach = SimDetachObject("detach", arm_commander=commander, object_name="ahead_tool", to_remove=True)
    attached_when_detached = []
    original = detach.update_when_ready

    def watched():
        attached_when_detached.append((commander.get_commander_state(), list(commander.list_attached_object_names())))
        return original()
    detach.update_when_ready = watched
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([0.25, 0.0, 0.0, 0.0, 0.0, 0.0]))
    last = DoMoveJointPose("last", arm_commander=commander, joint_pose=_pose([0.25, 0.15, 0.0, 0.0, 0.0, 0.0]))
    root = py_trees.composites.Sequence("moves", memory=True, children=[first, detach, last])
    ahead = store.ahead_hits
    try:
        assert run(root) == Status.SUCCESS, (first.failure_message, detach.failure_message, last.failure_message)
        assert len(attached_when_detached) == 1, attached_when_detached       # called once, at its tick
        assert attached_when_detached[0][1] == ["ahead_tool"], attached_when_detached
        assert store.ahead_hits == ahead        # nothing after the first move was planned ahead
        assert commander.list_attached_object_names() == [] and "ahead_tool" not in commander.list_object_names()
    finally:
        if "ahead_tool" in commander.list_attached_object_names():
            commander.detach_object_from_end_effector("ahead_tool")
        if "ahead_tool" in commander.list_object_names():
            commander.remove_object("ahead_tool")


def test_the_commander_refuses_world_changes_while_planning_ahead(commander):
    end = commander.current_joint_positions_as_list()
    before = (commander.list_object_names(), commander.list_custom_transforms(), commander.list_named_poses())
    with commander.planning_ahead(end):
        with pytest.raises(RuntimeError, match="add_box_to_scene: not while planning ahead"):
            commander.add_box_to_scene("early", [0.1, 0.1, 0.1], [0.5, 0.0, 0.5], [0, 0, 0])
        with pytest.raises(RuntimeError, match="add_custom_transform: not while planning ahead"):
            commander.add_custom_transform("early_frame", [0.5, 0.0, 0.5], [0, 0, 0])
        with pytest.raises(RuntimeError, match="add_named_pose: not while planning ahead"):
            commander.add_named_pose("early_pose", end)
        with pytest.raises(RuntimeError, match="reset_state: not while planning ahead"):
            commander.reset_state()
    assert (commander.list_object_names(), commander.list_custom_transforms(), commander.list_named_poses()) == before
    commander.add_named_pose("after_the_block", end)     # outside the block: as always
    commander.forget_named_pose("after_the_block")


class _Mark(py_trees.behaviour.Behaviour):
    """A behaviour that neither moves the arm nor changes the scene (declared transparent): records
    the commander's state and the arm's joints at each of its ticks."""

    plan_ahead_transparent = True

    def __init__(self, name, commander):
        super().__init__(name)
        self.commander = commander
        self.seen = []

    def update(self):
        self.seen.append((self.commander.get_commander_state(), self.commander.current_joint_positions_as_list()))
        return Status.SUCCESS


def test_the_look_ahead_passes_transparent_behaviours_and_the_end_of_a_sequence(core, commander):
    store = core.move_context.plans
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]))
    mark = _Mark("mark", commander)
    last = DoMoveJointPose("last", arm_commander=commander, joint_pose=_pose([0.2, 0.15, 0.0, 0.0, 0.0, 0.0]))
    inner = py_trees.composites.Sequence("inner", memory=True, children=[first, mark])
    root = py_trees.composites.Sequence("outer", memory=True, children=[inner, last])
    ahead = store.ahead_hits
    assert run(root) == Status.SUCCESS, (first.failure_message, last.failure_message)
    assert store.ahead_hits == ahead + 1, "the move after the transparent behaviour was not planned ahead"
    assert len(mark.seen) == 1, mark.seen   # ticked once, at its own turn: after the first move ended
    state, q = mark.seen[0]
    assert state is not S.BUSY and q[0] == pytest.approx(START[0] + 0.2, abs=1e-2) and \
        q[1] == pytest.approx(START[1], abs=1e-2), mark.seen
    assert commander.current_joint_positions_as_list()[1] == pytest.approx(START[1] + 0.15, abs=1e-2)


def test_the_move_after_a_short_one_is_planned_two_ahead_while_the_first_executes(core, commander):
    """While a long move executes, the next (short) move is planned, then the one after it from
    where that plan ends; when the short move starts, the core answers the look-ahead's request
    for the third again with the plan it has: three plans in all, two executed from ahead."""
    store = core.move_context.plans
    commander.set_scaling(0.1, 0.1)   # a long first move: both plans are made while it executes
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([0.6, 0.0, 0.0, 0.0, 0.0, 0.0]))
    second = DoMoveJointPose("second", arm_commander=commander, joint_pose=_pose([0.6, 0.05, 0.0, 0.0, 0.0, 0.0]))
    third = DoMoveJointPose("third", arm_commander=commander, joint_pose=_pose([0.6, 0.05, 0.05, 0.0, 0.0, 0.0]))
    root = py_trees.composites.Sequence("moves", memory=True, children=[first, second, third])
    planned, ahead = store.planned, store.ahead_hits
    during_first = []

    def watch():
        if first.status == Status.RUNNING:
            during_first.append(store.planned - planned)

    assert run(root, timeout=120.0, on_tick=watch) == Status.SUCCESS, \
        (first.failure_message, second.failure_message, third.failure_message)
    assert max(during_first) == 3, f"plans made while the first move executed: {sorted(set(during_first))}"
    assert store.planned == planned + 3 and store.ahead_hits == ahead + 2, (store.planned - planned,
                                                                             store.ahead_hits - ahead)
    assert commander.current_joint_positions_as_list()[2] == pytest.approx(START[2] + 0.05, abs=1e-2)


def test_the_look_ahead_plans_two_ahead_only_where_nothing_but_moves_lies_between(core, commander):
    """A transparent behaviour between the next move and the one after it (a cursor's advance
    may change that one's target) ends the look-ahead at the next move: the move after it is
    planned once the next one executes, as before."""
    store = core.move_context.plans
    commander.set_scaling(0.1, 0.1)
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=_pose([-0.6, 0.0, 0.0, 0.0, 0.0, 0.0]))
    second = DoMoveJointPose("second", arm_commander=commander, joint_pose=_pose([-0.6, 0.05, 0.0, 0.0, 0.0, 0.0]))
    mark = _Mark("mark", commander)
    third = DoMoveJointPose("third", arm_commander=commander, joint_pose=_pose([-0.6, 0.05, 0.05, 0.0, 0.0, 0.0]))
    root = py_trees.composites.Sequence("moves", memory=True, children=[first, second, mark, third])
    planned, ahead = store.planned, store.ahead_hits
    when_first_ended = []

    def watch():
        if first.status == Status.SUCCESS and not when_first_ended:
            when_first_ended.append(store.planned - planned)

    assert run(root, timeout=120.0, on_tick=watch) == Status.SUCCESS
    assert when_first_ended == [2], when_first_ended   # the first move and the second one: not the third
    assert store.planned == planned + 3 and store.ahead_hits == ahead + 2


def test_a_cycle_plans_the_first_move_of_its_next_round_ahead(core, commander):
    from task_trees.behaviours.flow import CycleUntil
    store = core.move_context.plans
    rounds = []
    there = DoMoveJointPose("there", arm_commander=commander, joint_pose=_pose([0.15, 0.0, 0.0, 0.0, 0.0, 0.0]))
    back = DoMoveJointPose("back", arm_commander=commander, joint_pose=START)
    mark = _Mark("count", commander)
    original = mark.update

    def count():
        rounds.append(1)
        return original()
    mark.update = count
    loop = CycleUntil("twice", py_trees.composites.Sequence("round", memory=True, children=[there, back, mark]),
                      lambda: len(rounds) >= 2)
    ahead = store.ahead_hits
    assert run(loop) == Status.SUCCESS, (there.failure_message, back.failure_message)
    # back (round 1), there (round 2, planned while round 1's back executed), back (round 2)
    assert store.ahead_hits == ahead + 3
    assert len(rounds) == 2


def test_the_look_ahead_follows_the_flow_only_where_it_can_be_predicted(core, commander):
    first = DoMoveJointPose("first", arm_commander=commander, joint_pose=START)
    second = DoMoveJointPose("second", arm_commander=commander, joint_pose=START)
    third = DoMoveJointPose("third", arm_commander=commander, joint_pose=START)
    opaque = py_trees.decorators.Inverter("inverted", py_trees.behaviours.Success("leaf"))
    py_trees.composites.Sequence("s", memory=True, children=[
        py_trees.composites.Selector("sel", memory=True, children=[first]), second, opaque, third])
    assert list(plan_ahead.next_mover(first)) == [second]   # a decorator (not a loop) ends it
    plain = py_trees.composites.Sequence("p", memory=True, children=[
        DoMoveJointPose("a", arm_commander=commander, joint_pose=START), py_trees.behaviours.Success("plain"),
        DoMoveJointPose("b", arm_commander=commander, joint_pose=START)])
    assert list(plan_ahead.next_mover(plain.children[0])) == []   # not declared transparent


def test_a_task_manager_ticks_when_a_command_ends_not_at_its_next_period(core, commander):
    """A manager ticking every 1000 s runs a task of two moves: each move's end wakes its tick thread
    (GeneralCommander.add_command_end_listener), so the task completes."""
    from task_trees.manager.task import Task, TaskStates
    from task_trees.manager.task_manager import TaskManager

    manager = TaskManager("wake_on_command_end", tick_rate_hz=0.001, arm_commander=commander)
    manager.register_task("TwoMoves", lambda: py_trees.composites.Sequence("two", memory=True, children=[
        DoMoveJointPose("out", arm_commander=commander, joint_pose=_pose([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])),
        DoMoveJointPose("in", arm_commander=commander, joint_pose=START)]))
    manager.start()
    try:
        task = manager.submit_task(Task("TwoMoves"))
        assert task.wait_for_completion(WAIT), f"not completed within {WAIT} s: {task.get_state()}"
        assert task.get_state() is TaskStates.SUCCEEDED, task.get_result() if hasattr(task, "get_result") else task
    finally:
        assert manager.shutdown(timeout=10.0)
    assert manager._on_command_end not in commander._end_listeners   # removed at shutdown
