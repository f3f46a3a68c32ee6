"""Move requests and pose-format parsing of the GeneralCommander (arm_commander.api.poses, .constraints, .requests)."""
import math
import pickle
import types

import numpy as np
import pytest

from arm_commander.api.constraints import JointConstraintSpec, OrientationConstraintSpec, PositionConstraintSpec
from arm_commander.api.poses import (
    Header,
    Pose,
    PoseStamped,
    TargetError,
    format_like,
    parse_pose,
    parse_twist,
    pose_from_matrix,
)
from arm_commander.api.requests import MoveKind, MoveRequest, PoseSpec, ServoRequest
from arm_commander.geometry import transforms as tf

XYZRPY = [0.5, -0.2, 1.1, 0.3, -0.4, 1.2]
T_REF = tf.xyzrpy_to_matrix(XYZRPY)


def _ns_pose(T):
    p, q = tf.matrix_to_pose(T)
    return types.SimpleNamespace(position=types.SimpleNamespace(x=p[0], y=p[1], z=p[2]),
                                 orientation=types.SimpleNamespace(x=q[0], y=q[1], z=q[2], w=q[3]))


@pytest.mark.parametrize("form", ["xyzrpy", "xyzq", "matrix", "Pose", "duck Pose", "tuple", "numpy"])
def test_every_pose_format_gives_the_same_matrix(form):
    p, q = tf.matrix_to_pose(T_REF)
    value = {"xyzrpy": XYZRPY, "xyzq": list(p) + list(q), "matrix": T_REF, "Pose": pose_from_matrix(T_REF),
             "duck Pose": _ns_pose(T_REF), "tuple": tuple(XYZRPY), "numpy": np.array(XYZRPY)}[form]
    T, frame = parse_pose(value)
    assert frame is None
    assert np.allclose(T, T_REF, atol=1e-12)


def test_pose_stamped_carries_its_frame_and_empty_means_none():
    stamped = types.SimpleNamespace(header=types.SimpleNamespace(frame_id="tank"), pose=_ns_pose(T_REF))
    T, frame = parse_pose(stamped)
    assert frame == "tank" and np.allclose(T, T_REF)
    ours = PoseStamped(Header(""), pose_from_matrix(T_REF))
    assert parse_pose(ours)[1] is None


@pytest.mark.parametrize("value, needle", [
    ([0.1, 0.2, 0.3, 0.4, 0.5], "got 5"),
    ([0.1, float("nan"), 0.3, 0, 0, 0], "pose[1]"),
    ([0.1, 0.2, 0.3, 0, 0, 0, 0], "not of unit length"),
    ([0.1, 0.2, 0.3, 0, 0, "x"], "'x'"),
    ("home", "'home'"),
    (None, "None"),
    (np.eye(3), "shape (3, 3)"),
    (types.SimpleNamespace(position=types.SimpleNamespace(x=0, y=0), orientation=types.SimpleNamespace()),
     "position.z"),
])
def test_bad_poses_are_named(value, needle):
    with pytest.raises(TargetError) as info:
        parse_pose(value)
    assert needle in str(info.value)


def test_a_slightly_unnormalised_quaternion_is_normalised():
    T, _ = parse_pose([0, 0, 0, 0, 0, 0.7071, 0.7071])
    assert np.allclose(T[:3, :3], tf.rotation_z(math.pi / 2), atol=1e-6)


def test_format_like_returns_the_callers_format():
    assert format_like(XYZRPY, T_REF, "w") == pytest.approx(XYZRPY)
    assert len(format_like([0] * 7, T_REF, "w")) == 7
    assert isinstance(format_like(Pose(), T_REF, "w"), Pose)
    stamped = format_like(PoseStamped(), T_REF, "tank")
    assert isinstance(stamped, PoseStamped) and stamped.header.frame_id == "tank"
    assert np.allclose(stamped.as_matrix(), T_REF)
    assert np.allclose(format_like(np.eye(4), T_REF, "w"), T_REF)


def test_pose_dataclasses_convert():
    pose = pose_from_matrix(T_REF)
    assert np.allclose(pose.as_xyzrpy(), XYZRPY)
    assert np.allclose(tf.pose_to_matrix(pose.as_xyzq()[:3], pose.as_xyzq()[3:]), T_REF)


# ------------------------------------------------------------------ MoveRequest
def _all_kinds():
    return [
        MoveRequest.named("home"),
        MoveRequest.joint([0.1, None, 0.3, 0.4, None, 0.6]),
        MoveRequest.joint({"elbow_joint": 1.0}),
        MoveRequest.pose(XYZRPY, "tank", cartesian=True),
        MoveRequest.pose_components(x=0.4, yaw=0.2, frame="tank"),
        MoveRequest.position(z=1.0, free_orientation=True),
        MoveRequest.orientation(roll=math.pi, frame="world"),
        MoveRequest.displacement_of(dz=-0.1, frame="ee_tip"),
        MoveRequest.multi_positions([[0.5, None, 1.0], [None, 0.2, None]]),
        MoveRequest.multi_poses([XYZRPY, PoseStamped(Header("tank"), Pose())]),
        MoveRequest.position(x=0.1, constraints=(
            OrientationConstraintSpec(None, (0.1, 0.2, 0.3)),
            OrientationConstraintSpec((0.0, 0.0, 0.0, 1.0), (0.1, 0.1, 0.1), frame="tank", link="tool0"),
            PositionConstraintSpec((0, 0, 0), (1, 1, 1), frame="tank"),
            JointConstraintSpec("elbow_joint", -1.0, 1.0)),
            velocity_scaling=0.5, max_cartesian_speed=0.1, goal_position_tolerance=0.01, planner="RRTstar"),
    ]


@pytest.mark.parametrize("request_", _all_kinds(), ids=lambda r: r.kind.value)
def test_requests_round_trip_through_dict_and_pickle(request_):
    assert MoveRequest.from_dict(request_.to_dict()) == request_
    assert pickle.loads(pickle.dumps(request_)) == request_
    import json
    assert MoveRequest.from_dict(json.loads(json.dumps(request_.to_dict()))) == request_


def test_partial_targets_keep_none():
    r = MoveRequest.position(z=1.0)
    assert r.kind is MoveKind.POSITION and r.targets[0].position == (None, None, 1.0)
    assert not r.targets[0].complete
    assert MoveRequest.pose(XYZRPY).targets[0].complete
    r = MoveRequest.orientation(pitch=0.2)
    assert r.targets[0].rpy == (None, 0.2, None) and r.targets[0].position == (None, None, None)


def test_multi_poses_keep_the_frame_of_stamped_waypoints():
    r = MoveRequest.multi_poses([XYZRPY, PoseStamped(Header("tank"), Pose())], frame="world")
    assert r.targets[0].frame is None and r.targets[1].frame == "tank"
    assert r.cartesian


def test_stamped_frame_and_reference_frame_must_agree():
    stamped = PoseStamped(Header("tank"), Pose())
    assert MoveRequest.pose(stamped).frame == "tank"
    assert MoveRequest.pose(stamped, "tank").frame == "tank"
    with pytest.raises(TargetError, match="'tank'.*'world'"):
        MoveRequest.pose(stamped, "world")


@pytest.mark.parametrize("build, needle", [
    (lambda: MoveRequest.named(""), "named_pose"),
    (lambda: MoveRequest.named(3), "3"),
    (lambda: MoveRequest.joint([]), "no joint values"),
    (lambda: MoveRequest.joint([0.1, float("nan")]), "joint_pose[1]"),
    (lambda: MoveRequest.joint("home"), "'home'"),
    (lambda: MoveRequest.position(x=float("inf")), "position.x"),
    (lambda: MoveRequest.position(x=True), "True"),
    (lambda: MoveRequest.position(z=1.0, reference_frame=3) if False else MoveRequest.position(z=1.0, frame=3), "3"),
    (lambda: MoveRequest.displacement_of(dx="a"), "dx"),
    (lambda: MoveRequest.multi_positions([]), "non-empty"),
    (lambda: MoveRequest.multi_positions([[1, 2]]), "xyz_list[0]"),
    (lambda: MoveRequest.multi_poses([[1, 2, 3]]), "waypoints_list[0]"),
    (lambda: MoveRequest.position(z=1.0, velocity_scaling=0.0), "velocity_scaling"),
    (lambda: MoveRequest.position(z=1.0, acceleration_scaling=1.5), "acceleration_scaling"),
    (lambda: MoveRequest.position(z=1.0, planning_time=-1.0), "planning_time"),
    (lambda: MoveRequest.position(z=1.0, accept_fraction=0.0), "accept_fraction"),
    (lambda: MoveRequest.position(z=1.0, max_cartesian_speed=0.0), "max_cartesian_speed"),
    (lambda: MoveRequest.pose(XYZRPY, free_orientation=True), "free_orientation"),
    (lambda: MoveRequest(MoveKind.MULTI_POSE, targets=(PoseSpec((1.0, 2.0, 3.0)),)).validated(), "cartesian"),
    (lambda: MoveRequest.position(z=1.0, constraints=(OrientationConstraintSpec(None, (0.0, 0.1, 0.1)),)),
     "tolerance[0]"),
    (lambda: MoveRequest.position(z=1.0, constraints=(PositionConstraintSpec((1, 0, 0), (0, 1, 1)),)),
     "exceeds maximum"),
    (lambda: MoveRequest.position(z=1.0, constraints=(JointConstraintSpec("elbow_joint", 1.0, -1.0),)),
     "elbow_joint"),
    (lambda: MoveRequest.position(z=1.0, constraints=("upright",)), "'upright'"),
])
def test_bad_requests_name_the_value(build, needle):
    with pytest.raises(TargetError) as info:
        build()
    assert needle in str(info.value)


def test_from_dict_rejects_malformed_data():
    with pytest.raises(TargetError, match="exactly one target"):
        MoveRequest.from_dict({"kind": "pose"})
    with pytest.raises(TargetError, match="malformed"):
        MoveRequest.from_dict({"kind": "pose", "targets": [{"rpy": [None, None, None]}]})
    with pytest.raises(TargetError):
        MoveRequest.from_dict({"kind": "teleport"})


# ------------------------------------------------------------------ twists and servo requests
def test_twist_formats():
    assert parse_twist([1, 2, 3, 4, 5, 6]) == ((1.0, 2.0, 3.0, 4.0, 5.0, 6.0), None)
    twist = types.SimpleNamespace(linear=types.SimpleNamespace(x=1, y=0, z=0),
                                  angular=types.SimpleNamespace(x=0, y=0, z=0.5))
    assert parse_twist(twist) == ((1.0, 0.0, 0.0, 0.0, 0.0, 0.5), None)
    stamped = types.SimpleNamespace(header=types.SimpleNamespace(frame_id="ee_tip"), twist=twist)
    assert parse_twist(stamped)[1] == "ee_tip"
    with pytest.raises(TargetError, match="twist"):
        parse_twist([1, 2, 3])


def test_servo_request_validation():
    r = ServoRequest.of([0, 0, 0.1, 0, 0, 0], "ee_tip", 2.0)
    assert r.frame == "ee_tip" and r.duration == 2.0
    with pytest.raises(TargetError, match="duration"):
        ServoRequest.of([0] * 6, None, -1.0)
    with pytest.raises(TargetError, match="deadman_timeout"):
        ServoRequest.of([0] * 6, None, None, deadman_timeout=0.0)
    with pytest.raises(TargetError, match="nan"):
        ServoRequest.of([0, 0, float("nan"), 0, 0, 0])


# ------------------------------------------------------------------ module split and kernel checks
def test_the_core_interface_names_its_types_and_the_old_targets_module_is_gone():
    import importlib

    from arm_commander.api import core, handles, joint_states
    assert core.MoveHandle is handles.MoveHandle and core.JointStateBuffer is joint_states.JointStateBuffer
    with pytest.raises(ImportError):
        importlib.import_module("arm_commander.api.targets")


def test_repeated_joint_names_are_refused():
    with pytest.raises(TargetError, match="'elbow_joint' is named more than once"):
        MoveRequest(MoveKind.JOINT, joint_positions=(1.0, 2.0), joint_names=("elbow_joint", "elbow_joint")).validated()


def test_long_bad_values_are_echoed_cut():
    with pytest.raises(TargetError) as info:
        parse_pose(list(range(5000)))
    assert len(str(info.value)) < 600 and "characters" in str(info.value)
    with pytest.raises(TargetError) as info:
        MoveRequest.multi_positions([[1.0] * 4000])
    assert len(str(info.value)) < 600


def test_constraint_numbers_refuse_bools_and_strings():
    with pytest.raises(TargetError, match="orientation"):
        MoveRequest.position(z=1.0, constraints=(OrientationConstraintSpec((True, 0.0, 0.0)),))
    with pytest.raises(TargetError, match="minimum"):
        MoveRequest.position(z=1.0, constraints=(PositionConstraintSpec(("0", 0, 0), (1, 1, 1)),))


def test_twist_stamped_frame_must_be_a_name():
    twist = types.SimpleNamespace(linear=types.SimpleNamespace(x=0, y=0, z=0),
                                  angular=types.SimpleNamespace(x=0, y=0, z=0))
    with pytest.raises(TargetError, match="frame_id"):
        parse_twist(types.SimpleNamespace(header=types.SimpleNamespace(frame_id=3), twist=twist))
    with pytest.raises(TargetError, match="linear.y"):
        parse_twist(types.SimpleNamespace(linear=types.SimpleNamespace(x=0), angular=twist.angular))


def test_settings_bounds_come_from_the_kernel():
    assert MoveRequest.position(z=1.0, velocity_scaling=1.0, accept_fraction=1.0).velocity_scaling == 1.0
    with pytest.raises(TargetError, match="goal_joint_tolerance"):
        MoveRequest.position(z=1.0, goal_joint_tolerance=-0.1)
    with pytest.raises(TargetError, match="planner"):
        MoveRequest.position(z=1.0, planner="  ")
