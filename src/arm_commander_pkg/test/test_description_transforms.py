"""Tests of arm_commander.geometry.transforms against scipy's Rotation as the reference."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from arm_commander.geometry import transforms as tf

RNG_SEED = 7


def random_rotations(n: int, seed: int = RNG_SEED) -> np.ndarray:
    return Rotation.random(n, random_state=seed).as_matrix()


def test_elementary_rotations_turn_axes_the_right_way():
    np.testing.assert_allclose(tf.rotation_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(tf.rotation_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(tf.rotation_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)


def test_rpy_matches_scipy_fixed_axis_xyz():
    rng = np.random.default_rng(RNG_SEED)
    for rpy in rng.uniform(-np.pi, np.pi, (200, 3)):
        expected = Rotation.from_euler("xyz", rpy).as_matrix()  # lower case = extrinsic (fixed) axes
        np.testing.assert_allclose(tf.rpy_to_matrix(rpy), expected, atol=1e-12)


def test_matrix_rpy_round_trip():
    for R in random_rotations(300):
        rpy = tf.matrix_to_rpy(R)
        assert -np.pi / 2 <= rpy[1] <= np.pi / 2
        np.testing.assert_allclose(tf.rpy_to_matrix(rpy), R, atol=1e-10)


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2])
def test_matrix_rpy_round_trip_at_gimbal_lock(pitch):
    R = tf.rpy_to_matrix([0.3, pitch, -1.1])
    rpy = tf.matrix_to_rpy(R)
    assert rpy[0] == 0.0
    np.testing.assert_allclose(tf.rpy_to_matrix(rpy), R, atol=1e-9)


def test_quaternion_matches_scipy_and_round_trips():
    for R in random_rotations(300):
        q = tf.matrix_to_quaternion(R)
        assert q[3] >= 0.0
        assert np.linalg.norm(q) == pytest.approx(1.0)
        ref = Rotation.from_matrix(R).as_quat()  # scipy is [x, y, z, w] too
        ref = -ref if ref[3] < 0 else ref
        np.testing.assert_allclose(q, ref, atol=1e-12)
        np.testing.assert_allclose(tf.quaternion_to_matrix(q), R, atol=1e-12)


def test_quaternion_of_half_turns_is_stable():
    # Trace -1: the branch where naive w-based formulas divide by ~0.
    for axis in np.eye(3):
        R = Rotation.from_rotvec(np.pi * axis).as_matrix()
        np.testing.assert_allclose(tf.quaternion_to_matrix(tf.matrix_to_quaternion(R)), R, atol=1e-12)


def test_quaternion_to_matrix_normalises():
    q = np.array([0.1, -0.2, 0.3, 0.9])
    np.testing.assert_allclose(tf.quaternion_to_matrix(5.0 * q), Rotation.from_quat(q).as_matrix(), atol=1e-12)


def test_rpy_quaternion_round_trip():
    rpy = [0.2, -0.4, 2.5]
    np.testing.assert_allclose(tf.quaternion_to_rpy(tf.rpy_to_quaternion(rpy)), rpy, atol=1e-12)


def test_quaternion_product_composes_rotations_and_conjugate_inverts():
    Ra, Rb = random_rotations(2)
    qa, qb = tf.matrix_to_quaternion(Ra), tf.matrix_to_quaternion(Rb)
    np.testing.assert_allclose(tf.quaternion_to_matrix(tf.quaternion_multiply(qa, qb)), Ra @ Rb, atol=1e-12)
    identity = tf.quaternion_multiply(qa, tf.quaternion_conjugate(qa))
    np.testing.assert_allclose(identity, [0, 0, 0, 1], atol=1e-12)


def test_xyzrpy_matrix_round_trip():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(100):
        pose = np.concatenate((rng.uniform(-2, 2, 3), rng.uniform(-np.pi, np.pi, 3)))
        T = tf.xyzrpy_to_matrix(pose)
        np.testing.assert_allclose(T[:3, 3], pose[:3])
        np.testing.assert_allclose(tf.xyzrpy_to_matrix(tf.matrix_to_xyzrpy(T)), T, atol=1e-10)


def test_position_quaternion_round_trip():
    T = tf.xyzrpy_to_matrix([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    p, q = tf.matrix_to_pose(T)
    np.testing.assert_allclose(tf.pose_to_matrix(p, q), T, atol=1e-12)


def test_invert_compose_and_transform_points():
    Ta = tf.xyzrpy_to_matrix([1, 2, 3, 0.1, 0.2, 0.3])
    Tb = tf.xyzrpy_to_matrix([-1, 0.5, 2, -0.3, 0.7, 1.0])
    np.testing.assert_allclose(tf.compose(Ta, tf.invert_transform(Ta)), np.eye(4), atol=1e-12)
    np.testing.assert_allclose(tf.invert_transform(Ta), np.linalg.inv(Ta), atol=1e-12)
    np.testing.assert_allclose(tf.compose(Ta, Tb), Ta @ Tb, atol=1e-15)
    np.testing.assert_allclose(tf.compose(), np.eye(4))
    pts = np.array([[0, 0, 0], [1, 0, 0], [0.3, -2, 5]])
    np.testing.assert_allclose(tf.transform_points(Ta, pts), (Ta @ np.c_[pts, np.ones(3)].T).T[:, :3], atol=1e-12)
    np.testing.assert_allclose(tf.transform_points(Ta, pts[2]), (Ta @ [0.3, -2, 5, 1])[:3], atol=1e-12)


def test_rotation_angle_is_accurate_for_small_and_large_angles():
    for angle in (0.0, 1e-9, 1e-4, 1.0, np.pi - 1e-6, np.pi):
        R = Rotation.from_rotvec(angle * np.array([0.6, 0.0, 0.8])).as_matrix()
        assert tf.rotation_angle(np.eye(3), R) == pytest.approx(angle, abs=1e-12 + 1e-9 * angle)


@pytest.mark.parametrize("call, fragment", [
    (lambda: tf.rpy_to_matrix([0.1, 0.2]), "rpy: expected 3 numbers, got [0.1, 0.2]"),
    (lambda: tf.rpy_to_matrix([0.1, float("nan"), 0.0]), "rpy: expected finite numbers"),
    (lambda: tf.rpy_to_matrix(["a", 0, 0]), "rpy: expected 3 numbers, got ['a', 0, 0]"),
    (lambda: tf.xyzrpy_to_matrix([1, 2, 3]), "pose [x, y, z, roll, pitch, yaw]: expected 6 numbers"),
    (lambda: tf.quaternion_to_matrix([0, 0, 0, 0]), "zero-length quaternion"),
    (lambda: tf.matrix_to_quaternion(np.diag([1.0, 1.0, -1.0])), "not a rotation matrix"),
    (lambda: tf.matrix_to_rpy(np.ones((3, 3))), "not a rotation matrix"),
    (lambda: tf.invert_transform(np.ones((3, 3))), "T: expected a 4x4 matrix"),
    (lambda: tf.compose(np.eye(4), np.diag([1.0, 1.0, 1.0, 2.0])), "transforms[1]: last row"),
    (lambda: tf.transform_points(np.eye(4), [[1, 2]]), "points: expected shape (3,) or (n, 3)"),
])
def test_bad_input_names_the_argument_and_value(call, fragment):
    with pytest.raises(ValueError) as info:
        call()
    assert fragment in str(info.value)
