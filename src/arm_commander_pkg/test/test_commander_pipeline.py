"""The shared move pipeline (moves/execution.py, moves/outcomes.py, moves/pipeline.py) and its
in-process executor (inprocess/sim_executor.py), on the real in-process core: planning library,
PyBullet SimDriver in a thread (no mocks)."""
import threading
import time

import numpy as np
import pytest

from arm_commander.api.core import JointStateBuffer, JointStateSample, MovePhase
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import EXTRA_ERROR_CODES
from arm_commander.api.states import CommanderErrorCode as C
from arm_commander.api.states import GeneralCommanderStates as S
from arm_commander.inprocess.core import InProcessCore
from arm_commander.moves.backends import CancelToken
from arm_commander.moves.execution import ExecutionStatus, StaleStateError, StateSync, StateWaitCancelled
from arm_commander.moves.outcomes import EXECUTION_OUTCOMES, REST_CHECKED, error_code_of, failure_state, plan_code
from arm_commander.moves.pipeline import MoveRun
from arm_commander.planning.planner import PlanStatus
from arm_commander.planning.time_parameterization import time_parameterize

NAMES = ("a", "b")


def _sample(t, velocity=0.0):
    return JointStateSample(t, NAMES, (0.0, 0.0), (velocity, 0.0))


# ------------------------------------------------------------------------------ the table
def test_every_execution_status_has_one_outcome():
    assert set(EXECUTION_OUTCOMES) == set(ExecutionStatus)
    assert EXECUTION_OUTCOMES[ExecutionStatus.SUCCEEDED].state is S.SUCCEEDED
    assert EXECUTION_OUTCOMES[ExecutionStatus.CANCELLED].code is C.CANCELLED
    assert not EXECUTION_OUTCOMES[ExecutionStatus.REJECTED].moved
    assert ExecutionStatus.REJECTED not in REST_CHECKED and ExecutionStatus.CANCELLED in REST_CHECKED


def test_planning_failures_and_exceptions_map_to_codes():
    assert plan_code(PlanStatus.INVALID_GOAL, "goal in collision with box") is C.COLLISION
    assert plan_code(PlanStatus.INVALID_START, "violates path constraint 0") is C.CONSTRAINT_VIOLATED
    assert plan_code(PlanStatus.CANCELLED, "") is C.CANCELLED
    assert failure_state(C.CANCELLED) is S.ABORTED and failure_state(C.UNREACHABLE) is S.ABORTED
    assert failure_state(C.INVALID_INPUT) is S.ABORTED and failure_state(C.NOT_READY) is S.ERROR


def test_error_codes_are_moveit_error_codes():
    # The values of moveit_msgs/MoveItErrorCodes; our names first, MoveIt's as aliases.
    moveit = {"SUCCESS": 1, "FAILURE": 99999, "PLANNING_FAILED": -1, "INVALID_MOTION_PLAN": -2,
              "MOTION_PLAN_INVALIDATED_BY_ENVIRONMENT_CHANGE": -3, "CONTROL_FAILED": -4,
              "UNABLE_TO_AQUIRE_SENSOR_DATA": -5, "TIMED_OUT": -6, "PREEMPTED": -7,
              "START_STATE_IN_COLLISION": -10, "START_STATE_VIOLATES_PATH_CONSTRAINTS": -11,
              "START_STATE_INVALID": -26, "GOAL_IN_COLLISION": -12, "GOAL_VIOLATES_PATH_CONSTRAINTS": -13,
              "GOAL_CONSTRAINTS_VIOLATED": -14, "GOAL_STATE_INVALID": -27, "UNRECOGNIZED_GOAL_TYPE": -28,
              "INVALID_GROUP_NAME": -15, "INVALID_GOAL_CONSTRAINTS": -16, "INVALID_ROBOT_STATE": -17,
              "INVALID_LINK_NAME": -18, "INVALID_OBJECT_NAME": -19, "FRAME_TRANSFORM_FAILURE": -21,
              "COLLISION_CHECKING_UNAVAILABLE": -22, "ROBOT_STATE_STALE": -23, "SENSOR_INFO_STALE": -24,
              "COMMUNICATION_FAILURE": -25, "CRASH": -29, "ABORT": -30, "NO_IK_SOLUTION": -31}
    for name, value in moveit.items():
        assert C[name] == value and C(value) is C[name], name
    assert C.SUCCESS == 1 and C.INTERNAL is C.FAILURE and C.CANCELLED is C.PREEMPTED
    assert C.UNREACHABLE is C.NO_IK_SOLUTION and C.COLLISION is C.GOAL_IN_COLLISION and C.TIMEOUT is C.TIMED_OUT
    assert C.EXECUTION_FAILED is C.CONTROL_FAILED and C.INVALID_INPUT is C.INVALID_GOAL_CONSTRAINTS
    assert C(-31).name == "UNREACHABLE"                       # our name is the canonical one
    assert C.SUCCESS.val == 1 and C.CANCELLED.val == -7       # as the published get_error_code().val
    assert EXTRA_ERROR_CODES == {C.UNKNOWN_NAME, C.CARTESIAN_INCOMPLETE, C.NOT_READY}
    assert all(c < -1000 and c not in moveit.values() for c in EXTRA_ERROR_CODES)
    # Published outcome states: bad input, planning failures and cancels end ABORTED.
    for code in (C.INVALID_INPUT, C.UNKNOWN_NAME, C.UNREACHABLE, C.COLLISION, C.PLANNING_FAILED,
                 C.CONSTRAINT_VIOLATED, C.CARTESIAN_INCOMPLETE, C.CANCELLED, C.TIMEOUT, C.EXECUTION_FAILED):
        assert code.failure_state is S.ABORTED, code
    assert C.NOT_READY.failure_state is S.ERROR and C.INTERNAL.failure_state is S.ERROR
    assert C.SUCCESS.failure_state is S.SUCCEEDED
    assert error_code_of(StaleStateError("old")) is C.NOT_READY
    assert error_code_of(RuntimeError("boom")) is C.INTERNAL


# ------------------------------------------------------------------------------ joint-state rules
def test_plan_state_waits_for_a_state_newer_than_the_request_and_the_last_move():
    buf = JointStateBuffer()
    sync = StateSync(buf, "test states", sync_timeout=0.2)
    with pytest.raises(StaleStateError, match="no joint state received on test states"):
        sync.plan_state(0.0)
    buf.push(_sample(1.0))
    assert sync.plan_state(1.0).time == 1.0          # stamped at the request: good
    sync.last_end_time = 2.0
    with pytest.raises(StaleStateError, match=r"t = 2.000 s.*latest is from t = 1.000 s"):
        sync.plan_state(1.0)
    threading.Timer(0.05, lambda: buf.push(_sample(2.5))).start()
    assert sync.plan_state(1.0).time == 2.5


def test_a_cancel_ends_the_wait_for_a_joint_state_to_plan_from():
    """A silent driver: the wait for a state to plan from (sync_timeout 60 s) ends on the cancel."""
    import threading
    import time

    buf = JointStateBuffer()
    sync = StateSync(buf, "test states", sync_timeout=60.0)
    flag = threading.Event()
    threading.Timer(0.2, flag.set).start()
    t0 = time.monotonic()
    with pytest.raises(StateWaitCancelled, match="cancelled while waiting for a joint state"):
        sync.plan_state(1.0, cancelled=flag.is_set)
    elapsed = time.monotonic() - t0
    print(f"cancel of the state wait took {elapsed:.3f} s (0.2 s of it before the cancel)")
    assert elapsed < 30.0  # generous (shared machine); far below the 60 s timeout it would otherwise wait
    buf.push(_sample(2.0))
    assert sync.plan_state(1.0, cancelled=lambda: False).time == 2.0


def test_wait_for_rest_needs_a_state_at_rest_measured_at_or_after_the_result():
    buf = JointStateBuffer()
    sync = StateSync(buf, "test states", rest_timeout=0.3, rest_velocity=1e-3)
    buf.push(_sample(0.9))
    assert "no joint state after the driver's result" in sync.wait_for_rest(1.0)   # older than the result
    threading.Timer(0.05, lambda: buf.push(_sample(1.1, velocity=0.2))).start()
    assert "joint speed 0.2 rad/s" in sync.wait_for_rest(1.0)                       # still moving
    threading.Timer(0.05, lambda: buf.push(_sample(1.2))).start()
    assert sync.wait_for_rest(1.2) is None and sync.last_end_time == 1.2
    # The latest state counts when it qualifies: measured at the result's time, at rest.
    buf.push(_sample(1.3))
    assert sync.wait_for_rest(1.3) is None and sync.last_end_time == 1.3
    buf.push(_sample(1.4, velocity=0.2))   # the latest one moving: wait for a newer one
    threading.Timer(0.05, lambda: buf.push(_sample(1.41))).start()
    assert sync.wait_for_rest(1.4) is None and sync.last_end_time == 1.41


# ------------------------------------------------------------------------------ on the in-process core
@pytest.fixture(scope="module")
def core():
    c = InProcessCore(real_time_factor=2.0, planning_backend="local")
    yield c
    c.shutdown()


def _q(core):
    return np.array(core.joint_states.latest().position, dtype=float)


def test_a_run_reports_planning_then_execution_progress(core):
    q0 = _q(core)
    target = q0.copy()
    target[0] += 0.2
    feedback = []
    run = MoveRun(core.move_context, MoveRequest.joint(list(target)), core.robot_time(),
                  lambda phase, progress, text: feedback.append((phase, progress, run.trajectory_end)))
    outcome = run.run()
    assert outcome.result.state is S.SUCCEEDED, outcome.result
    assert outcome.trajectory is not None and outcome.plan is not None and outcome.result.moved
    phases = [p for p, _, _ in feedback]
    assert phases[0] is MovePhase.PLANNING and MovePhase.EXECUTING in phases
    # Where the trajectory ends is known from the second EXECUTING report on: the driver has it.
    ends = [end for p, f, end in feedback if p is MovePhase.EXECUTING and f == 0.0]
    assert ends[0] is None and np.allclose(ends[1], outcome.result.trajectory_end), ends
    assert np.allclose(outcome.result.trajectory_end, target, atol=1e-6)
    progress = [f for p, f, _ in feedback if p is MovePhase.EXECUTING]
    assert progress == sorted(progress) and progress[-1] > 0.9
    assert core.states.last_end_time >= outcome.final_time - 1.0   # the at-rest state ended it
    back = MoveRun(core.move_context, MoveRequest.joint(list(q0)), core.robot_time()).run()
    assert back.result.state is S.SUCCEEDED, back.result


def test_a_bad_request_never_reaches_the_executor(core):
    outcome = MoveRun(core.move_context, "home", core.robot_time()).run()
    assert outcome.result.state is S.ABORTED and outcome.result.error_code is C.INVALID_INPUT
    assert "expected a MoveRequest, got str" in outcome.result.message and outcome.trajectory is None
    named = MoveRun(core.move_context, MoveRequest.named("no_such_pose"), core.robot_time()).run()
    assert named.result.error_code is C.UNKNOWN_NAME and "no_such_pose" in named.result.message
    assert not named.result.moved


def test_a_cancel_before_execution_sends_nothing(core):
    run = MoveRun(core.move_context, MoveRequest.joint(list(_q(core) + 0.1)), core.robot_time())
    run.cancel()
    outcome = run.run()
    assert outcome.result.state is S.ABORTED and outcome.result.error_code is C.CANCELLED
    assert not outcome.result.moved


def test_the_sim_executor_brakes_on_cancel_and_refuses_a_wrong_start(core):
    q0 = _q(core)
    q1 = q0.copy()
    q1[0] += 0.4
    traj = time_parameterize(core.move_group.robot, np.array([q0, q1]), 0.2, 0.2, sample_period=0.01)
    token = CancelToken()
    threading.Timer(0.4 * traj.duration / core.sim_config.real_time_factor, token.set).start()
    started = []
    result = core.executor.execute(traj, token, on_started=lambda: started.append(core.robot_time()))
    assert result.status is ExecutionStatus.CANCELLED, result
    assert len(started) == 1   # once, when the driver accepted it
    assert result.result_stamp > 0 and 0 < result.execution_time < traj.duration
    assert core.states.wait_for_rest(result.result_stamp) is None
    far = q0.copy()
    far[1] += 0.5                      # the first point is not where the arm is
    wrong = time_parameterize(core.move_group.robot, np.array([far, q0]), 0.5, 0.5, sample_period=0.01)
    refused = core.executor.execute(wrong, CancelToken(), on_started=lambda: started.append("rejected"))
    assert refused.status is ExecutionStatus.REJECTED and refused.message
    assert started[1:] == [], "a rejected trajectory never started"
    time.sleep(0.05)
    assert core.arm_at_rest()
