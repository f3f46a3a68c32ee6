"""Tests of the IK solvers: closed-form UR (ik_ur), numerical (ik_numeric) and the front-end
(kinematics.solve_ik and friends)."""
import itertools
import math
import pathlib

import numpy as np
import pytest

from arm_commander.planning.errors import (
    CollisionError,
    InvalidInputError,
    JointLimitError,
    UnknownNameError,
    UnreachableError,
    UnsupportedKinematicsError,
)
from arm_commander.planning.ik_numeric import IkMode, NumericIkOptions
from arm_commander.planning.ik_ur import URKinematics, nearest_equivalent, nearest_equivalents
from arm_commander.planning.kinematics import (
    IkStatus,
    KinematicsSolver,
    ik_solutions,
    rotation_from,
    solve_ik,
    solve_orientation_ik,
    solve_position_ik,
    solver_for,
)
from arm_commander.planning.robot_model import RobotModel

ROOT = pathlib.Path(__file__).resolve().parents[3]
ERD = ROOT / ".venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots"
ERD_UR10 = ERD / "ur_description/urdf/ur10_robot.urdf"
ERD_UR5 = ERD / "ur_description/urdf/ur5_robot.urdf"
ERD_UR3 = ERD / "ur_description/urdf/ur3_robot.urdf"
CGRAS_URDF = ROOT / "urdf/ur10_camera.urdf"
PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))
TOL = 1e-9


def panda_urdf():
    import pybullet_data
    return pathlib.Path(pybullet_data.getDataPath()) / "franka_panda/panda.urdf"


def ur10_robot():
    """The CGRAS UR10 with its camera tip when the URDF exists, else the plain UR10 / tool0."""
    if CGRAS_URDF.exists():
        robot = RobotModel.from_urdf(CGRAS_URDF)
        if robot.has_frame("ee_tip"):
            return RobotModel.from_urdf(CGRAS_URDF, end_effector_link="ee_tip")
    return RobotModel.from_urdf(ERD_UR10, end_effector_link="tool0")


@pytest.fixture(scope="module")
def ur10():
    return ur10_robot()


@pytest.fixture(scope="module")
def panda():
    return RobotModel.from_urdf(panda_urdf(), joint_names=PANDA_ARM)


def pose_errors(robot, q, T, frame=None):
    M = robot.frame_pose(q, frame)
    dp = float(np.linalg.norm(M[:3, 3] - T[:3, 3]))
    R = M[:3, :3].T @ T[:3, :3]
    # atan2 form: acos(trace) loses half the digits near zero angle.
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return dp, math.atan2(s, 0.5 * (np.trace(R) - 1.0))


def assert_pose(robot, q, T, frame=None, tol=TOL):
    dp, dr = pose_errors(robot, q, T, frame)
    assert dp <= tol and dr <= tol, (dp, dr)


# ---------------------------------------------------------------------- UR structure detection
@pytest.mark.parametrize("urdf, expected", [
    (ERD_UR10, (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922)),
    (ERD_UR5, (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823)),
    (ERD_UR3, (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819)),
    pytest.param(CGRAS_URDF, (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
                 marks=pytest.mark.skipif(not CGRAS_URDF.exists(), reason="no CGRAS URDF")),
])
def test_ur_parameters_are_detected_from_the_model(urdf, expected):
    ur = URKinematics(RobotModel.from_urdf(urdf))
    p = ur.params
    np.testing.assert_allclose([p.d1, p.a2, p.a3, p.d4, p.d5, p.d6], expected, atol=1e-9)
    assert ur.flange_frame == "tool0"


@pytest.mark.skipif(not CGRAS_URDF.exists(), reason="no CGRAS URDF")
def test_cgras_base_transform_includes_the_pedestal():
    ur = URKinematics(RobotModel.from_urdf(CGRAS_URDF))
    # DH base on the shoulder axis at base_link height (0.8 m above world).
    np.testing.assert_allclose(ur.base_transform[:3, 3], [0.0, 0.0, 0.8], atol=1e-9)
    assert "ee_tip" in ur.tool_frames and "tool0" in ur.tool_frames


def test_non_ur_robots_are_rejected_with_the_failed_check(panda):
    with pytest.raises(UnsupportedKinematicsError, match="6 joints"):
        URKinematics(panda)
    six = RobotModel.from_urdf(panda_urdf(), joint_names=PANDA_ARM[:6])
    with pytest.raises(UnsupportedKinematicsError, match="not UR kinematics"):
        URKinematics(six)
    solver = KinematicsSolver(panda)
    assert solver.ur is None and "6 joints" in solver.ur_unsupported_reason
    with pytest.raises(UnsupportedKinematicsError):
        KinematicsSolver(panda, use_closed_form=True)


def test_frames_not_on_the_last_link_are_not_closed_form_frames(ur10):
    ur = solver_for(ur10).ur
    assert ur.supports_frame("tool0") and not ur.supports_frame("forearm_link")
    with pytest.raises(InvalidInputError, match="forearm_link"):
        ur.tool_transform("forearm_link")


# ---------------------------------------------------------------------- closed form round trips
def test_all_closed_form_branches_reproduce_the_pose(ur10):
    ur = solver_for(ur10).ur
    rng = np.random.default_rng(11)
    counts = []
    for _ in range(300):
        q = ur10.random_configuration(rng)
        T = ur10.frame_pose(q)
        sols = ur.solutions(T)
        counts.append(len(sols))
        assert 1 <= len(sols) <= 8
        for s in sols:
            assert all(-math.pi < v <= math.pi for v in s)
            assert_pose(ur10, np.array(s), T, tol=1e-10)
        # The original configuration is one of the branches (up to 2π per joint).
        d = [np.max(np.abs(np.angle(np.exp(1j * (np.array(s) - q))))) for s in sols]
        assert min(d) < 1e-7
    assert counts.count(8) > 200  # generic poses have all eight branches


def test_branches_are_distinct_for_a_generic_pose(ur10):
    ur = solver_for(ur10).ur
    q = np.array([0.4, -1.2, 1.1, -0.8, 1.2, 0.3])
    sols = np.array(ur.solutions(ur10.frame_pose(q)))
    assert len(sols) == 8
    for a, b in itertools.combinations(sols, 2):
        assert np.max(np.abs(np.angle(np.exp(1j * (a - b))))) > 1e-3


def test_solve_ik_round_trips_from_random_seeds(ur10):
    rng = np.random.default_rng(12)
    for _ in range(300):
        q = ur10.random_configuration(rng)
        T = ur10.frame_pose(q)
        seed = ur10.random_configuration(rng)
        res = solve_ik(ur10, T, seed=seed)
        assert res.success and res.reason == "success" and res.solver == "ur_analytic"
        assert ur10.within_limits(res.q)
        assert_pose(ur10, res.q, T)
        assert res.position_error <= TOL and res.orientation_error <= TOL


def test_solution_is_the_nearest_of_all_branches_and_2pi_variants(ur10):
    """Brute force over every branch and every 2π shift within limits."""
    ur = solver_for(ur10).ur
    rng = np.random.default_rng(13)
    lo, hi = ur10.lower, ur10.upper
    for _ in range(15):
        T = ur10.frame_pose(ur10.random_configuration(rng))
        seed = ur10.random_configuration(rng)
        best = math.inf
        for s in ur.solutions(T):
            options = [[v + 2 * math.pi * k for k in range(-2, 3)
                        if lo[j] - 1e-9 <= v + 2 * math.pi * k <= hi[j] + 1e-9]
                       for j, v in enumerate(s)]
            for combo in itertools.product(*options):
                best = min(best, float(np.sum((np.array(combo) - seed) ** 2)))
        res = solve_ik(ur10, T, seed=seed)
        assert float(np.sum((res.q - seed) ** 2)) == pytest.approx(best, abs=1e-9)


def test_seed_at_a_solution_returns_that_solution(ur10):
    q = np.array([5.5, -4.0, 2.0, 4.5, -5.0, 6.0])  # beyond ±π on most joints
    res = solve_ik(ur10, ur10.frame_pose(q), seed=q + 0.01)
    np.testing.assert_allclose(res.q, q, atol=1e-9)


def test_nearest_equivalent_respects_limits():
    lo, hi = [-math.pi] * 2, [math.pi] * 2
    assert nearest_equivalent([3.0, 0.1], [4.0, 6.5], lo, hi) == pytest.approx([3.0, 0.1])
    wide_lo, wide_hi = [-2 * math.pi] * 2, [2 * math.pi] * 2
    assert nearest_equivalent([3.0, -0.1], [-3.0, 6.0], wide_lo, wide_hi) == \
        pytest.approx([3.0 - 2 * math.pi, -0.1 + 2 * math.pi])
    # 0.1 + 2π would be nearer the seed 6.5 but exceeds the 2π limit.
    assert nearest_equivalent([0.1], [6.5], [-2 * math.pi], [2 * math.pi]) == pytest.approx([0.1])
    assert nearest_equivalent([3.0, 0.1], [0, 0], [-1, -1], [1, 1]) is None
    shifted, ok = nearest_equivalents(np.array([[3.0, 0.1], [0.5, 0.2]]), np.zeros(2),
                                      np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    assert ok.tolist() == [False, True]
    np.testing.assert_allclose(shifted[1], [0.5, 0.2])


def test_wrist_singularity_keeps_the_seed_wrist_angle(ur10):
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.0, 0.7])  # wrist_2 = 0: axes 4 and 6 aligned
    T = ur10.frame_pose(q)
    seed = q.copy()
    seed[5] = 1.9
    res = solve_ik(ur10, T, seed=seed)
    assert res.success
    assert_pose(ur10, res.q, T)
    assert abs(res.q[5] - 1.9) < 1e-6


def test_slightly_non_ideal_ur_is_refined_to_1e9(tmp_path):
    text = ERD_UR10.read_text()
    # Move the wrist-2 axis 0.2 mm off the wrist-1 axis: no longer exactly UR.
    old = '<origin rpy="0.0 0.0 0.0" xyz="0.0 0.1149 0.0"/>'
    assert text.count(old) == 1
    urdf = tmp_path / "ur10_off.urdf"
    urdf.write_text(text.replace(old, '<origin rpy="0.0 0.0 0.0" xyz="0.0002 0.1149 0.0"/>'))
    robot = RobotModel.from_urdf(urdf)
    with pytest.raises(UnsupportedKinematicsError, match="do not intersect"):
        URKinematics(robot)
    solver = KinematicsSolver(robot, structure_tolerance=1e-3)
    assert solver.ur is not None
    rng = np.random.default_rng(14)
    refined = 0
    for _ in range(40):
        q = robot.random_configuration(rng)
        T = robot.frame_pose(q)
        res = solve_ik(robot, T, seed=q + 0.05, solver=solver)
        assert res.success
        assert_pose(robot, res.q, T)
        refined += res.attempts > 0
        assert np.max(np.abs(res.q - q)) < 1e-2  # still the branch of the seed
    assert refined == 40


# ---------------------------------------------------------------------- failure reasons
def test_unreachable_pose_reports_unreachable(ur10):
    T = np.eye(4)
    T[:3, 3] = [5.0, 0.0, 1.0]
    res = solve_ik(ur10, T)
    assert not res.success and res.q is None
    assert res.reason == "unreachable" and res.reason is IkStatus.UNREACHABLE
    assert "out of reach" in res.message
    with pytest.raises(UnreachableError):
        res.raise_for_status()


def test_pose_reachable_only_outside_limits_reports_joint_limits(ur10):
    narrow = ur10.with_limits(position_limits={"shoulder_pan_joint": (-0.1, 0.1)})
    T = ur10.frame_pose(np.array([1.0, -1.0, 1.0, -1.0, 1.0, 0.0]))
    res = solve_ik(narrow, T)
    assert res.reason == "joint limits"
    assert res.candidates == 8 and res.rejected_by_limits == 8
    assert "shoulder_pan_joint" in res.message
    with pytest.raises(JointLimitError):
        res.raise_for_status()
    assert solve_ik(ur10, T).success


def test_validity_rejection_reports_collision_with_names(ur10):
    T = ur10.frame_pose(np.array([0.5, -1.0, 1.0, -1.0, 1.0, 0.0]))
    res = solve_ik(ur10, T, validity_fn=lambda q: (False, ["forearm_link", "tank_wall"]))
    assert res.reason == "collision"
    assert res.contacts == ("forearm_link", "tank_wall")
    assert res.rejected_by_validity == res.candidates == 8
    assert "tank_wall" in res.message
    with pytest.raises(CollisionError) as info:
        res.raise_for_status()
    assert info.value.contacts == ("forearm_link", "tank_wall")


def test_validity_fn_skips_to_the_next_nearest_solution(ur10):
    q = np.array([0.5, -1.0, 1.0, -1.0, 1.0, 0.0])
    T = ur10.frame_pose(q)
    first = solve_ik(ur10, T, seed=q)
    np.testing.assert_allclose(first.q, q, atol=1e-9)
    seen = []

    def not_the_seed(x):
        seen.append(x)
        return float(np.max(np.abs(x - q))) > 1e-6

    res = solve_ik(ur10, T, seed=q, validity_fn=not_the_seed)
    assert res.success and res.rejected_by_validity == 1
    assert np.max(np.abs(res.q - q)) > 1e-3
    assert_pose(ur10, res.q, T)
    second = sorted(np.sum((s - q) ** 2) for s in ik_solutions(ur10, T, seed=q))[1]
    assert np.sum((res.q - q) ** 2) == pytest.approx(second, abs=1e-9)
    assert len(seen) == 2


def test_validity_fn_may_return_an_object_or_a_bool(ur10):
    class Verdict:
        valid = False
        contacts = ("camera_housing",)

    T = ur10.frame_pose(np.array([0.5, -1.0, 1.0, -1.0, 1.0, 0.0]))
    res = solve_ik(ur10, T, validity_fn=lambda q: Verdict())
    assert res.reason == "collision" and res.contacts == ("camera_housing",)
    assert solve_ik(ur10, T, validity_fn=lambda q: False).contacts == ()
    assert solve_ik(ur10, T, validity_fn=lambda q: True).success


def test_ik_solutions_lists_distinct_valid_solutions_nearest_first(ur10):
    q = np.array([0.2, -1.3, 1.4, -0.7, 1.1, 0.4])
    T = ur10.frame_pose(q)
    sols = ik_solutions(ur10, T, seed=q)
    assert len(sols) == 8
    d = [float(np.sum((s - q) ** 2)) for s in sols]
    assert d == sorted(d) and d[0] < 1e-16
    for s in sols:
        assert_pose(ur10, s, T)
    only_positive_elbow = ik_solutions(ur10, T, seed=q, validity_fn=lambda x: x[2] > 0)
    assert 0 < len(only_positive_elbow) < 8 and all(s[2] > 0 for s in only_positive_elbow)


def test_nearly_orthonormal_target_is_solved_for_the_nearest_rotation(ur10):
    T = ur10.frame_pose(np.array([0.5, -1.0, 1.0, -1.0, 1.0, 0.0]))
    noisy = T.copy()
    noisy[:3, :3] += 4e-7 * np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]])  # e.g. float32 input
    res = solve_ik(ur10, noisy)
    assert res.success
    assert_pose(ur10, res.q, T, tol=1e-6)


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("pose, match", [
    (np.full((4, 4), np.nan), "NaN"),
    (np.eye(3), "4x4"),
    (np.diag([1.0, 2.0, 1.0, 1.0]), "not a proper rotation"),
    ("pose", "not a numeric 4x4"),
])
def test_bad_target_poses_raise(ur10, pose, match):
    with pytest.raises(InvalidInputError, match=match):
        solve_ik(ur10, pose)


def test_bad_seed_frame_and_mode_raise(ur10):
    T = ur10.frame_pose(np.zeros(6))
    with pytest.raises(InvalidInputError, match="seed: expected 6"):
        solve_ik(ur10, T, seed=[0.0] * 5)
    with pytest.raises(InvalidInputError, match="shoulder_pan_joint=nan"):
        solve_ik(ur10, T, seed=[np.nan] + [0.0] * 5)
    with pytest.raises(UnknownNameError, match="'gripper'"):
        solve_ik(ur10, T, frame="gripper")
    with pytest.raises(InvalidInputError, match="unknown IK mode 'yaw'"):
        solve_ik(ur10, T, mode="yaw")
    with pytest.raises(InvalidInputError, match="position: expected 3"):
        solve_position_ik(ur10, [1.0, 2.0])
    with pytest.raises(InvalidInputError, match="position: expected finite numbers"):
        solve_position_ik(ur10, [1.0, np.nan, 0.0])
    with pytest.raises(InvalidInputError, match="not of unit length"):
        solve_orientation_ik(ur10, [0.0, 0.0, 0.0, 2.0])
    with pytest.raises(InvalidInputError, match="max_attempts"):
        NumericIkOptions(max_attempts=0)


def test_solver_of_another_robot_is_refused(ur10, panda):
    with pytest.raises(InvalidInputError, match="another RobotModel"):
        solve_ik(ur10, np.eye(4), solver=solver_for(panda))


# ---------------------------------------------------------------------- numeric solver (Panda)
def test_panda_numeric_round_trips_with_restarts(panda):
    rng = np.random.default_rng(21)
    ok, restarts = 0, 0
    n = 60
    for _ in range(n):
        q = panda.random_configuration(rng)
        T = panda.frame_pose(q)
        res = solve_ik(panda, T, seed=panda.random_configuration(rng), rng=rng)
        assert res.solver == "numeric"
        if res.success:
            ok += 1
            assert panda.within_limits(res.q)
            assert_pose(panda, res.q, T)
            restarts += res.attempts > 1
    assert ok / n >= 0.97
    assert restarts > 0  # some targets needed random restarts


def test_panda_seed_near_solution_converges_to_it(panda):
    q = np.array([0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5])
    res = solve_ik(panda, panda.frame_pose(q), seed=q + 0.02)
    assert res.success and res.attempts == 1
    assert np.max(np.abs(res.q - q)) < 0.05


def test_panda_unreachable_and_joint_limits(panda):
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]
    fast = NumericIkOptions(max_attempts=6)
    res = solve_ik(panda, T, options=fast)
    assert res.reason == "unreachable" and "smallest error" in res.message
    # Limits boxed tightly around one configuration; the target comes from a far one.
    qa = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    qb = np.array([1.5, 0.4, 0.5, -1.2, 0.3, 1.2, -0.5])
    boxed = panda.with_limits(position_limits={n: (v - 0.05, v + 0.05)
                                               for n, v in zip(PANDA_ARM, qa, strict=False)})
    res = solve_ik(boxed, panda.frame_pose(qb), options=fast)
    assert res.reason == "joint limits" and "outside" in res.message


def test_numeric_results_are_reproducible(panda):
    T = panda.frame_pose(np.array([1.0, 0.5, -0.5, -1.5, 0.5, 1.5, 0.0]))
    seed = np.array([-2.0, -1.0, 2.0, -0.5, -2.0, 3.0, 2.0])  # far: needs restarts
    a = solve_ik(panda, T, seed=seed)
    b = solve_ik(panda, T, seed=seed)
    np.testing.assert_array_equal(a.q, b.q)


def test_numeric_validity_rejection_is_collision(panda):
    T = panda.frame_pose(np.array([0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]))
    res = solve_ik(panda, T, validity_fn=lambda q: (False, "panda_hand"),
                   options=NumericIkOptions(max_attempts=4))
    assert res.reason == "collision" and res.contacts == ("panda_hand",)


# ---------------------------------------------------------------------- position / orientation
@pytest.mark.parametrize("robot_name", ["ur10", "panda"])
def test_position_only_ik(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    rng = np.random.default_rng(31)
    for _ in range(20):
        q = robot.random_configuration(rng)
        p = robot.frame_pose(q)[:3, 3]
        res = solve_position_ik(robot, p, seed=robot.random_configuration(rng), rng=rng)
        assert res.success and res.mode is IkMode.POSITION
        assert np.linalg.norm(robot.frame_pose(res.q)[:3, 3] - p) <= TOL
        assert robot.within_limits(res.q)


@pytest.mark.parametrize("robot_name", ["ur10", "panda"])
def test_orientation_only_ik(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    rng = np.random.default_rng(32)
    for _ in range(20):
        R = robot.frame_pose(robot.random_configuration(rng))[:3, :3]
        res = solve_orientation_ik(robot, R, seed=robot.random_configuration(rng), rng=rng)
        assert res.success and res.mode is IkMode.ORIENTATION
        Rq = robot.frame_pose(res.q)[:3, :3]
        assert np.max(np.abs(Rq - R)) <= 1e-8


def test_orientation_accepts_quaternions(ur10):
    q_xyzw = [0.0, 0.0, math.sin(0.35), math.cos(0.35)]  # 0.7 rad about z
    R = rotation_from(q_xyzw)
    np.testing.assert_allclose(R[:2, :2], [[math.cos(0.7), -math.sin(0.7)],
                                           [math.sin(0.7), math.cos(0.7)]], atol=1e-12)
    res = solve_orientation_ik(ur10, q_xyzw)
    assert res.success
    np.testing.assert_allclose(ur10.frame_pose(res.q)[:3, :3], R, atol=1e-8)


def test_position_goal_out_of_reach_is_unreachable(ur10):
    res = solve_position_ik(ur10, [4.0, 0.0, 1.0], options=NumericIkOptions(max_attempts=4))
    assert res.reason == "unreachable"


def test_full_pose_on_a_frame_before_the_wrist_uses_the_numeric_solver(ur10):
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.4, 0.7])
    T = ur10.frame_pose(q, "wrist_2_link")
    res = solve_ik(ur10, T, frame="wrist_2_link", seed=q + 0.05)
    assert res.success and res.solver == "numeric"
    assert_pose(ur10, res.q, T, "wrist_2_link")
