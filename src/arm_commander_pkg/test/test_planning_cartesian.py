"""Cartesian paths of the camera in the CGRAS cell: straight lines, what stops them, and that
every returned state (and the motion between states) is valid."""
from __future__ import annotations

import numpy as np
import pytest

from arm_commander.geometry.transforms import make_transform
from arm_commander.planning.cartesian import CartesianStatus, compute_cartesian_path
from arm_commander.planning.constraints import ConstraintChecker, PathConstraints, PositionConstraint
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.kinematics import solve_ik

DOWN = np.diag([1.0, -1.0, -1.0])
Q_OVER_TANK = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])


def camera_at(robot, cell, tx, ty, height):
    """Configuration with the camera looking down at tile (tx, ty) from ``height``, and its pose."""
    T = cell.tile_centre_in_world(tx, ty).copy()
    T[:3, :3] = DOWN
    T[2, 3] += height
    result = solve_ik(robot, T, seed=Q_OVER_TANK)
    assert result.success, result.message
    return result.q, T


def assert_valid_states(scene, path, constraints=None, step=0.004):
    checker = ConstraintChecker(scene.robot, constraints)
    for a, b in zip(path[:-1], path[1:], strict=False):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        for t in np.linspace(0.0, 1.0, n + 1):
            q = a + t * (b - a)
            assert scene.is_state_valid(q).valid, scene.is_state_valid(q).describe()
            assert not checker.violations(q)


def test_straight_descent_into_the_tank(scene, robot, cell):
    q, T = camera_at(robot, cell, 1, 1, 0.30)
    target = T.copy()
    target[2, 3] -= 0.25  # 5 cm above the tile, under water
    result = compute_cartesian_path(scene, q, [target], eef_step=0.01)
    assert result.success and result.fraction == 1.0 and result.status is CartesianStatus.COMPLETE
    assert result.waypoints_reached == 1
    np.testing.assert_allclose(robot.frame_pose(result.path[-1]), target, atol=1e-6)
    positions = np.array([robot.frame_pose(p)[:3, 3] for p in result.path])
    # On the line, in steps of at most 1 cm, orientation kept.
    offsets = positions[:, :2] - T[:2, 3]
    assert np.max(np.abs(offsets)) < 1e-6
    assert np.max(np.linalg.norm(np.diff(positions, axis=0), axis=1)) <= 0.01 + 1e-9
    for p in result.path:
        np.testing.assert_allclose(robot.frame_pose(p)[:3, :3], DOWN, atol=1e-6)
    assert_valid_states(scene, result.path)


def test_several_waypoints(scene, robot, cell):
    q, T = camera_at(robot, cell, 0, 0, 0.25)
    waypoints = [T @ make_transform((0.16, 0.0, 0.0)), T @ make_transform((0.16, -0.16, 0.0))]
    result = compute_cartesian_path(scene, q, waypoints)
    assert result.success and result.waypoints_reached == 2
    np.testing.assert_allclose(robot.frame_pose(result.path[-1]), waypoints[-1], atol=1e-6)


def test_blocking_object_is_named_and_fraction_below_one(scene, robot, cell):
    q, T = camera_at(robot, cell, 1, 1, 0.30)
    target = T.copy()
    target[2, 3] -= 0.25
    scene.add_box("rock", (0.08, 0.08, 0.04), make_transform(T[:3, 3] - [0.0, 0.0, 0.15]))
    result = compute_cartesian_path(scene, q, [target])
    assert result.status is CartesianStatus.COLLISION
    assert 0.0 < result.fraction < 1.0
    assert "collision with object rock" in result.stop_reason and "rock" in result.colliding
    assert robot.frame_pose(result.path[-1])[2, 3] > T[2, 3] - 0.15  # stopped above the rock
    assert_valid_states(scene, result.path)


def test_tank_wall_stops_a_sideways_move(scene, robot, cell):
    q, T = camera_at(robot, cell, 2, 1, 0.10)  # camera inside the tank
    target = T @ make_transform((0.3, 0.0, 0.0))  # through the east wall
    result = compute_cartesian_path(scene, q, [target])
    assert result.status is CartesianStatus.COLLISION and result.fraction < 1.0
    assert "tank_wall_x_pos" in result.stop_reason
    assert_valid_states(scene, result.path)


def test_unreachable_waypoint(scene, robot, cell):
    q, T = camera_at(robot, cell, 1, 1, 0.30)
    far = make_transform((2.5, 0.0, 1.0), DOWN)
    result = compute_cartesian_path(scene, q, [far])
    assert result.status is CartesianStatus.UNREACHABLE and 0.0 < result.fraction < 1.0
    assert result.stop_reason.startswith("unreachable")
    assert_valid_states(scene, result.path)


def test_jump_threshold(scene, robot, cell):
    q, T = camera_at(robot, cell, 1, 1, 0.30)
    result = compute_cartesian_path(scene, q, [T @ make_transform((0.0, 0.0, 0.1))], jump_threshold=1e-4)
    assert result.status is CartesianStatus.JUMP and result.fraction == 0.0
    assert "jump_threshold" in result.stop_reason and len(result.path) == 1


def test_path_constraint_stops_the_path(scene, robot, cell):
    q, T = camera_at(robot, cell, 1, 1, 0.30)
    box = PositionConstraint(T[:3, 3] - 0.1, T[:3, 3] + [0.1, 0.1, 0.1])
    target = T.copy()
    target[2, 3] -= 0.25
    constraints = PathConstraints(position=[box])
    result = compute_cartesian_path(scene, q, [target], constraints=constraints)
    assert result.status is CartesianStatus.CONSTRAINT and 0.0 < result.fraction < 1.0
    assert "position constraint" in result.stop_reason
    assert_valid_states(scene, result.path, constraints)


def test_start_in_collision(scene, robot, cell):
    q, T = camera_at(robot, cell, 1, 1, 0.30)
    scene.add_sphere("bubble", 0.05, T[:3, 3])
    result = compute_cartesian_path(scene, q, [T @ make_transform((0, 0, -0.1))])
    assert result.status is CartesianStatus.COLLISION and result.fraction == 0.0
    assert "bubble" in result.stop_reason


@pytest.mark.parametrize("kwargs, error, text", [
    (dict(waypoints=[]), InvalidInputError, "at least one"),
    (dict(waypoints=[[0, 0, float("nan"), 0, 0, 0]]), InvalidInputError, "waypoints[0]"),
    (dict(waypoints=[np.eye(4), [1, 2]]), InvalidInputError, "waypoints[1]"),
    (dict(waypoints=[np.eye(4)], eef_step=0.0), InvalidInputError, "eef_step"),
    (dict(waypoints=[np.eye(4)], jump_threshold=-1), InvalidInputError, "jump_threshold"),
    (dict(waypoints=[np.eye(4)], link="flange"), UnknownNameError, "flange"),
    (dict(waypoints=[np.eye(4)], start=[0.0] * 4), InvalidInputError, "expected 6"),
])
def test_bad_input(scene, kwargs, error, text):
    start = kwargs.pop("start", Q_OVER_TANK)
    with pytest.raises(error) as info:
        compute_cartesian_path(scene, start, **kwargs)
    assert text in str(info.value)
