"""Tests of the closed-form hot path of the IK front-end (planning/ik_fast): each helper against
the general code it stands in for, on the real UR10 model."""
import math
import pathlib

import numpy as np
import pinocchio as pin
import pytest

from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.ik_fast import pose_errors, quick_pose, quick_vector, ranked_candidates
from arm_commander.planning.ik_ur import nearest_equivalents
from arm_commander.planning.kinematics import KinematicsSolver, solve_ik, solver_for
from arm_commander.planning.robot_model import RobotModel, check_pose

ROOT = pathlib.Path(__file__).resolve().parents[3]
ERD_UR10 = (ROOT / ".venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/"
            "robots/ur_description/urdf/ur10_robot.urdf")


@pytest.fixture(scope="module")
def ur10():
    return RobotModel.from_urdf(ERD_UR10, end_effector_link="tool0")


def reference_ranking(raw, seed, lower, upper):
    """What the front-end did before ik_fast: vectorised shifts, then a stable sort."""
    shifted, ok = nearest_equivalents(np.array(raw), np.array(seed), np.array(lower), np.array(upper))
    good = shifted[ok]
    order = np.argsort(np.sum((good - np.array(seed)) ** 2, axis=1), kind="stable")
    return good[order], [int(i) for i in np.flatnonzero(~ok)]


@pytest.mark.parametrize("limits", [None, (-1.5, 2.0), (-0.5, 0.5)])
def test_ranked_candidates_equal_the_vectorised_shifts_and_sort(ur10, limits):
    robot = ur10 if limits is None else RobotModel.from_urdf(
        ERD_UR10, end_effector_link="tool0", position_limits={n: limits for n in ur10.joint_names})
    ur = solver_for(robot).ur
    rng = np.random.default_rng(3)
    lower, upper = robot.lower.tolist(), robot.upper.tolist()
    rejected_seen = 0
    for i in range(300):
        T = robot.frame_pose(rng.uniform(-math.pi, math.pi, 6))
        # seeds inside the limits, far outside them, and exactly on them
        seed = [rng.uniform(-9.0, 9.0, 6), robot.random_configuration(rng), robot.upper][i % 3]
        raw = ur.raw_solutions(T, seed_q6=float(seed[5]))
        good, rejected = ranked_candidates(raw, seed.tolist(), lower, upper)
        expected, expected_rejected = reference_ranking(raw, seed.tolist(), lower, upper)
        assert rejected == expected_rejected
        assert len(good) == len(expected)
        if good:
            assert np.max(np.abs(np.array(good) - expected)) <= 1e-12
            assert all(robot.within_limits(q) for q in good)
        rejected_seen += len(rejected)
    if limits is not None:
        assert rejected_seen > 0  # the narrow limits did exercise the rejection path


def test_ranked_candidates_on_the_limit_tolerance_band_and_far_seeds():
    lower, upper = [-1.0, -3.0, -6.0, -0.2, 0.0, -math.pi], [1.0, 3.0, 6.0, 0.2, 2.0, math.pi]
    rng = np.random.default_rng(8)
    raws = [[-1.0 - 5e-10, 3.0 + 5e-10, 6.0 + 2 * math.pi, 0.2 + 5e-10, 2.0 + 4 * math.pi, -math.pi],
            [0.0, 0.0, 0.0, 0.2 + 2e-9, 0.0, 0.0]]  # in the 1e-9 band (clipped); beyond it
    # (the first row's last joint is exactly π from a zero seed: the tie goes as numpy's round)
    raws += rng.uniform(-20.0, 20.0, (200, 6)).tolist()
    # seeds: inside, far outside, on the limits, and one 2π below the band (so the seed's
    # variant of the first row is 2π below it, and the shift back must land in the band)
    for seed in ([0.0] * 6, [20.0, -20.0, 15.0, -30.0, 9.0, 40.0], [-1.0, 3.0, 6.0, 0.2, 0.0, math.pi],
                 [-1.0 - 2 * math.pi, 3.0 + 2 * math.pi, 0.0, 0.2 + 2 * math.pi, 0.0, 0.0]):
        good, rejected = ranked_candidates(raws, seed, lower, upper)
        expected, expected_rejected = reference_ranking(raws, seed, lower, upper)
        assert rejected == expected_rejected and 0 < len(rejected) < len(raws)
        assert np.max(np.abs(np.array(good) - expected)) <= 1e-12


def test_quick_pose_accepts_exact_poses_only(ur10):
    T = ur10.frame_pose(np.array([0.3, -1.2, 1.1, -0.4, 1.3, 0.2]))
    assert quick_pose(T) is T
    assert np.array_equal(check_pose(T), T)
    noisy = T.copy()
    noisy[:3, :3] += 4e-7 * np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    mirrored = T.copy()
    mirrored[:3, 0] *= -1.0
    nan_position = T.copy()
    nan_position[1, 3] = np.nan
    nan_rotation = T.copy()
    nan_rotation[0, 0] = np.inf
    last_row = T.copy()
    last_row[3, 3] = 1.0 + 1e-9
    for value in (noisy, mirrored, nan_position, nan_rotation, last_row, T.astype(np.float32),
                  T.tolist(), T[:3], pin.SE3(T[:3, :3], T[:3, 3])):
        assert quick_pose(value) is None
    # What the quick check passes on, the full check still decides as before.
    assert np.max(np.abs(check_pose(noisy)[:3, :3] - T[:3, :3])) < 1e-6
    for value in (mirrored, nan_position, nan_rotation):
        with pytest.raises(InvalidInputError):
            check_pose(value)


def test_quick_vector_copies_finite_float_vectors_only():
    v = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    out = quick_vector(v, 6)
    assert out is not v and np.array_equal(out, v)
    for value in (v[:5], v.astype(np.float32), v.tolist(), np.array([0.0] * 5 + [np.nan]),
                  np.array([np.inf, -np.inf, 0, 0, 0, 0]), v.reshape(2, 3)):
        assert quick_vector(value, 6) is None


def test_pose_errors_equal_the_log_map_norm(ur10):
    model, data = ur10.model, ur10.new_data()
    fid = ur10.frame_id("tool0")
    rng = np.random.default_rng(11)
    for k in range(200):
        q = ur10.random_configuration(rng)
        T = ur10.frame_pose(ur10.random_configuration(rng) if k % 2 else q, "tool0")
        if k % 4 == 1:  # rotations by almost exactly π
            T[:3, :3] = ur10.frame_pose(q, "tool0")[:3, :3] @ pin.exp3(np.array([0.0, math.pi - 1e-7, 0.0]))
        dp, dr = pose_errors(model, data, q, fid, T.tolist())
        M = ur10.frame_placement(q, "tool0")
        assert dp == pytest.approx(np.linalg.norm(M.translation - T[:3, 3]), abs=1e-14)
        assert dr == pytest.approx(np.linalg.norm(pin.log3(M.rotation.T @ T[:3, :3])), abs=1e-9)
        if k % 2 == 0 and k % 4 != 1:
            assert dp < 1e-14 and dr < 1e-14


def test_solve_ik_leaves_the_callers_target_and_seed_alone(ur10):
    T = ur10.frame_pose(np.array([0.5, -1.0, 1.0, -1.0, 1.0, 0.0]))
    seed = np.array([0.4, -0.9, 0.8, -1.1, 1.2, 0.1])
    T0, seed0 = T.copy(), seed.copy()
    res = solve_ik(ur10, T, seed=seed, validity_fn=lambda q: (q.__setitem__(0, 99.0), True)[1])
    assert res.success and res.q[0] != 99.0  # validity_fn got a copy of the answer
    assert np.array_equal(T, T0) and np.array_equal(seed, seed0)


def test_refinement_path_still_runs_when_the_closed_form_misses_the_tolerance(ur10):
    # Tolerances below what the closed form reaches in floating point: every candidate takes
    # the Newton refinement, which cannot reach them either; the answer is then the numeric
    # solver's, so the hot path's early return is not the only way out.
    from arm_commander.planning.ik_numeric import NumericIkOptions

    opts = NumericIkOptions(position_tolerance=1e-300, orientation_tolerance=1e-300, max_attempts=2,
                            max_iterations=5)
    solver = KinematicsSolver(ur10, numeric_options=opts)
    res = solver.solve(ur10.frame_pose(np.array([0.5, -1.0, 1.0, -1.0, 1.0, 0.0])))
    assert not res.success and res.solver == "numeric"
