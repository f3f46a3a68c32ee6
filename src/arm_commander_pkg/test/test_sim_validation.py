"""validate_trajectory: every kind of bad trajectory is refused with its code and a message
naming the bad value; a good one comes back in the driver's joint order with absolute times."""
import math

import numpy as np
import pytest

from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.joint_limits import RobotDescriptionError, limits_from_urdf
from arm_commander.sim.trajectory import ErrorCode, TrajectoryCommand, TrajectoryPoint, TrajectoryRejected
from arm_commander.sim.validation import validate_trajectory
from sim_test_helpers import HOME, JOINTS, URDF

NOW = 10.0


@pytest.fixture(scope="module")
def limits():
    return limits_from_urdf(URDF.read_text(), JOINTS, SimDriverConfig().joints.acceleration_limits)


def point(t, q, v=None, a=None):
    return TrajectoryPoint(t, tuple(q), tuple(v) if v is not None else (), tuple(a) if a is not None else ())


def good_points():
    q1 = HOME + 0.2
    return [point(0.0, HOME, np.zeros(6)), point(1.0, q1, np.zeros(6))]


def rejected(limits, command, now=NOW):
    with pytest.raises(TrajectoryRejected) as err:
        validate_trajectory(command, limits, now)
    return err.value


def test_limits_come_from_the_urdf(limits):
    assert limits.velocity.tolist() == [2.16, 2.16, 3.15, 3.2, 3.2, 3.2]
    assert limits.upper[2] == pytest.approx(math.pi)
    assert limits.effort[0] == 330.0


def test_unknown_urdf_joint_is_named():
    with pytest.raises(RobotDescriptionError, match="'wrist_4_joint' is not in the robot description"):
        limits_from_urdf(URDF.read_text(), ("wrist_4_joint",), {"wrist_4_joint": 1.0})


def test_good_trajectory_is_reordered_and_absolute(limits):
    names = list(reversed(JOINTS))
    pts = [TrajectoryPoint(p.time_from_start, p.positions[::-1], p.velocities[::-1]) for p in good_points()]
    valid = validate_trajectory(TrajectoryCommand.of(names, pts), limits, NOW)
    np.testing.assert_allclose(valid.positions[1], HOME + 0.2)
    np.testing.assert_allclose(valid.times, [NOW, NOW + 1.0])
    assert valid.accelerations is None and valid.velocities.shape == (2, 6)


@pytest.mark.parametrize("names, fragment", [
    (JOINTS[:5] + ("elbow_joint",), "duplicate joint name(s) ['elbow_joint']"),
    (JOINTS[:5] + ("wrist_4_joint",), "unknown joint name(s) ['wrist_4_joint']"),
    (JOINTS[:5], "missing joint name(s) ['wrist_3_joint']"),
])
def test_bad_joint_names_are_invalid_joints(limits, names, fragment):
    pts = [point(0.0, HOME[:len(names)]), point(1.0, HOME[:len(names)])]
    err = rejected(limits, TrajectoryCommand.of(names, pts))
    assert err.code is ErrorCode.INVALID_JOINTS
    assert fragment in err.message


def test_no_points(limits):
    err = rejected(limits, TrajectoryCommand.of(JOINTS, []))
    assert err.code is ErrorCode.INVALID_GOAL and "no points" in err.message


@pytest.mark.parametrize("pts, fragment", [
    ([point(0.0, HOME[:5])], "point 0: 5 positions for 6 joints"),
    ([point(0.0, HOME, np.zeros(6)), point(1.0, HOME, np.zeros(5))], "point 1: 5 velocities for 6 joints"),
    ([point(0.0, HOME, np.zeros(6)), point(1.0, HOME)], "point 1: 0 velocities"),
    ([point(0.0, HOME), point(1.0, HOME, np.zeros(6))], "point 1: has velocities but point 0 has none"),
    ([point(0.0, HOME, None, np.zeros(6))], "accelerations given without velocities"),
])
def test_inconsistent_lengths(limits, pts, fragment):
    err = rejected(limits, TrajectoryCommand.of(JOINTS, pts))
    assert err.code is ErrorCode.INVALID_GOAL
    assert fragment in err.message


@pytest.mark.parametrize("field", ["positions", "velocities", "time"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_numbers(limits, field, bad):
    q, v, t = HOME.copy(), np.zeros(6), 1.0
    if field == "positions":
        q[3] = bad
    elif field == "velocities":
        v[3] = bad
    else:
        t = bad
    err = rejected(limits, TrajectoryCommand.of(JOINTS, [point(0.0, HOME, np.zeros(6)), point(t, q, v)]))
    assert err.code is ErrorCode.INVALID_GOAL
    assert f"point 1: {'time_from_start' if field == 'time' else field}" in err.message
    assert str(bad) in err.message
    if field != "time":
        assert "wrist_1_joint" in err.message


@pytest.mark.parametrize("times, fragment", [
    ((0.0, 1.0, 1.0), "point 2 at 1.0 s follows point 1 at 1.0 s"),
    ((0.0, 2.0, 1.0), "point 2 at 1.0 s follows point 1 at 2.0 s"),
    ((-0.5, 1.0, 2.0), "point 0: time_from_start -0.5 s is negative"),
])
def test_times_must_increase_strictly(limits, times, fragment):
    err = rejected(limits, TrajectoryCommand.of(JOINTS, [point(t, HOME) for t in times]))
    assert err.code is ErrorCode.INVALID_GOAL and fragment in err.message


def test_position_outside_limits(limits):
    q = HOME.copy()
    q[2] = 3.3  # elbow limit is +-pi
    err = rejected(limits, TrajectoryCommand.of(JOINTS, [point(0.0, HOME), point(2.0, q)]))
    assert err.code is ErrorCode.INVALID_GOAL
    assert "point 1: position of elbow_joint 3.3 rad is outside its limits [-3.14159, 3.14159]" in err.message


def test_velocity_above_limit(limits):
    v = np.zeros(6)
    v[0] = -2.5  # shoulder pan limit 2.16
    err = rejected(limits, TrajectoryCommand.of(JOINTS, [point(0.0, HOME, np.zeros(6)), point(2.0, HOME + 1, v)]))
    assert err.code is ErrorCode.INVALID_GOAL
    assert "point 1: velocity of shoulder_pan_joint -2.5 rad/s exceeds its limit 2.16 rad/s" in err.message


def test_old_header_timestamp(limits):
    command = TrajectoryCommand.of(JOINTS, good_points(), start_time=NOW - 5.0)
    err = rejected(limits, command)
    assert err.code is ErrorCode.OLD_HEADER_TIMESTAMP and "before the current time" in err.message


def test_points_in_the_past_are_dropped(limits):
    pts = [point(t, HOME + 0.1 * t, np.zeros(6)) for t in (0.0, 0.5, 1.0, 1.5)]
    valid = validate_trajectory(TrajectoryCommand.of(JOINTS, pts, start_time=NOW - 0.7), limits, NOW)
    assert valid.dropped == 2
    np.testing.assert_allclose(valid.times, [NOW + 0.3, NOW + 0.8])
