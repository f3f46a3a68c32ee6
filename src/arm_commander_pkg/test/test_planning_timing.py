"""Tests of arm_commander.planning.time_parameterization."""
import math
import pathlib

import numpy as np
import pytest

from arm_commander.planning.errors import InvalidInputError, TrajectoryError
from arm_commander.planning.robot_model import RobotModel
from arm_commander.planning.time_parameterization import (
    TimingMethod,
    Trajectory,
    parameterize_path,
    remove_duplicates,
    retime,
    time_parameterize,
    trapezoid_duration,
)

ROOT = pathlib.Path(__file__).resolve().parents[3]
ERD_UR10 = (ROOT / ".venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/"
            "robots/ur_description/urdf/ur10_robot.urdf")
HOME = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])
DT = 0.002  # dense sampling for the finite-difference checks


@pytest.fixture(scope="module")
def ur10():
    return RobotModel.from_urdf(ERD_UR10)


def random_path(rng, n, scale, robot):
    wp = [HOME + rng.uniform(-scale, scale, 6)]
    for _ in range(n - 1):
        wp.append(wp[-1] + rng.uniform(-scale, scale, 6))
    # A margin to the limits: a spline through waypoints on a limit would overshoot it (and
    # fall back to straight segments, tested separately).
    return np.clip(np.array(wp), robot.lower + 1.0, robot.upper - 1.0)


def check_limits_by_finite_differences(traj, vmax, amax, rel_tol=0.01):
    t, q = traj.times, traj.positions
    dt = np.diff(t)
    v = np.diff(q, axis=0) / dt[:, None]
    assert np.all(np.abs(v) <= vmax * (1 + rel_tol)), np.max(np.abs(v) / vmax)
    # Second differences on the (possibly non-uniform) grid.
    a = 2 * (v[1:] - v[:-1]) / (dt[1:] + dt[:-1])[:, None]
    assert np.all(np.abs(a) <= amax * (1 + rel_tol)), np.max(np.abs(a) / amax)
    # The reported derivatives honour the limits too.
    assert np.all(np.abs(traj.velocities) <= vmax * (1 + 1e-6))
    assert np.all(np.abs(traj.accelerations) <= amax * (1 + 1e-6))


def check_endpoints_and_waypoints(traj, path, tol=1e-6):
    assert traj.times[0] == 0.0 and np.all(np.diff(traj.times) > 0)
    np.testing.assert_array_equal(traj.positions[0], path[0])
    np.testing.assert_array_equal(traj.positions[-1], path[-1])
    np.testing.assert_array_equal(traj.velocities[0], 0.0)
    np.testing.assert_array_equal(traj.velocities[-1], 0.0)
    for w in path:
        assert np.min(np.max(np.abs(traj.positions - w), axis=1)) <= tol


@pytest.mark.parametrize("seed, n, scale", [(1, 2, 1.0), (2, 4, 0.5), (3, 7, 0.3), (4, 3, 1.5)])
@pytest.mark.parametrize("vs, as_", [(1.0, 1.0), (0.5, 0.5), (0.3, 1.0), (1.0, 0.2)])
def test_toppra_respects_scaled_limits_and_passes_the_waypoints(ur10, seed, n, scale, vs, as_):
    path = random_path(np.random.default_rng(seed), n, scale, ur10)
    traj = time_parameterize(ur10, path, vs, as_, sample_period=DT)
    assert traj.method is TimingMethod.TOPPRA and traj.fallback_reason == ""
    assert traj.joint_names == ur10.joint_names
    check_limits_by_finite_differences(traj, ur10.velocity_limits * vs,
                                       ur10.acceleration_limits * as_)
    check_endpoints_and_waypoints(traj, path)
    assert len(traj.waypoint_times) == len(path)
    for tw, w in zip(traj.waypoint_times, path, strict=False):
        np.testing.assert_allclose(traj.sample(tw)[0], w, atol=1e-6)


def test_default_sampling_is_at_most_the_period(ur10):
    path = random_path(np.random.default_rng(5), 4, 0.5, ur10)
    traj = time_parameterize(ur10, path)
    assert np.max(np.diff(traj.times)) <= 0.01 + 1e-12
    assert len(traj) >= traj.duration / 0.01


def test_straight_line_duration_is_close_to_the_exact_optimum(ur10):
    # For two waypoints the path is the segment, whose time-optimal profile is the synchronized
    # trapezoid (exact closed form).
    a = HOME
    for delta in ([1.0, 0.5, -0.3, 0.2, 0.1, 0.5], [0.05, 0, 0, 0, 0, 0.02], [3, 2, 1, 0, 0, 0]):
        b = np.clip(a + np.array(delta), ur10.lower, ur10.upper)
        best = trapezoid_duration(b - a, ur10.velocity_limits, ur10.acceleration_limits)[0]
        traj = time_parameterize(ur10, [a, b])
        assert best * (1 - 1e-6) <= traj.duration <= best * 1.01


def test_scaling_one_half_at_most_doubles_the_duration(ur10):
    for seed in (6, 7):
        path = random_path(np.random.default_rng(seed), 5, 0.6, ur10)
        t1 = time_parameterize(ur10, path).duration
        t_half = time_parameterize(ur10, path, 0.5, 0.5).duration
        # velocity-limited parts take 2x, acceleration-limited parts sqrt(2)x
        assert math.sqrt(2) * t1 * 0.99 <= t_half <= 2 * t1 * 1.01
    # A long straight sweep: D / V + V / A with the scaled limits.
    a, b = HOME - 2.0, HOME + 2.0
    a[2], b[2] = -1.5, 1.5  # the elbow's limit is pi; 3 rad at its higher limits is not limiting
    v, acc = ur10.velocity_limits, ur10.acceleration_limits
    for vs, as_ in ((0.5, 1.0), (1.0, 0.5), (0.5, 0.5)):
        t = time_parameterize(ur10, [a, b], vs, as_).duration
        D, V, A = 4.0, float(np.min(v * vs)), float(np.min(acc * as_))  # joints 0/1 limit
        assert t == pytest.approx(D / V + V / A, rel=1e-3)


def test_trapezoidal_method_stops_at_every_waypoint(ur10):
    path = random_path(np.random.default_rng(8), 4, 0.5, ur10)
    traj = time_parameterize(ur10, path, 0.8, 0.6, method="trapezoidal", sample_period=DT)
    assert traj.method is TimingMethod.TRAPEZOIDAL
    check_limits_by_finite_differences(traj, ur10.velocity_limits * 0.8,
                                       ur10.acceleration_limits * 0.6)
    check_endpoints_and_waypoints(traj, path, tol=1e-12)
    expected = sum(trapezoid_duration(b - a, ur10.velocity_limits * 0.8,
                                      ur10.acceleration_limits * 0.6)[0]
                   for a, b in zip(path[:-1], path[1:], strict=False))
    assert traj.duration == pytest.approx(expected, rel=1e-12)
    for tw, w in zip(traj.waypoint_times, path, strict=False):
        i = int(np.argmin(np.abs(traj.times - tw)))
        assert traj.times[i] == pytest.approx(tw)
        np.testing.assert_allclose(traj.positions[i], w, atol=1e-12)
        np.testing.assert_allclose(traj.velocities[i], 0.0, atol=1e-12)
    # Straight segments: every sample lies on its segment (collinear with its end points).
    k = np.searchsorted(traj.waypoint_times, traj.times, side="right") - 1
    k = np.clip(k, 0, len(path) - 2)
    for qi, ki in zip(traj.positions, k, strict=False):
        d = path[ki + 1] - path[ki]
        u = float((qi - path[ki]) @ d / (d @ d))
        np.testing.assert_allclose(qi, path[ki] + u * d, atol=1e-12)


def test_auto_falls_back_when_the_spline_leaves_the_limits(ur10):
    # Elbow up to its limit and back, unevenly spaced: the spline overshoots the limit.
    hi = ur10.upper[2]
    path = np.array([HOME, HOME, HOME])
    path[:, 2] = [hi - 1.0, hi, hi - 0.2]
    path[:, 0] = [0.0, 0.1, 1.5]
    traj = time_parameterize(ur10, path, sample_period=DT)
    assert traj.method is TimingMethod.TRAPEZOIDAL
    assert "position limits" in traj.fallback_reason
    assert np.all(traj.positions <= ur10.upper + 1e-12)
    check_limits_by_finite_differences(traj, ur10.velocity_limits, ur10.acceleration_limits)
    with pytest.raises(TrajectoryError, match="position limits"):
        time_parameterize(ur10, path, method="toppra")


def test_single_point_and_duplicates(ur10):
    one = time_parameterize(ur10, [HOME])
    assert one.method is TimingMethod.SINGLE_POINT and len(one) == 1 and one.duration == 0.0
    np.testing.assert_array_equal(one.positions[0], HOME)
    same = time_parameterize(ur10, [HOME, HOME, HOME + 1e-12])
    assert same.method is TimingMethod.SINGLE_POINT
    b, c = HOME + 0.3, HOME + np.array([0.5, 0.1, 0, 0, 0, 0.4])
    with_dups = time_parameterize(ur10, [HOME, HOME, b, b, b, c, c])
    clean = time_parameterize(ur10, [HOME, b, c])
    assert with_dups.duration == pytest.approx(clean.duration, rel=1e-12)
    np.testing.assert_allclose(with_dups.positions, clean.positions)
    np.testing.assert_array_equal(remove_duplicates(np.array([HOME, HOME, b])),
                                  np.array([HOME, b]))


@pytest.mark.parametrize("kwargs, match", [
    (dict(velocity_scaling=0.0), "velocity_scaling must be in"),
    (dict(velocity_scaling=1.5), "velocity_scaling must be in"),
    (dict(acceleration_scaling=-0.5), "acceleration_scaling must be in"),
    (dict(acceleration_scaling=float("nan")), "acceleration_scaling must be in"),
    (dict(sample_period=0.0), "sample_period"),
    (dict(method="spline"), "unknown timing method 'spline'"),
])
def test_invalid_options_raise(ur10, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        time_parameterize(ur10, [HOME, HOME + 0.1], **kwargs)


@pytest.mark.parametrize("path, match", [
    ([HOME, HOME + np.nan], "waypoint 1 joint 0 is nan"),
    (np.zeros((3, 5)), r"\(m x 6\)"),
    (np.zeros((0, 6)), "m >= 1"),
    ("path", "not a numeric"),
])
def test_invalid_paths_raise(ur10, path, match):
    with pytest.raises(InvalidInputError, match=match):
        time_parameterize(ur10, path)


def test_waypoints_outside_the_position_limits_raise(ur10):
    bad = HOME.copy()
    bad[2] = 4.0  # elbow limit is pi
    with pytest.raises(InvalidInputError, match="waypoint 1 elbow_joint=4 is outside"):
        time_parameterize(ur10, [HOME, bad])


def test_points_are_joint_trajectory_points(ur10):
    traj = time_parameterize(ur10, [HOME, HOME + 0.2])
    pts = list(traj.points())
    assert len(pts) == len(traj) and pts[0][0] == 0.0 and pts[-1][0] == traj.duration
    t, q, v, a = pts[-1]
    assert q == traj.positions[-1].tolist() and v == [0.0] * 6 and len(a) == 6


def test_explicit_limits_are_validated():
    with pytest.raises(InvalidInputError, match="velocity_limits"):
        parameterize_path([[0.0], [1.0]], [0.0], [1.0], ["j"])
    with pytest.raises(InvalidInputError, match="acceleration_limits: expected 1"):
        parameterize_path([[0.0], [1.0]], [1.0], [1.0, 2.0], ["j"])
    traj = parameterize_path([[0.0], [1.0]], [1.0], [1.0], ["j"])  # 1 joint works too
    assert traj.duration == pytest.approx(2.0, rel=1e-3)  # triangular: 2 * sqrt(1 / 1)


def test_sample_interpolates_and_clamps(ur10):
    path = random_path(np.random.default_rng(9), 3, 0.4, ur10)
    traj = time_parameterize(ur10, path)
    for i in (0, 5, len(traj) - 1):
        q, v, a = traj.sample(traj.times[i])
        np.testing.assert_allclose(q, traj.positions[i], atol=1e-12)
        np.testing.assert_allclose(v, traj.velocities[i], atol=1e-9)
    t = 0.5 * (traj.times[10] + traj.times[11])
    q, v, _ = traj.sample(t)
    assert np.all(np.minimum(traj.positions[10], traj.positions[11]) - 1e-6 <= q)
    assert np.all(q <= np.maximum(traj.positions[10], traj.positions[11]) + 1e-6)
    np.testing.assert_allclose(traj.sample(-1.0)[0], path[0])
    np.testing.assert_allclose(traj.sample(traj.duration + 5)[0], path[-1])
    np.testing.assert_array_equal(traj.sample(traj.duration + 5)[1], 0.0)
    with pytest.raises(InvalidInputError, match="not finite"):
        traj.sample(float("nan"))


def test_trajectory_validates_its_arrays():
    z = np.zeros((2, 1))
    with pytest.raises(InvalidInputError, match="strictly increase"):
        Trajectory(("j",), np.array([0.0, 0.0]), z, z, z, TimingMethod.TOPPRA)
    with pytest.raises(InvalidInputError, match="positions must have shape"):
        Trajectory(("j",), np.array([0.0, 1.0]), np.zeros((2, 2)), z, z, TimingMethod.TOPPRA)
    traj = Trajectory(("j",), np.array([0.0, 1.0]), z, z, z, TimingMethod.TOPPRA)
    with pytest.raises(ValueError):
        traj.times[0] = 1.0


def test_retime_an_existing_trajectory_slower(ur10):
    path = random_path(np.random.default_rng(10), 4, 0.4, ur10)
    fast = time_parameterize(ur10, path)
    slow = retime(fast, ur10, 0.25, 0.25)
    # 4x for velocity-limited stretches, 2x for acceleration-limited ones
    assert 1.95 * fast.duration < slow.duration < 4.05 * fast.duration
    np.testing.assert_allclose(slow.positions[-1], path[-1])
    check_limits_by_finite_differences(slow, ur10.velocity_limits * 0.25,
                                       ur10.acceleration_limits * 0.25, rel_tol=0.02)


def _dense_toppra_duration(path, vmax, amax, n_grid=6000):
    """Duration of a dense-grid toppra solve of the same spline and limits (the reference)."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    knots = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))))
    grid = np.union1d(np.linspace(0.0, knots[-1], n_grid + 1), knots)
    instance = algo.TOPPRA([constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
                            constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1))],
                           ta.SplineInterpolator(knots, path, bc_type="not-a-knot"), gridpoints=grid)
    instance.compute_parameterization(0.0, 0.0)
    sd, ss = instance.problem_data.sd_vec, instance.problem_data.gridpoints
    return float(np.sum(2.0 * np.diff(ss) / np.maximum(sd[:-1] + sd[1:], 1e-300)))


@pytest.mark.parametrize("seed, n, scale", [(5, 2, 1.0), (6, 3, 0.2), (7, 6, 0.6), (8, 25, 0.05)])
def test_duration_is_within_five_per_cent_of_a_dense_grid_solve(ur10, seed, n, scale):
    # The grid follows the path's length and turning (tens of points on a short gentle path):
    # the duration stays near the time-optimal one of a dense grid.
    path = random_path(np.random.default_rng(seed), n, scale, ur10)
    traj = parameterize_path(path, ur10.velocity_limits, ur10.acceleration_limits, ur10.joint_names,
                             method=TimingMethod.TOPPRA)
    reference = _dense_toppra_duration(path, ur10.velocity_limits, ur10.acceleration_limits)
    assert 0.999 <= traj.duration / reference <= 1.05, traj.duration / reference


def test_gridpoints_follow_length_and_turning():
    from arm_commander.planning import toppra_path as tp

    straight = tp.SplinePath.through(np.array([np.zeros(6), np.full(6, 0.1)]))
    assert tp.turning(straight) == pytest.approx(0.0, abs=1e-12)
    assert len(tp.gridpoints(straight)) == tp.MIN_GRIDPOINTS + 1
    # A quarter circle in the plane of joints 1 and 2 (radius 1): the tangent turns by pi / 2.
    angles = np.linspace(0.0, math.pi / 2, 30)
    arc_points = np.zeros((30, 6))
    arc_points[:, 0], arc_points[:, 1] = np.cos(angles), np.sin(angles)
    arc = tp.SplinePath.through(arc_points)
    assert tp.turning(arc) == pytest.approx(math.pi / 2, rel=0.02)
    grid = tp.gridpoints(arc)
    assert np.all(np.isin(arc.knots, grid)) and grid[0] == 0.0 and grid[-1] == arc.length
    expected = math.ceil(tp.GRIDPOINTS_PER_UNIT * arc.length + tp.GRIDPOINTS_PER_TURN * tp.turning(arc))
    assert expected > tp.MIN_GRIDPOINTS and expected + 1 <= len(grid) <= expected + 1 + len(arc.knots)


def test_constraints_are_built_once_per_limits_and_results_do_not_depend_on_the_cache(ur10):
    from arm_commander.planning import toppra_path as tp

    vmax, amax = ur10.velocity_limits * 0.7, ur10.acceleration_limits * 0.3
    first = tp.constraints(vmax, amax)
    assert tp.constraints(vmax.copy(), amax.copy()) is first
    assert tp.constraints(vmax * 0.5, amax) is not first
    path = random_path(np.random.default_rng(9), 4, 0.4, ur10)
    cached = parameterize_path(path, ur10.velocity_limits, ur10.acceleration_limits, ur10.joint_names, 0.7, 0.3)
    tp._CONSTRAINTS.clear()
    fresh = parameterize_path(path, ur10.velocity_limits, ur10.acceleration_limits, ur10.joint_names, 0.7, 0.3)
    np.testing.assert_array_equal(cached.times, fresh.times)
    np.testing.assert_array_equal(cached.positions, fresh.positions)
