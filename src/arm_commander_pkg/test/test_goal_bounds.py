"""Bounds of outside input and the shared callback wrappers (no ROS master: the wrappers run on
the real generated message classes; goal handles are exercised by rostest_action_util.py).

* the kernel's bounded JSON parser: size, depth and integer digits refused naming the bound,
  before Python's own RecursionError / int-string ValueError;
* the sim driver's trajectory bounds: point count, joint-name count, echoes cut; the checks
  and the interpolation run outside the simulation loop (`prepare_trajectory`), and placing a
  prepared trajectory in time keeps the old semantics (points in the past dropped);
* the commander's Move/Servo goal list bounds;
* `guarded_service` / `service_handler`: an exception or a too-long string is the service's own
  error reply; `string_problem` finds a long string anywhere in a message.
"""
import json
import time

import numpy as np
import pytest
import rospy
from arm_commander_pkg.msg import MoveGoal, MoveTarget, SceneObject, ServoGoal
from arm_commander_pkg.srv import AddSceneObject, RemoveSceneObject, RemoveSceneObjectResponse
from controller_manager_msgs.srv import ListControllersResponse
from std_srvs.srv import TriggerRequest, TriggerResponse
from ur_msgs.srv import SetIORequest, SetIOResponse

from arm_commander.api.poses import TargetError
from arm_commander.ros.action_util import MAX_STRING_LENGTH, error_response, guarded_service, string_problem
from arm_commander.ros.errors import service_handler
from arm_commander.ros.move_convert import MAX_GOAL_JOINTS, request_from_goal, request_from_servo_goal
from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.joint_limits import limits_from_urdf
from arm_commander.sim.motion import MotionController
from arm_commander.sim.prepared import prepare_trajectory
from arm_commander.sim.trajectory import ErrorCode, TrajectoryCommand, TrajectoryPoint, TrajectoryRejected
from arm_commander.sim.validation import MAX_TRAJECTORY_POINTS, in_sim_time, validate_trajectory
from arm_commander.validation.bounded_json import MAX_JSON_BYTES, json_depth, parse_json
from arm_commander.validation.checks import TEXT_LIMIT, short_text
from sim_test_helpers import HOME, JOINTS, URDF


# ------------------------------------------------------------------ bounded JSON (kernel)
def test_parse_json_accepts_ordinary_values_and_ignores_brackets_in_strings():
    text = '{"a": [1, 2.5, {"b": "[[[[{{{{"}], "n": null, "big": 12345678901234567890}'
    assert parse_json(text, "p") == json.loads(text)
    assert json_depth(text) == 3


@pytest.mark.parametrize("text,fragment", [
    ("[" * 5000 + "]" * 5000, "nested 5000 levels deep, more than the maximum of 32"),
    ('{"a": ' + "[" * 33 + "]" * 33 + "}", "nested 34 levels deep"),
    ("[" + "9" * 5000 + "]", "an integer of 5000 digits, more than the maximum of 100"),
    ("-" + "1" * 101, "an integer of 101 digits"),
    ('"' + "x" * MAX_JSON_BYTES + '"', f"more than the maximum of {MAX_JSON_BYTES} bytes"),
    ("[NaN]", "NaN is not a JSON number"),
    ("[-Infinity]", "-Infinity is not a JSON number"),
    ("[1e400]", "out of range"),
    ('{"a": 1,}', "malformed p"),
])
def test_parse_json_refuses_beyond_its_bounds_naming_the_bound(text, fragment):
    with pytest.raises(ValueError) as info:
        parse_json(text, "p")
    assert fragment in str(info.value) and len(str(info.value)) < 600
    assert not isinstance(info.value, RecursionError)


def test_short_text_cuts_long_reasons():
    assert short_text("abc") == "abc"
    cut = short_text("x" * 10 ** 6)
    assert len(cut) < TEXT_LIMIT + 40 and cut.endswith("(1000000 characters)")


# ------------------------------------------------------------------ sim trajectory bounds
@pytest.fixture(scope="module")
def limits():
    return limits_from_urdf(URDF.read_text(), JOINTS, SimDriverConfig().joints.acceleration_limits)


def ramp(n, dt=0.01, q0=HOME, velocities=True):
    return TrajectoryCommand.of(JOINTS, [TrajectoryPoint(dt * i, tuple(q0), (0.0,) * 6 if velocities else ())
                                         for i in range(n)])


def test_too_many_points_are_refused_at_once_naming_the_bound(limits):
    started = time.perf_counter()
    with pytest.raises(TrajectoryRejected) as info:
        prepare_trajectory(ramp(MAX_TRAJECTORY_POINTS + 1), limits)
    print(f"[goals] {MAX_TRAJECTORY_POINTS + 1}-point refusal: {time.perf_counter() - started:.4f} s")
    assert info.value.code is ErrorCode.INVALID_GOAL
    assert f"{MAX_TRAJECTORY_POINTS + 1} points, more than the maximum of {MAX_TRAJECTORY_POINTS}" in info.value.message


def test_huge_values_are_refused_with_a_short_message(limits):
    names = [f"j{i}" for i in range(10 ** 5)]
    with pytest.raises(TrajectoryRejected) as info:
        validate_trajectory(TrajectoryCommand.of(names, [TrajectoryPoint(0.0, (0.0,) * 6)]), limits, 0.0)
    assert info.value.code is ErrorCode.INVALID_JOINTS and len(info.value.message) < 600
    dup = list(JOINTS) + ["x" * 10 ** 6, "x" * 10 ** 6]
    with pytest.raises(TrajectoryRejected) as info:
        validate_trajectory(TrajectoryCommand.of(dup, [TrajectoryPoint(0.0, (0.0,) * 8)]), limits, 0.0)
    assert "duplicate" in info.value.message and len(info.value.message) < 1000
    one_point = TrajectoryCommand.of(JOINTS, [TrajectoryPoint(0.0, (0.0,) * 10 ** 6)])
    with pytest.raises(TrajectoryRejected) as info:
        validate_trajectory(one_point, limits, 0.0)
    assert "1000000 positions for 6 joints" in info.value.message


def test_vectorised_checks_name_the_first_bad_entry(limits):
    points = [TrajectoryPoint(0.01 * i, tuple(HOME), (0.0,) * 6) for i in range(1000)]
    bad_q = list(HOME)
    bad_q[2] = float("nan")
    points[700] = TrajectoryPoint(7.0, tuple(bad_q), (0.0,) * 6)
    with pytest.raises(TrajectoryRejected, match=rf"point 700: positions of {JOINTS[2]}"):
        validate_trajectory(TrajectoryCommand.of(JOINTS, points), limits, 0.0)
    points[700] = TrajectoryPoint(7.0, tuple(HOME), (0.0, True, 0.0, 0.0, 0.0, 0.0))
    with pytest.raises(TrajectoryRejected, match=rf"point 700: velocities of {JOINTS[1]}"):
        validate_trajectory(TrajectoryCommand.of(JOINTS, points), limits, 0.0)
    points[700] = TrajectoryPoint(6.99, tuple(HOME), (0.0,) * 6)
    with pytest.raises(TrajectoryRejected, match="point 700 at 6.99 s follows point 699"):
        validate_trajectory(TrajectoryCommand.of(JOINTS, points), limits, 0.0)


def test_a_prepared_trajectory_placed_in_time_drops_past_points_and_their_bad_segments(limits):
    config = SimDriverConfig()
    motion = MotionController(limits, config.tolerances, config.stop, np.array(HOME))
    q_far = np.array(HOME) + 1.0       # 1 rad in 0.01 s: far above every velocity limit
    points = [TrajectoryPoint(0.0, tuple(HOME)), TrajectoryPoint(0.01, tuple(q_far)),
              TrajectoryPoint(2.0, tuple(q_far)), TrajectoryPoint(4.0, tuple(HOME))]
    prepared = prepare_trajectory(TrajectoryCommand.of(JOINTS, points), limits)
    assert prepared.bad_segments == (0,)
    now = 10.0
    with pytest.raises(TrajectoryRejected, match="between points 0 and 1"):
        motion.plan(now, prepared, in_sim_time(prepared.checked, now, None), np.array(HOME))
    # Started 1 s ago: points 0 and 1 (and their bad segment) lie in the past and are dropped;
    # the arm is spliced from its state to point 2.
    valid = in_sim_time(prepared.checked, now, now - 1.0)
    assert valid.dropped == 2
    reference = motion.plan(now, prepared, valid, np.array(HOME))
    assert np.allclose(reference.sample(now)[0], HOME)
    assert np.allclose(reference.sample(now + 1.0)[0], q_far)
    assert np.allclose(reference.sample(now + 3.0)[0], HOME) and reference.end_time == pytest.approx(now + 3.0)


# ------------------------------------------------------------------ commander goal bounds
def test_move_and_servo_goals_bound_their_lists_before_converting():
    goal = MoveGoal(kind=MoveGoal.JOINT, joint_positions=[0.0] * 10 ** 6)
    with pytest.raises(TargetError) as info:
        request_from_goal(goal)
    assert f"joint_positions: 1000000 entries, more than the maximum of {MAX_GOAL_JOINTS}" in str(info.value)
    assert len(str(info.value)) < 200
    goal = MoveGoal(kind=MoveGoal.MULTI_POSE, targets=[MoveTarget()] * 1001)
    with pytest.raises(TargetError, match="targets: 1001 entries"):
        request_from_goal(goal)
    with pytest.raises(TargetError) as info:
        request_from_servo_goal(ServoGoal(twist=[0.0] * 10 ** 6))
    assert "twist: 1000000 entries" in str(info.value)


# ------------------------------------------------------------------ service wrappers
def test_string_problem_finds_long_strings_in_nested_messages():
    assert string_problem(MoveGoal(named_pose="home", joint_names=["a", "b"])) == ""
    assert "named_pose: a string of 5000" in string_problem(MoveGoal(named_pose="x" * 5000))
    assert "joint_names[1]: a string of" in string_problem(MoveGoal(joint_names=["a", "x" * 5000]))
    req = AddSceneObject._request_class(object=SceneObject(name="box"))
    req.object.pose.header.frame_id = "f" * (MAX_STRING_LENGTH + 1)
    assert string_problem(req).startswith("object.pose.header.frame_id: a string of 4097 characters")
    assert string_problem(MoveGoal(joint_positions=[0.0] * 10 ** 5)) == ""   # numbers: their own bound


def test_guarded_service_answers_an_exception_with_the_service_error_reply():
    @guarded_service(TriggerResponse, "test: trigger")
    def broken(_request):
        raise RecursionError("deep " * 10 ** 5)

    answer = broken(TriggerRequest())
    assert answer.success is False and "test: trigger failed: RecursionError: deep" in answer.message
    assert len(answer.message) < TEXT_LIMIT + 40

    @guarded_service(SetIOResponse, "test: set_io")
    def set_io(request):
        return SetIOResponse(success=request.pin < 10 or int("x"))

    assert set_io(SetIORequest(pin=1)).success is True
    assert set_io(SetIORequest(pin=11)).success is False

    @guarded_service(ListControllersResponse, "test: list")
    def listing(_request):
        raise KeyError("boom")

    with pytest.raises(rospy.ServiceException, match="boom"):   # no success/text field: a service error
        listing(TriggerRequest())
    assert error_response(ListControllersResponse, "x") is None


def test_service_handler_refuses_long_strings_and_keeps_its_error_codes():
    calls = []

    @service_handler(RemoveSceneObjectResponse, "remove object")
    def remove(request):
        calls.append(request.name)
        if request.name == "missing":
            raise ValueError(f"unknown object {request.name!r}")
        return {"message": "removed"}

    ok = remove(RemoveSceneObject._request_class(name="box"))
    assert ok.success and ok.message == "removed"
    bad = remove(RemoveSceneObject._request_class(name="missing"))
    assert not bad.success and "unknown object 'missing'" in bad.message
    long = remove(RemoveSceneObject._request_class(name="n" * 10 ** 6))
    assert not long.success and "name: a string of 1000000 characters" in long.message
    assert calls == ["box", "missing"]   # the long one never reached the handler
