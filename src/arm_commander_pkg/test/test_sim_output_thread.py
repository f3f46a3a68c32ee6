"""OutputThread: the driver's output runs in another thread, in order, with a backlog bounded in
calls and in time; joint states are never dropped, only a queued /clock is coalesced."""
import threading
import time

import pytest

from arm_commander.sim.listener import DriverListener
from arm_commander.sim.ros.output_thread import MAX_LATENCY, OutputThread, latency_bound


class Recording(DriverListener):
    def __init__(self, gate=None):
        self.calls = []
        self.threads = set()
        self.gate = gate

    def on_clock(self, time):
        if self.gate is not None:
            assert self.gate.wait(30.0)
        self.threads.add(threading.get_ident())
        self.calls.append(("clock", time))

    def on_joint_state(self, time, names, measurement):
        if self.gate is not None:
            assert self.gate.wait(30.0)
        self.calls.append(("joint_state", time, names, measurement))

    def on_range(self, time, distance):
        if self.gate is not None:
            assert self.gate.wait(30.0)
        self.threads.add(threading.get_ident())
        self.calls.append(("range", time))

    def on_log(self, level, message):
        raise RuntimeError("a failing handler")


def test_calls_run_in_the_output_thread_in_the_order_made():
    output = OutputThread()
    target = Recording()
    listener = output.listener(target)
    expected = []
    for k in range(500):
        listener.on_range(k * 0.002, 1.0)     # not /clock: a queued /clock may be coalesced
        expected.append(("range", k * 0.002))
        if k % 4 == 0:
            listener.on_log("info", "fails, and the output goes on")
            listener.on_joint_state(k * 0.002, ("a",), k)
            expected.append(("joint_state", k * 0.002, ("a",), k))
    assert output.flush(30.0)
    output.stop()
    assert target.calls == expected
    assert target.threads and threading.get_ident() not in target.threads


def test_two_drivers_share_one_thread_in_step_order():
    output = OutputThread()
    first, second = Recording(), Recording()
    a, b = output.listener(first), output.listener(second)
    for k in range(50):
        a.on_range(k, 1.0)
        b.on_range(k, 1.0)
    assert output.flush(30.0)
    output.stop()
    assert [c[1] for c in first.calls] == list(range(50)) == [c[1] for c in second.calls]


def test_the_loop_waits_when_the_backlog_is_full():
    gate = threading.Event()
    output = OutputThread(max_pending=5)
    target = Recording(gate)
    listener = output.listener(target)
    done = threading.Event()

    def loop():
        for k in range(20):
            listener.on_joint_state(k, ("a",), k)
        done.set()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    assert not done.wait(0.5)            # blocked: the handler is held and the queue is full
    assert output.pending <= 5
    gate.set()
    assert done.wait(30.0)
    assert output.flush(30.0)
    output.stop()
    assert [c[1] for c in target.calls] == list(range(20))   # nothing dropped
    assert output.waits > 0


def test_the_loop_waits_when_the_oldest_call_is_older_than_max_latency():
    gate = threading.Event()
    output = OutputThread(max_pending=1000, max_latency=0.2)
    target = Recording(gate)
    listener = output.listener(target)
    done = threading.Event()

    def loop():
        for k in range(10):                  # far fewer than max_pending, 0.05 s apart: 0.5 s
            listener.on_joint_state(k, ("a",), k)
            time.sleep(0.05)
        done.set()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    assert not done.wait(2.0)                # the queued calls wait behind the held one for > 0.2 s
    assert output.pending < 9
    assert output.waits > 0
    gate.set()
    assert done.wait(30.0)
    assert output.flush(30.0)
    output.stop()
    assert [c[1] for c in target.calls] == list(range(10))   # every joint state, in order


def test_a_queued_clock_is_coalesced_but_never_across_a_joint_state():
    gate = threading.Event()
    output = OutputThread()
    target = Recording(gate)
    listener = output.listener(target)
    listener.on_range(-1.0, 1.0)             # held by the gate: everything after it stays queued
    deadline = time.monotonic() + 30.0
    while output.pending and time.monotonic() < deadline:
        time.sleep(0.001)                    # the output thread took it and waits at the gate
    for k in range(12):
        listener.on_clock(k)
        if k % 4 == 3:
            listener.on_joint_state(k, ("a",), k)
    gate.set()
    assert output.flush(30.0)
    output.stop()
    assert target.calls == [("range", -1.0)] + [
        c for k in (3, 7, 11) for c in (("clock", k), ("joint_state", k, ("a",), k))]
    assert output.coalesced == 9


def test_max_pending_must_be_positive():
    with pytest.raises(ValueError, match="max_pending must be >= 1, got 0"):
        OutputThread(max_pending=0)
    with pytest.raises(ValueError, match="max_latency must be > 0 s, got 0"):
        OutputThread(max_latency=0)


def test_a_paced_sim_is_held_within_one_joint_state_of_its_subscribers():
    # 125 Hz at 4x real time: one joint-state period is 2 ms of wall time; slower, the 5 ms bound.
    assert latency_bound(4.0, 125.0) == pytest.approx(0.002)
    assert latency_bound(1.0, 125.0) == MAX_LATENCY and latency_bound(1.5, 125.0) == MAX_LATENCY
    assert latency_bound(10.0, 500.0) == pytest.approx(0.0002)
    # As fast as possible there is no real time to keep close to: the throughput's bound.
    assert latency_bound(0.0, 125.0) == MAX_LATENCY and latency_bound(-1.0, 125.0) == MAX_LATENCY
