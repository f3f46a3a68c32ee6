"""The safety latch's rules, the pacing of sim time against a (fake) wall clock, and the /clock bound."""
import pytest

from arm_commander.sim.pacing import MAX_LAG, ClockGate, Pacer
from arm_commander.sim.safety import SafetyMode, SafetyState


def test_protective_stop_latches_until_reset():
    s = SafetyState()
    assert s.protective_stop("forearm_link touched tank")
    assert not s.accepts_motion and "forearm_link touched tank" in s.refusal()
    assert not s.protective_stop("another contact")  # the first reason is kept
    assert s.message == "forearm_link touched tank"
    ok, _ = s.reset()
    assert ok and s.mode is SafetyMode.NORMAL and s.accepts_motion


def test_estop_latches_and_resets_only_when_released():
    s = SafetyState()
    s.protective_stop("contact")
    assert s.set_estop(True)
    assert s.mode is SafetyMode.ESTOP
    ok, message = s.reset()
    assert not ok and "still engaged" in message and s.mode is SafetyMode.ESTOP
    s.set_estop(False)
    assert s.mode is SafetyMode.ESTOP  # releasing does not reset
    assert not s.protective_stop("contact")  # ESTOP dominates
    ok, _ = s.reset()
    assert ok and s.mode is SafetyMode.NORMAL


class FakeClock:
    def __init__(self):
        self.now = 100.0
        self.slept = []

    def __call__(self):
        return self.now

    def sleep(self, dt):
        self.slept.append(dt)
        self.now += dt


def test_pacer_sleeps_by_the_real_time_factor():
    clock = FakeClock()
    pacer = Pacer(4.0, clock, clock.sleep)
    pacer.anchor(0.0)
    for k in range(1, 101):
        pacer.wait_until(k * 0.002)
    # 0.2 s of sim time at factor 4 takes 0.05 s of (fake) wall time.
    assert clock.now - 100.0 == pytest.approx(0.05)


def test_pacer_reanchors_when_far_behind_instead_of_bursting():
    clock = FakeClock()
    pacer = Pacer(1.0, clock, clock.sleep)
    pacer.anchor(0.0)
    clock.now += 1.0          # a long stall (render) at sim time 0
    pacer.wait_until(0.002)   # far behind: re-anchor, no sleep
    assert clock.slept == []
    pacer.wait_until(0.004)   # then paced again from the new anchor
    assert clock.slept == [pytest.approx(0.002)]
    assert MAX_LAG < 1.0


def test_unlimited_pacer_never_sleeps():
    clock = FakeClock()
    pacer = Pacer(0.0, clock, clock.sleep)
    pacer.anchor(0.0)
    for k in range(10):
        pacer.wait_until(k)
    assert clock.slept == []


def test_clock_gate_bounds_the_wall_rate_but_keeps_every_must_step():
    clock = FakeClock()
    gate = ClockGate(1000.0, clock)         # at most one a wall ms, besides the joint-state steps
    published = []
    for step in range(1, 41):               # 40 steps 0.25 wall ms apart (a fast sim)
        clock.now += 0.00025
        if gate.admit(must=step % 4 == 0):
            published.append(step)
    assert published[0] == 1
    assert all(s in published for s in range(4, 41, 4))       # every joint-state step
    assert set(published) == set(range(4, 41, 4)) | {1}        # nothing else within 1 ms of the last
    slow = ClockGate(1000.0, clock)         # 2 wall ms a step (real time): every step publishes
    for _ in range(10):
        clock.now += 0.002
        assert slow.admit(must=False)


def test_clock_gate_without_a_bound_admits_every_step():
    gate = ClockGate(0.0, FakeClock())       # the clock never moves: still every step
    assert all(gate.admit(must=False) for _ in range(100))
