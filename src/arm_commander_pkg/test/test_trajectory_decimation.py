"""Thinning timed trajectories for the driver (planning/trajectory_decimation.py): on the paths of a
recorded CGRAS mission, timed as the move pipeline times them, the simulated driver's quintic
interpolation (sim/interpolation.py) of the thinned trajectory follows every dense sample."""
from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

from arm_commander.planning.setup_assistant import RobotConfig
from arm_commander.planning.time_parameterization import TimingMethod, Trajectory, time_parameterize
from arm_commander.planning.trajectory_decimation import (
    MAX_PERIOD,
    POSITION_TOLERANCE,
    VELOCITY_TOLERANCE,
    decimate,
)
from arm_commander.sim.interpolation import build_trajectory

ROOT = pathlib.Path(__file__).resolve().parents[3]
PATHS = ROOT / "bench" / "data" / "cgras_paths.json"
CONFIG = ROOT / "config" / "robots" / "ur10_camera.yaml"
SAMPLE_PERIOD = 0.01


@pytest.fixture(scope="module")
def robot():
    return RobotConfig.load(CONFIG).robot_model()


@pytest.fixture(scope="module")
def moves():
    doc = json.loads(PATHS.read_text())
    return [(np.array(m["path"], dtype=float), m["velocity_scaling"], m["acceleration_scaling"]) for m in doc["moves"]]


def _largest_errors(dense: Trajectory, thin: Trajectory):
    """The largest position and velocity distance of the driver's interpolation of ``thin`` from
    the samples of ``dense``."""
    driven, _ = build_trajectory(0.0, None, thin.times, thin.positions, thin.velocities, thin.accelerations)
    q_err = v_err = 0.0
    for t, q, v in zip(dense.times[:-1], dense.positions[:-1], dense.velocities[:-1], strict=True):
        q_d, v_d, _ = driven.sample(float(t))
        q_err = max(q_err, float(np.max(np.abs(q_d - q))))
        v_err = max(v_err, float(np.max(np.abs(v_d - v))))
    return q_err, v_err


@pytest.mark.parametrize("method", [TimingMethod.AUTO, TimingMethod.TRAPEZOIDAL])
def test_the_driver_follows_every_dense_sample_of_a_thinned_mission_trajectory(robot, moves, method):
    dense_points = thin_points = 0
    for path, vs, acc in moves:
        dense = time_parameterize(robot, path, vs, acc, method=method, sample_period=SAMPLE_PERIOD)
        thin = decimate(dense)
        q_err, v_err = _largest_errors(dense, thin)
        assert q_err <= POSITION_TOLERANCE and v_err <= VELOCITY_TOLERANCE, (len(dense), len(thin), q_err, v_err)
        assert thin.times[0] == 0.0 and thin.duration == dense.duration
        assert np.array_equal(thin.positions[0], dense.positions[0])
        assert np.array_equal(thin.positions[-1], dense.positions[-1])
        assert np.max(np.diff(thin.times)) <= MAX_PERIOD + SAMPLE_PERIOD + 1e-9
        assert thin.joint_names == dense.joint_names and thin.method == dense.method
        dense_points += len(dense)
        thin_points += len(thin)
    # The smooth (TOPP-RA) timing needs a point about every 70 ms; the straight-segment timing
    # keeps many more, around each corner of its path.
    assert thin_points * (4 if method is TimingMethod.AUTO else 1) < dense_points, (thin_points, dense_points)


def test_tighter_tolerances_keep_more_points_and_still_hold(robot, moves):
    path, vs, acc = max(moves, key=lambda m: len(m[0]))
    dense = time_parameterize(robot, path, vs, acc, sample_period=SAMPLE_PERIOD)
    loose, tight = decimate(dense), decimate(dense, max_period=0.5, position_tolerance=1e-7, velocity_tolerance=1e-5)
    assert len(tight) > len(loose)
    driven, _ = build_trajectory(0.0, None, tight.times, tight.positions, tight.velocities, tight.accelerations)
    assert max(float(np.max(np.abs(driven.sample(float(t))[0] - q)))
               for t, q in zip(dense.times, dense.positions, strict=True)) <= 1e-7


def test_trajectories_with_nothing_to_drop_come_back_unchanged(robot):
    names = tuple(robot.joint_names)
    n = len(names)
    two = Trajectory(names, [0.0, 0.5], np.zeros((2, n)), np.zeros((2, n)), np.zeros((2, n)), TimingMethod.TRAPEZOIDAL)
    one = Trajectory(names, [0.0], np.zeros((1, n)), np.zeros((1, n)), np.zeros((1, n)), TimingMethod.TRAPEZOIDAL)
    assert decimate(two) is two and decimate(one) is one


@pytest.mark.parametrize("kwargs, named", [({"max_period": 0.0}, "max_period"),
                                           ({"position_tolerance": float("nan")}, "position_tolerance"),
                                           ({"velocity_tolerance": -1.0}, "velocity_tolerance"),
                                           ({"max_period": "0.1"}, "max_period")])
def test_bad_bounds_are_named(robot, moves, kwargs, named):
    path, vs, acc = moves[0]
    dense = time_parameterize(robot, path, vs, acc, sample_period=SAMPLE_PERIOD)
    with pytest.raises(ValueError, match=named):
        decimate(dense, **kwargs)
