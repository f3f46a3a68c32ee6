"""Stop ramps bring every joint to rest together, never braking harder than its limit."""
import numpy as np
import pytest

from arm_commander.sim.stop_ramp import plan_stop

LIMITS = np.array([5.0, 5.0, 7.0, 10.0, 10.0, 10.0])


@pytest.mark.parametrize("scale", [1.0, 0.5])
@pytest.mark.parametrize("seed", range(5))
def test_ramp_respects_acceleration_limits_and_stops_all_joints_together(scale, seed):
    rng = np.random.default_rng(seed)
    q0, v0 = rng.normal(size=6), rng.uniform(-2.0, 2.0, size=6)
    ramp = plan_stop(3.0, q0, v0, LIMITS, scale)
    dt = 0.002
    ts = np.arange(3.0, ramp.end_time + 0.1, dt)
    samples = [ramp.sample(t) for t in ts]
    q = np.array([s[0] for s in samples])
    v = np.array([s[1] for s in samples])
    # Finite differences of the sampled velocity: the braking actually applied.
    accel = np.diff(v, axis=0) / dt
    assert np.all(np.abs(accel) <= LIMITS * scale * (1 + 1e-9))
    # At least one joint brakes at its (scaled) limit: the stop is as short as allowed.
    assert np.max(np.abs(ramp.deceleration) / (LIMITS * scale)) == pytest.approx(1.0)
    # Velocity never changes sign (no overshoot backwards) and is zero at the end.
    assert np.all(v * v0 >= -1e-12)
    np.testing.assert_allclose(ramp.sample(ramp.end_time)[1], 0.0, atol=1e-12)
    np.testing.assert_allclose(q[-1], q0 + v0 * ramp.duration / 2)
    # Joints keep their proportions: the arm brakes along its direction of motion.
    mid = ramp.sample(3.0 + ramp.duration / 2)[1]
    np.testing.assert_allclose(mid, v0 / 2, atol=1e-12)


def test_ramp_from_rest_is_immediate():
    ramp = plan_stop(1.0, np.ones(6), np.zeros(6), LIMITS)
    assert ramp.duration == 0.0
    np.testing.assert_allclose(ramp.sample(1.0)[0], 1.0)


def test_bad_scale_is_refused():
    with pytest.raises(ValueError, match="scale"):
        plan_stop(0.0, np.zeros(6), np.ones(6), LIMITS, 0.0)
