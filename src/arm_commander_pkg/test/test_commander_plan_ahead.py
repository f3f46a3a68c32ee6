"""Planning ahead and the plan store (moves/plan_store.py, the plan_only runs of moves/pipeline.py,
api/plan_ahead.py) on the real in-process core: planning library, PyBullet SimDriver (no mocks).
Plans are counted with the core's PlanStore counters."""
import math

import numpy as np
import pytest

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode as C
from arm_commander.api.states import GeneralCommanderStates as S
from arm_commander.inprocess.core import InProcessCore
from arm_commander.moves.plan_store import PlanStore, requests_match

WAIT = 60.0
START = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]


@pytest.fixture(scope="module")
def core():
    c = InProcessCore(real_time_factor=4.0, initial_positions=START)
    yield c
    c.shutdown(10.0)


@pytest.fixture
def store(core):
    s = core.move_context.plans
    s.clear()
    return s


def _q(core):
    return [float(v) for v in core.joint_states.latest().position]


def _joint(offsets):
    return MoveRequest.joint([s + d for s, d in zip(START, offsets, strict=True)])


def _run(handle):
    result = handle.wait(WAIT)
    assert result is not None, "the move did not end"
    return result


def _at_start(core):
    result = _run(core.execute(MoveRequest.joint(START)))
    assert result.state is S.SUCCEEDED, result


def test_a_pre_planned_move_executes_without_planning_again(core, store):
    _at_start(core)
    request = _joint([0.3, 0.1, 0.0, 0.0, 0.0, 0.2])
    planned = _run(core.plan_ahead(request, _q(core)))
    assert planned.state is S.SUCCEEDED and not planned.moved and planned.plan_id, planned
    count, ahead = store.planned, store.ahead_hits
    result = _run(core.execute(request))
    assert result.state is S.SUCCEEDED and result.moved, result
    assert store.planned == count, "the pre-planned move was planned again"
    assert result.plan_id == planned.plan_id and store.ahead_hits == ahead + 1
    assert np.allclose(_q(core), [v for v in request.joint_positions], atol=1e-2)


def test_a_plan_asked_for_again_is_the_one_made_ahead_and_says_where_it_ends(core, store):
    """A tree planning two moves ahead asks for the second again once the first starts: the core
    answers with the plan it has (no second search); a plan's result and handle say where it ends."""
    _at_start(core)
    target = [s + d for s, d in zip(START, [-0.25, 0.1, 0.0, 0.0, 0.1, 0.0], strict=True)]
    request = MoveRequest.joint(target)
    count = store.planned
    handle = core.plan_ahead(request, _q(core))
    first = _run(handle)
    assert first.state is S.SUCCEEDED and first.plan_id, first
    assert first.trajectory_end is not None and np.allclose(first.trajectory_end, target, atol=1e-6), first
    assert handle.trajectory_end == first.trajectory_end   # where a move after it may be planned from
    again = _run(core.plan_ahead(request, _q(core)))
    assert again.state is S.SUCCEEDED and again.plan_id == first.plan_id, (again, first)
    assert store.planned == count + 1, "the same plan was searched for twice"
    elsewhere = list(_q(core))
    elsewhere[0] += 0.1
    other = _run(core.plan_ahead(request, elsewhere))   # another start: another plan
    assert other.state is S.SUCCEEDED and other.plan_id != first.plan_id and store.planned == count + 2
    result = _run(core.execute(request))
    assert result.state is S.SUCCEEDED and result.plan_id == first.plan_id, result
    assert np.allclose(result.trajectory_end, target, atol=1e-6), result   # a move's result says it too


def test_a_pre_planned_move_is_planned_again_when_the_arm_is_elsewhere(core, store):
    _at_start(core)
    request = _joint([-0.3, 0.0, 0.1, 0.0, 0.0, 0.0])
    elsewhere = list(_q(core))
    elsewhere[0] += 0.05
    planned = _run(core.plan_ahead(request, elsewhere))
    assert planned.state is S.SUCCEEDED, planned
    count, ahead = store.planned, store.ahead_hits
    result = _run(core.execute(request))
    assert result.state is S.SUCCEEDED, result
    assert store.planned == count + 1 and result.plan_id != planned.plan_id and store.ahead_hits == ahead


def test_a_pre_planned_move_is_planned_again_after_a_scene_change(core, store):
    _at_start(core)
    request = _joint([0.2, 0.0, 0.0, 0.0, 0.3, 0.0])
    planned = _run(core.plan_ahead(request, _q(core)))
    assert planned.state is S.SUCCEEDED, planned
    core.add_box("far_box", (0.1, 0.1, 0.1), np.array([[1, 0, 0, -1.0], [0, 1, 0, -1.0], [0, 0, 1, 0.05],
                                                       [0, 0, 0, 1.0]]))
    try:
        count, ahead = store.planned, store.ahead_hits
        result = _run(core.execute(request))
        assert result.state is S.SUCCEEDED, result
        assert store.planned == count + 1 and store.ahead_hits == ahead
    finally:
        core.remove_object("far_box")


def test_a_pre_planned_move_is_planned_again_for_another_request(core, store):
    _at_start(core)
    planned = _run(core.plan_ahead(_joint([0.25, 0.0, 0.0, 0.0, 0.0, 0.0]), _q(core)))
    assert planned.state is S.SUCCEEDED, planned
    count, ahead = store.planned, store.ahead_hits
    result = _run(core.execute(_joint([0.26, 0.0, 0.0, 0.0, 0.0, 0.0])))
    assert result.state is S.SUCCEEDED, result
    assert store.planned == count + 1 and store.ahead_hits == ahead


def test_a_repeated_move_uses_the_stored_plan_until_the_scene_changes(core, store):
    _at_start(core)
    out = _joint([0.0, 0.2, -0.2, 0.0, 0.0, 0.0])
    back = MoveRequest.joint(START)
    assert _run(core.execute(out)).state is S.SUCCEEDED
    assert _run(core.execute(back)).state is S.SUCCEEDED
    count, hits = store.planned, store.hits
    again = _run(core.execute(out))
    assert again.state is S.SUCCEEDED and again.plan_id, again
    assert store.planned == count and store.hits == hits + 1, "the repeated move was planned again"
    assert _run(core.execute(back)).state is S.SUCCEEDED   # from the same start again: a hit too
    core.add_named_pose("plan_store_probe", START)          # any scene change invalidates every plan
    try:
        count = store.planned
        assert _run(core.execute(out)).state is S.SUCCEEDED
        assert store.planned == count + 1
    finally:
        core.remove_named_pose("plan_store_probe")


def test_bad_start_states_are_named(core, store):
    result = _run(core.plan_ahead(_joint([0.1, 0, 0, 0, 0, 0]), [0.0, 1.0]))
    assert result.state is S.ABORTED and result.error_code is C.INVALID_INPUT
    assert "start_state" in result.message and "[0.0, 1.0]" in result.message
    commander = GeneralCommander(core, name="plan_ahead_bad_input")
    with pytest.raises(ValueError, match="start_state"):
        commander.plan_ahead(_joint([0.1, 0, 0, 0, 0, 0]), [0.0, float("nan"), 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="start state"):
        commander.planning_ahead([1.0, 2.0])
    with pytest.raises(TypeError, match="MoveRequest"):
        commander.plan_ahead("home")
    with pytest.raises(ValueError, match="capacity"):
        PlanStore(0)


def test_planning_ahead_view_answers_at_the_given_state_and_changes_nothing(core, store):
    _at_start(core)
    commander = GeneralCommander(core, name="plan_ahead_view")
    assert commander.wait_for_ready_to_move(WAIT)
    target = [s + d for s, d in zip(START, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0], strict=True)]
    before = commander.get_latest_outcome()
    speed = commander.get_max_cartesian_speed()
    with commander.planning_ahead(target) as ahead:
        assert np.allclose(commander.current_joint_positions_as_list(), target)
        commander.set_max_cartesian_speed(0.05)   # restored at the end of the block
        outcome = commander.move_to_position(z=0.9)
        servo = commander.servo_robot([0, 0, 0.01, 0, 0, 0], time=0.5, wait=False)
    assert outcome.command_id == 0 and servo.state is S.ABORTED and "cannot be planned ahead" in ahead.refused
    assert commander.get_latest_outcome() == before and commander.get_max_cartesian_speed() == speed
    assert commander.get_commander_state() is S.READY
    assert np.allclose(commander.current_joint_positions_as_list(), START, atol=1e-2)
    (handle,) = ahead.handles
    result = _run(handle)
    assert result.state is S.SUCCEEDED and not result.moved, result
    entry = store.get(result.plan_id)
    assert entry is not None and entry.ahead and np.allclose(entry.start, target)
    assert entry.request.max_cartesian_speed == 0.05


def test_requests_match_within_the_tolerance_only():
    a = MoveRequest.pose([0.5, 0.1, 0.6, math.pi, 0.0, 0.0])
    assert requests_match(a, MoveRequest.pose([0.5 + 1e-6, 0.1, 0.6, math.pi, 0.0, 0.0], description="x"))
    assert not requests_match(a, MoveRequest.pose([0.501, 0.1, 0.6, math.pi, 0.0, 0.0]))
    assert not requests_match(a, MoveRequest.pose([0.5, 0.1, 0.6, math.pi, 0.0, 0.0], cartesian=True))


def test_whether_a_commander_plans_ahead_follows_its_core_unless_switched_off(core):
    gc = GeneralCommander(core, name="plans_ahead_switch")
    assert core.plans_ahead() is True and gc.plan_ahead_enabled is True
    plans = core.move_context.plans
    core.move_context.plans = None            # a core without a plan store: its plan-only runs end NOT_READY
    try:
        assert core.plans_ahead() is False and gc.plan_ahead_enabled is False
    finally:
        core.move_context.plans = plans
    gc.plan_ahead_enabled = False
    assert gc.plan_ahead_enabled is False and core.plans_ahead() is True
    gc.plan_ahead_enabled = True
    assert gc.plan_ahead_enabled is True
    with pytest.raises(TypeError, match="plan_ahead_enabled.*'no'"):
        gc.plan_ahead_enabled = "no"
