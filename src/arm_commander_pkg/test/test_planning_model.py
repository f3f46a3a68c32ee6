"""Tests of arm_commander.planning.robot_model: loading, FK, Jacobians, limits, validation."""
import math
import pathlib
import threading

import numpy as np
import pinocchio as pin
import pytest

from arm_commander.planning.errors import InvalidInputError, ModelError, PlanningError, UnknownNameError
from arm_commander.planning.robot_model import DEFAULT_ACCELERATION_RAMP_TIME, RobotModel, check_pose

ROOT = pathlib.Path(__file__).resolve().parents[3]
ERD = ROOT / ".venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots"
ERD_UR10 = ERD / "ur_description/urdf/ur10_robot.urdf"
CGRAS_URDF = ROOT / "urdf/ur10_camera.urdf"
UR_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint")
# Official UR10 DH parameters [m].
D1, A2, A3, D4, D5, D6 = 0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922

UR10_URDFS = [pytest.param(ERD_UR10, id="erd_ur10"),
              pytest.param(CGRAS_URDF, id="cgras_ur10",
                           marks=pytest.mark.skipif(not CGRAS_URDF.exists(),
                                                    reason="urdf/ur10_camera.urdf not written yet"))]


def panda_urdf():
    import pybullet_data
    return pathlib.Path(pybullet_data.getDataPath()) / "franka_panda/panda.urdf"


PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


@pytest.fixture(scope="module", params=UR10_URDFS)
def ur10(request):
    return RobotModel.from_urdf(request.param)


@pytest.fixture(scope="module")
def panda():
    return RobotModel.from_urdf(panda_urdf(), joint_names=PANDA_ARM)


def rotz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


# ---------------------------------------------------------------------- loading
def test_ur10_group_and_limits(ur10):
    assert ur10.joint_names == UR_JOINTS
    assert ur10.nq == 6 and ur10.model.nq == 6
    assert ur10.base_frame == "world"
    np.testing.assert_allclose(ur10.upper[[0, 1, 3, 4, 5]], 2 * math.pi, atol=1e-9)
    np.testing.assert_allclose(ur10.upper[2], math.pi, atol=1e-9)
    np.testing.assert_allclose(ur10.lower, -ur10.upper)
    np.testing.assert_allclose(ur10.velocity_limits, [2.16, 2.16, 3.15, 3.2, 3.2, 3.2])


def test_default_acceleration_policy_and_sources(ur10):
    np.testing.assert_allclose(ur10.acceleration_limits,
                               ur10.velocity_limits / DEFAULT_ACCELERATION_RAMP_TIME)
    assert ur10.acceleration_limit_sources == ("default",) * 6


def test_acceleration_limits_from_config_forms(tmp_path):
    m = RobotModel.from_urdf(ERD_UR10, acceleration_limits=3.0)
    np.testing.assert_allclose(m.acceleration_limits, 3.0)
    m = RobotModel.from_urdf(ERD_UR10, acceleration_limits=[1, 2, 3, 4, 5, 6])
    np.testing.assert_allclose(m.acceleration_limits, [1, 2, 3, 4, 5, 6])
    m = RobotModel.from_urdf(ERD_UR10, acceleration_limits={"elbow_joint": 1.5})
    assert m.acceleration_limits[2] == 1.5
    assert m.acceleration_limit_sources[2] == "config" and m.acceleration_limit_sources[0] == "default"
    assert m.acceleration_limits[0] == pytest.approx(2.16 / DEFAULT_ACCELERATION_RAMP_TIME)
    yml = tmp_path / "joint_limits.yaml"
    yml.write_text("joint_limits:\n"
                   "  shoulder_pan_joint: {has_acceleration_limits: true, max_acceleration: 1.25}\n"
                   "  wrist_3_joint: {has_acceleration_limits: false, max_acceleration: 9.0}\n"
                   "  not_in_group: {max_acceleration: 2.0}\n")
    m = RobotModel.from_urdf(ERD_UR10, acceleration_limits=str(yml))
    assert m.acceleration_limits[0] == 1.25
    assert m.acceleration_limit_sources[5] == "default"


@pytest.mark.parametrize("bad, match", [
    ([1, 2, 3], "expected 6 values"),
    ({"elbow_joint": -1.0}, "elbow_joint"),
    ({"elbow_joint": float("nan")}, "elbow_joint"),
    ({"no_such_joint": 1.0}, "no_such_joint"),
    (0.0, "must be finite and > 0"),
])
def test_bad_acceleration_config_raises(bad, match):
    with pytest.raises(InvalidInputError, match=match):
        RobotModel.from_urdf(ERD_UR10, acceleration_limits=bad)


def test_unknown_joint_and_frame_names_raise():
    with pytest.raises(UnknownNameError, match="'elbow'"):
        RobotModel.from_urdf(ERD_UR10, joint_names=["shoulder_pan_joint", "elbow"])
    with pytest.raises(UnknownNameError, match="'no_link'"):
        RobotModel.from_urdf(ERD_UR10, end_effector_link="no_link")


def test_group_order_must_follow_the_tree():
    with pytest.raises(ModelError, match="kinematic-tree order"):
        RobotModel.from_urdf(ERD_UR10, joint_names=list(reversed(UR_JOINTS)))


def test_missing_urdf_is_a_model_error(tmp_path):
    with pytest.raises(ModelError, match="cannot read URDF"):
        RobotModel.from_urdf(tmp_path / "nope.urdf")
    assert issubclass(ModelError, PlanningError)


def test_panda_group_locks_fingers(panda):
    assert panda.joint_names == PANDA_ARM
    assert panda.nq == 7
    assert set(panda.locked_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert panda.base_frame == "panda_link0"
    assert panda.end_effector_link == "panda_grasptarget"  # deepest leaf, last defined
    assert panda.has_frame("panda_leftfinger")


def test_subgroup_locks_the_other_joints_at_their_values():
    m = RobotModel.from_urdf(ERD_UR10, joint_names=UR_JOINTS[:3],
                             locked_positions={"wrist_2_joint": 0.5})
    full = RobotModel.from_urdf(ERD_UR10)
    q3 = np.array([0.1, -0.7, 1.1])
    expected = full.frame_pose(np.r_[q3, 0.0, 0.5, 0.0], "tool0")
    np.testing.assert_allclose(m.frame_pose(q3, "tool0"), expected, atol=1e-12)
    assert m.locked_joints == {"wrist_1_joint": 0.0, "wrist_2_joint": 0.5, "wrist_3_joint": 0.0}


def test_continuous_joints_become_bounded_revolute():
    urdf = """<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/><limit effort="1" velocity="1.5"/></joint></robot>"""
    m = RobotModel.from_urdf("", urdf_string=urdf)
    assert m.nq == 1
    np.testing.assert_allclose([m.lower[0], m.upper[0]], [-2 * math.pi, 2 * math.pi])
    assert m.velocity_limits[0] == 1.5


def test_zero_velocity_limit_is_rejected():
    urdf = """<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="0"/></joint></robot>"""
    with pytest.raises(ModelError, match="'j' has velocity limit"):
        RobotModel.from_urdf("", urdf_string=urdf)
    m = RobotModel.from_urdf("", urdf_string=urdf, velocity_limits={"j": 0.7})
    assert m.velocity_limits[0] == 0.7


# ---------------------------------------------------------------------- forward kinematics
def _base_link(robot):
    return robot.frame_pose(np.zeros(6), "base_link")


def test_fk_zero_pose_matches_hand_computed_dh(ur10):
    # At q = 0 the UR arm is stretched along -x of the DH base ("base" = base_link rotated by
    # pi about z): tool0 at (a2 + a3, -(d4 + d6), d1 - d5) in "base", i.e. the negated x, y in
    # base_link; tool0's z axis (the flange normal) points along -y of "base".
    T = np.linalg.inv(_base_link(ur10)) @ ur10.frame_pose(np.zeros(6), "tool0")
    np.testing.assert_allclose(T[:3, 3], [-(A2 + A3), D4 + D6, D1 - D5], atol=1e-9)
    np.testing.assert_allclose(T[:3, 2], [0.0, 1.0, 0.0], atol=1e-9)


def test_fk_upright_pose_matches_hand_computed_dh(ur10):
    # q = (0, -pi/2, 0, -pi/2, 0, 0): upper arm and forearm vertical; joints 2 + 3 + 4 turn the
    # wrist by -pi about the (horizontal) parallel axes, so the d5 offset, downwards at q = 0,
    # points up: tool0 at (0, d4 + d6, d1 - a2 - a3 + d5) in base_link, flange normal still +y.
    q = np.array([0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0])
    T = np.linalg.inv(_base_link(ur10)) @ ur10.frame_pose(q, "tool0")
    np.testing.assert_allclose(T[:3, 3], [0.0, D4 + D6, D1 - A2 - A3 + D5], atol=1e-9)
    np.testing.assert_allclose(T[:3, 2], [0.0, 1.0, 0.0], atol=1e-9)


def test_fk_shoulder_pan_rotates_about_base_z(ur10):
    q = np.array([0.0, -1.0, 1.2, -0.4, 0.8, 0.3])
    base = _base_link(ur10)
    T0 = np.linalg.inv(base) @ ur10.frame_pose(q, "tool0")
    q2 = q.copy()
    q2[0] = 0.7
    T1 = np.linalg.inv(base) @ ur10.frame_pose(q2, "tool0")
    np.testing.assert_allclose(T1[:3, 3], rotz(0.7) @ T0[:3, 3], atol=1e-12)
    np.testing.assert_allclose(T1[:3, :3], rotz(0.7) @ T0[:3, :3], atol=1e-12)


def test_default_frame_is_the_end_effector(ur10):
    q = np.array([0.3, -1.0, 1.0, 0.2, 0.4, 0.5])
    np.testing.assert_array_equal(ur10.frame_pose(q), ur10.frame_pose(q, ur10.end_effector_link))


@pytest.mark.skipif(not CGRAS_URDF.exists(), reason="urdf/ur10_camera.urdf not written yet")
def test_cgras_ee_tip_is_rigid_and_ahead_of_tool0():
    m = RobotModel.from_urdf(CGRAS_URDF, end_effector_link="ee_tip")
    T = m.fixed_transform("tool0", "ee_tip")
    assert T is not None
    assert 0.05 < T[2, 3] < 0.3  # along tool0 z
    np.testing.assert_allclose(_base_link(m)[:3, 3], [0.0, 0.0, 0.8], atol=1e-9)


def test_link_poses_cover_all_links_and_agree_with_frame_pose(ur10):
    q = np.array([0.1, -0.5, 0.9, -1.2, 0.3, 2.0])
    poses = ur10.link_poses(q)
    assert set(poses) == set(ur10.link_names)
    assert {"base_link", "shoulder_link", "wrist_3_link", "tool0", "world"} <= set(poses)
    for name in ("upper_arm_link", "tool0"):
        np.testing.assert_allclose(poses[name], ur10.frame_pose(q, name), atol=1e-14)


def test_explicit_data_workspace_matches_default(ur10):
    data = ur10.new_data()
    q = np.array([0.4, -0.3, 1.0, 0.2, -0.6, 1.0])
    np.testing.assert_array_equal(ur10.frame_pose(q, "tool0", data), ur10.frame_pose(q, "tool0"))


def test_fk_is_thread_safe_with_default_workspaces(ur10):
    rng = np.random.default_rng(0)
    qs = [ur10.random_configuration(rng) for _ in range(200)]
    expected = [ur10.frame_pose(q, "tool0", ur10.new_data()) for q in qs]
    errors = []

    def worker(order):
        for i in order:
            if not np.allclose(ur10.frame_pose(qs[i], "tool0"), expected[i], atol=1e-14):
                errors.append(i)

    threads = [threading.Thread(target=worker, args=(list(range(200))[::k],)) for k in (1, -1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


# ---------------------------------------------------------------------- Jacobians
@pytest.mark.parametrize("urdf, group", [(ERD_UR10, None), ("panda", PANDA_ARM)])
def test_jacobian_matches_finite_differences(urdf, group):
    robot = RobotModel.from_urdf(panda_urdf() if urdf == "panda" else urdf, joint_names=group)
    rng = np.random.default_rng(5)
    q = robot.random_configuration(rng)
    frame = robot.end_effector_link
    J = robot.jacobian(q, frame)  # local_world_aligned
    h = 1e-6
    T0 = robot.frame_pose(q, frame)
    for j in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[j] = h
        Tp, Tm = robot.frame_pose(q + dq, frame), robot.frame_pose(q - dq, frame)
        dp = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T  # = [omega]x
        omega = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
        np.testing.assert_allclose(J[:3, j], dp, atol=1e-6)
        np.testing.assert_allclose(J[3:, j], omega, atol=1e-6)


def test_jacobian_reference_frames_are_consistent(ur10):
    q = np.array([0.2, -1.1, 0.7, 0.3, 1.0, -0.4])
    T = ur10.frame_pose(q, "tool0")
    Jlwa = ur10.jacobian(q, "tool0")
    Jw = ur10.jacobian(q, "tool0", reference="world")
    Jl = ur10.jacobian(q, "tool0", reference="local")
    assert Jlwa.shape == (6, 6)
    # WORLD: linear part is the velocity of the point at the base origin: v_o = v_p - w x p.
    np.testing.assert_allclose(Jw[:3], Jlwa[:3] - np.cross(Jlwa[3:].T, T[:3, 3]).T, atol=1e-12)
    np.testing.assert_allclose(Jw[3:], Jlwa[3:], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3] @ Jl[3:], Jlwa[3:], atol=1e-12)
    with pytest.raises(UnknownNameError, match="'body'"):
        ur10.jacobian(q, "tool0", reference="body")


# ---------------------------------------------------------------------- validation and limits
@pytest.mark.parametrize("q, match", [
    ([0.0] * 5, "expected 6 joint values"),
    ([[0.0] * 6], "expected 6 joint values"),
    ([0, 0, float("nan"), 0, 0, 0], "elbow_joint=nan"),
    ([0, 0, 0, 0, float("inf"), 0], "wrist_2_joint=inf"),
    (["a"] * 6, "not a numeric vector"),
])
def test_bad_configurations_raise_naming_the_value(ur10, q, match):
    with pytest.raises(InvalidInputError, match=match):
        ur10.check_configuration(q)
    with pytest.raises(InvalidInputError):
        ur10.frame_pose(q, "tool0")


def test_check_configuration_returns_a_copy(ur10):
    q = [0.1] * 6
    out = ur10.check_configuration(q)
    out[0] = 5.0
    assert q[0] == 0.1 and out.dtype == float


def test_unknown_frame_raises_naming_it(ur10):
    with pytest.raises(UnknownNameError, match="unknown frame 'camera_lens'") as info:
        ur10.frame_pose(np.zeros(6), "camera_lens")
    assert "tool0" in info.value.known
    with pytest.raises(UnknownNameError):
        ur10.jacobian(np.zeros(6), "camera_lens")


def test_within_limits_and_violations(ur10):
    q = np.zeros(6)
    assert ur10.within_limits(q)
    q[2] = math.pi + 0.1
    assert not ur10.within_limits(q)
    assert ur10.within_limits(q, tol=0.2)
    (v,) = ur10.limit_violations(q)
    assert v.joint == "elbow_joint" and "elbow_joint=3.24" in str(v)
    np.testing.assert_allclose(ur10.clip_to_limits(q)[2], math.pi)


def test_random_configurations_are_within_limits_and_reproducible(panda):
    a = [panda.random_configuration(np.random.default_rng(3)) for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])
    rng = np.random.default_rng(4)
    qs = np.array([panda.random_configuration(rng) for _ in range(500)])
    assert np.all(qs >= panda.lower) and np.all(qs <= panda.upper)
    assert np.ptp(qs[:, 3]) > 0.8 * (panda.upper[3] - panda.lower[3])  # spread, not constant


def test_model_limits_are_read_only_and_with_limits_copies(ur10):
    with pytest.raises(ValueError):
        ur10.lower[0] = 0.0
    narrow = ur10.with_limits(position_limits={"shoulder_pan_joint": (-1.0, 1.0)},
                              acceleration_limits={"elbow_joint": 2.0})
    assert narrow.upper[0] == 1.0 and narrow.acceleration_limits[2] == 2.0
    assert ur10.upper[0] == pytest.approx(2 * math.pi)
    assert ur10.model.upperPositionLimit[0] == pytest.approx(2 * math.pi)
    with pytest.raises(InvalidInputError, match="shoulder_pan_joint"):
        ur10.with_limits(position_limits={"shoulder_pan_joint": (1.0, -1.0)})
    with pytest.raises(UnknownNameError):
        ur10.with_limits(velocity_limits={"nope": 1.0})


# ---------------------------------------------------------------------- check_pose
def test_check_pose_accepts_se3_and_arrays():
    T = np.eye(4)
    T[:3, :3] = rotz(0.3)
    T[:3, 3] = [1, 2, 3]
    np.testing.assert_allclose(check_pose(T), T)
    np.testing.assert_allclose(check_pose(pin.SE3(T)), T)


@pytest.mark.parametrize("mutate, match", [
    (lambda T: np.diag([1.1, 1.0, 1.0, 1.0]), "not a proper rotation"),
    (lambda T: np.diag([1.0, 1.0, -1.0, 1.0]), "not a proper rotation"),
    (lambda T: np.where(np.eye(4) > 0, np.nan, T), "NaN"),
    (lambda T: T[:3], "4x4"),
    (lambda T: np.vstack([T[:3], [0, 0, 1, 1]]), "last row"),
])
def test_check_pose_rejects_bad_poses(mutate, match):
    with pytest.raises(InvalidInputError, match=match):
        check_pose(mutate(np.eye(4)), "goal")


def test_check_pose_projects_nearly_orthonormal_rotations():
    T = np.eye(4)
    T[:3, :3] = rotz(0.4) + 3e-7 * np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    out = check_pose(T)
    np.testing.assert_allclose(out[:3, :3].T @ out[:3, :3], np.eye(3), atol=1e-14)
    np.testing.assert_allclose(out[:3, :3], rotz(0.4), atol=1e-6)
