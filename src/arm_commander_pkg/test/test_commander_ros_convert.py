"""Unit tests (no ROS master) of the commander node's message conversions and parameters:
MoveRequest <-> Move goal (every field, both ways), ServoRequest <-> Servo goal, validation of
goals from other clients, scene object messages, service error codes <-> exceptions, and the
node's parameter checks."""
import dataclasses
import math

import numpy as np
import pytest
from arm_commander_pkg.msg import MoveGoal, MoveResult, MoveTarget, SceneObject

from arm_commander.api.constraints import JointConstraintSpec, OrientationConstraintSpec, PositionConstraintSpec
from arm_commander.api.poses import TargetError
from arm_commander.api.requests import MoveKind, MoveRequest, ServoRequest
from arm_commander.api.states import CommanderErrorCode as C
from arm_commander.planning.collision import Box, Cylinder, Sphere
from arm_commander.planning.errors import (
    CollisionError,
    InvalidInputError,
    PlanningFailedError,
    UnknownNameError,
    UnreachableError,
)
from arm_commander.ros import move_convert as conv
from arm_commander.ros.errors import error_code_of, raise_for
from arm_commander.ros.move_convert import request_from_servo_goal, servo_goal_from_request
from arm_commander.ros.names import DEFAULT_NAMES, merged, under
from arm_commander.ros.node.commander_node import NodeParams
from arm_commander.ros.node.scene_services import shape_from_msg


def _requests():
    return [
        MoveRequest.named("home"),
        MoveRequest.joint([0.1, None, 0.3, 0.0, 0.0, 0.0]),
        MoveRequest.joint({"elbow_joint": 1.0, "wrist_3_joint": None}),
        MoveRequest.pose([0.5, 0.0, 0.5, 0.0, 3.14, 0.0], frame="tank"),
        MoveRequest.pose_components(x=0.1, yaw=0.3, frame="tool0"),
        MoveRequest.position(z=0.2, frame="tank", cartesian=True),
        MoveRequest.position(x=0.2, free_orientation=True),
        MoveRequest.orientation(roll=3.1, free_position=True),
        MoveRequest.displacement_of(0.0, 0.0, -0.05, frame="ee_tip"),
        MoveRequest.multi_positions([[0.1, None, 0.2], [None, 0.1, None]]),
        MoveRequest.multi_poses([[0.5, 0, 0.5, 0, 3.14, 0], [0.5, 0.1, 0.5, 0, 0, 0, 1]], velocity_scaling=0.3),
    ]


@pytest.mark.parametrize("request_", _requests(), ids=lambda r: r.description)
def test_move_requests_survive_the_goal_message(request_):
    assert conv.request_from_goal(conv.goal_from_request(request_)) == request_


def test_every_setting_survives_the_goal_message():
    constraints = (OrientationConstraintSpec(None, (0.1, 0.2, 0.3), "tank", "tool0"),
                   OrientationConstraintSpec((0.0, 0.0, 0.0, 1.0), (0.1, 0.1, 0.1)),
                   PositionConstraintSpec((0, 0, 0), (1, 1, 1), "tank"),
                   JointConstraintSpec("elbow_joint", -1.0, 1.0))
    request = MoveRequest.named(
        "home", link="tool0", constraints=constraints, velocity_scaling=0.4, acceleration_scaling=0.2,
        max_cartesian_speed=0.1, planning_time=2.5, planner="RRTstar", goal_joint_tolerance=0.002,
        goal_position_tolerance=0.003, goal_orientation_tolerance=0.004, cartesian_step=0.005,
        accept_fraction=0.8, description="all settings")
    # Every field differs from its default, so a field the goal cannot carry would be lost here.
    defaults = MoveRequest(MoveKind.NAMED, named_pose="home")
    same = [f.name for f in dataclasses.fields(MoveRequest)
            if getattr(request, f.name) == getattr(defaults, f.name)
            and f.name not in ("kind", "named_pose", "joint_positions", "joint_names", "targets", "displacement",
                               "frame", "cartesian", "free_orientation", "free_position")]
    assert same == [], f"fields left at their default (extend this test): {same}"
    assert conv.request_from_goal(conv.goal_from_request(request)) == request


def test_the_goal_carries_every_request_field():
    carried = {"kind", "named_pose", "joint_positions", "joint_names", "targets", "displacement", "frame", "link",
               "cartesian", "free_orientation", "free_position", "constraints", "velocity_scaling",
               "acceleration_scaling", "max_cartesian_speed", "planning_time", "planner", "goal_joint_tolerance",
               "goal_position_tolerance", "goal_orientation_tolerance", "cartesian_step", "accept_fraction",
               "description"}
    fields = {f.name for f in dataclasses.fields(MoveRequest)}
    assert fields == carried, f"MoveRequest fields not carried by the Move goal: {sorted(fields - carried)}"


@pytest.mark.parametrize("goal, needle", [
    (MoveGoal(), "kind: 0"),
    (MoveGoal(kind=42), "kind: 42"),
    (MoveGoal(kind=MoveGoal.MULTI_POSITION), "no waypoints"),
    (MoveGoal(kind=MoveGoal.JOINT), "no joint values"),
    (MoveGoal(kind=MoveGoal.JOINT, joint_positions=[0.0, math.nan]), "nan"),
    (MoveGoal(kind=MoveGoal.JOINT, joint_positions=[0.0, 1.0], joint_names=["a"]), "1 names for 2 values"),
    (MoveGoal(kind=MoveGoal.JOINT, joint_positions=[0.0, 1.0], joint_given=[True]), "joint_given"),
    (MoveGoal(kind=MoveGoal.DISPLACEMENT, displacement=[0.0]), "displacement"),
    (MoveGoal(kind=MoveGoal.DISPLACEMENT, displacement=[0.0, math.inf, 0.0]), "inf"),
    (MoveGoal(kind=MoveGoal.NAMED, named_pose="home", acceleration_scaling=-1.0), "acceleration_scaling"),
    (MoveGoal(kind=MoveGoal.NAMED), "named_pose"),
    (MoveGoal(kind=MoveGoal.POSE), "exactly one target"),
])
def test_malformed_goals_name_the_problem(goal, needle):
    with pytest.raises(TargetError) as info:
        conv.request_from_goal(goal)
    assert needle in str(info.value).lower()


def test_targets_with_bad_quaternion_or_both_orientations_are_refused():
    t = MoveTarget(position=[0.1, 0.2, 0.3], position_given=[True] * 3, rpy_given=[False] * 3, has_quaternion=True)
    t.quaternion.x, t.quaternion.y, t.quaternion.z, t.quaternion.w = 0.0, 0.0, 0.0, 0.0
    with pytest.raises(TargetError, match="unit length"):
        conv.request_from_goal(MoveGoal(kind=MoveGoal.POSE, targets=[t]))
    t.quaternion.w = 1.0
    t.rpy_given = [True, False, False]
    with pytest.raises(TargetError, match="not both"):
        conv.request_from_goal(MoveGoal(kind=MoveGoal.POSE, targets=[t]))


def test_zero_settings_of_other_clients_mean_the_defaults():
    request = conv.request_from_goal(MoveGoal(kind=MoveGoal.NAMED, named_pose="home"))
    assert request.velocity_scaling == 1.0 and request.acceleration_scaling == 1.0
    assert request.max_cartesian_speed is None and request.goal_position_tolerance is None
    assert request.planning_time > 0 and request.cartesian_step > 0 and request.accept_fraction == 1.0
    multi = MoveGoal(kind=MoveGoal.MULTI_POSITION, targets=[MoveTarget(position=[0.1, 0.2, 0.3],
                                                                        position_given=[True] * 3)])
    assert conv.request_from_goal(multi).cartesian, "multi-waypoint goals are cartesian"


def test_servo_requests_survive_the_goal_message():
    request = ServoRequest.of([0.0, 0.0, 0.04, 0.0, 0.1, 0.0], frame="tank", duration=1.5, link="tool0",
                              deadman_timeout=0.3, max_linear_speed=0.1, max_angular_speed=0.5,
                              singularity_threshold=0.03, collision_lookahead=0.2, description="servo test")
    assert request_from_servo_goal(servo_goal_from_request(request)) == request
    until_cancelled = ServoRequest.of([0.01, 0, 0, 0, 0, 0])
    assert request_from_servo_goal(servo_goal_from_request(until_cancelled)).duration is None
    goal = servo_goal_from_request(until_cancelled)
    goal.twist = [0.0] * 5
    with pytest.raises(TargetError, match="twist"):
        request_from_servo_goal(goal)
    goal.twist = [0.0, 0.0, math.nan, 0.0, 0.0, 0.0]
    with pytest.raises(TargetError, match="nan"):
        request_from_servo_goal(goal)


def test_scene_object_messages_to_shapes():
    box = SceneObject(name="b", type=SceneObject.BOX, dimensions=[0.1, 0.2, 0.3])
    assert shape_from_msg(box) == Box((0.1, 0.2, 0.3))
    assert shape_from_msg(SceneObject(name="s", type=SceneObject.SPHERE, dimensions=[0.05])) == Sphere(0.05)
    cylinder = SceneObject(name="c", type=SceneObject.CYLINDER, dimensions=[0.05, 0.2])
    assert shape_from_msg(cylinder) == Cylinder(0.05, 0.2)
    for obj, needle in [(SceneObject(name="b", type=SceneObject.BOX, dimensions=[0.1, 0.2]), "3 edge lengths"),
                        (SceneObject(name="s", type=SceneObject.SPHERE, dimensions=[-1.0]), "radius"),
                        (SceneObject(name="m", type=SceneObject.MESH, mesh_path="/no/such/file.stl"), "does not exist"),
                        (SceneObject(name="x", type=7, dimensions=[1.0]), "type 7")]:
        with pytest.raises(InvalidInputError) as info:
            shape_from_msg(obj)
        assert needle in str(info.value) and repr(obj.name) in str(info.value)


@pytest.mark.parametrize("exc, cls", [
    (UnknownNameError("frame", "nowhere", ("world",)), UnknownNameError),
    (InvalidInputError("bad"), InvalidInputError),
    (TargetError("bad target"), InvalidInputError),
    (UnreachableError("too far"), UnreachableError),
    (CollisionError("hits tank"), CollisionError),
    (PlanningFailedError("no path"), PlanningFailedError),
])
def test_service_errors_come_back_as_the_same_exception_class(exc, cls):
    code = error_code_of(exc)
    assert code is not C.INTERNAL and code is not C.SUCCESS
    with pytest.raises(cls) as info:
        raise_for(int(code), str(exc))
    assert str(exc) in str(info.value)
    assert isinstance(info.value, ValueError) or cls in (UnreachableError, CollisionError, PlanningFailedError)


def test_success_raises_nothing_and_internal_errors_are_not_value_errors():
    raise_for(int(C.SUCCESS), "")            # SUCCESS is 1, as MoveItErrorCodes
    with pytest.raises(RuntimeError) as info:
        raise_for(int(C.INTERNAL), "worker died")
    assert not isinstance(info.value, ValueError) and "worker died" in str(info.value)


def test_move_result_codes_are_the_commanders_moveit_values():
    # The Move action's result constants are CommanderErrorCode's (MoveItErrorCodes) values.
    for code in set(C):
        if hasattr(MoveResult, code.name):
            assert getattr(MoveResult, code.name) == int(code), code.name
    assert MoveResult.SUCCESS == 1 and MoveResult.CANCELLED == -7 and MoveResult.UNREACHABLE == -31
    with pytest.raises(RuntimeError, match="unknown error code 0"):   # the old SUCCESS value is refused
        raise_for(0, "")


def test_interface_names():
    names = under("/arm1/commander", merged({"move": "/global_move"}, "test"))
    assert names["move"] == "/global_move" and names["add_object"] == "/arm1/commander/scene/add_object"
    assert set(names) == set(DEFAULT_NAMES)
    with pytest.raises(ValueError, match="no_such_key"):
        merged({"no_such_key": "x"}, "test")


def test_node_parameters_are_checked(tmp_path):
    config = tmp_path / "robot.yaml"
    config.write_text("config_version: 1\n")
    params = NodeParams.from_mapping({"robot_config": str(config), "tf_rate": 20}, "test params")
    # "" = the robot config's driver names (UR driver defaults), see test_driver_interfaces.py
    assert params.tf_rate == 20.0 and params.joint_states_topic == "" and params.driver == {}
    for bad, needle in [({}, "robot_config is required"),
                        ({"robot_config": str(tmp_path / "missing.yaml")}, "no such file"),
                        ({"robot_config": str(config), "tf_rat": 5}, "tf_rat"),
                        ({"robot_config": str(config), "state_timeout": "soon"}, "state_timeout"),
                        ({"robot_config": str(config), "tf_rate": 0}, "tf_rate"),
                        ({"robot_config": str(config), "names": {"mover": "m"}}, "mover")]:
        with pytest.raises(ValueError) as info:
            NodeParams.from_mapping(bad, "test params")
        assert needle in str(info.value)
    assert np.isfinite(params.cancel_timeout)
