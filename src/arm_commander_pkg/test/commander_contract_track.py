"""Contract cases of moving targets (issue 13): custom frames with a velocity and tracking moves
(``track_pose``), imported by both contract modules next to commander_contract.py.

The target is a custom frame the test moves itself at a constant velocity along world x in front
of the UR10 (a thread re-stamps it with its true pose every few hundredths of a second, as a
perception node would); the tracking error is measured afterwards from the recorded joint states
(forward kinematics against the frame's true pose at each state's robot time). The figures are
printed (``-s``); bounds are generous: no test asserts on durations.
"""
from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from commander_contract import P, _fk, _rec, _wait_final

__all__ = ["test_a_custom_frame_with_a_velocity_moves", "test_track_pose_converges_follows_descends_and_stops",
           "test_tracking_ends_when_the_frame_goes_stale_or_disappears",
           "test_a_target_faster_than_the_arm_is_refused_and_nothing_moves",
           "test_a_target_leaving_the_reach_ends_the_tracking", "test_bad_tracking_goals", "mover"]

S, C = GeneralCommanderStates, CommanderErrorCode
#: The target relative to the moving frame: 10 cm above it, tool pointing down (START's orientation).
ABOVE = [0.0, 0.0, 0.10, math.pi, 0.0, -math.pi / 2]
Y, Z = 0.164, 1.0
#: stale_after of the tests [s of robot time]: the mover's updates may lag by a fraction of a wall
#: second on a loaded machine, which is several robot seconds at the suites' real-time factors.
STALE = 2.0


class _Mover:
    """A frame moving at ``speed`` along world x from x0, re-stamped with its true pose every
    ``period`` wall seconds until :meth:`pause` (then it goes stale) or :meth:`stop`."""

    def __init__(self, commander, name: str, x0: float, speed: float, period: float = 0.03) -> None:
        self.commander, self.name, self.x0, self.speed, self.period = commander, name, x0, speed, period
        self.t0 = commander.core.robot_time()
        self.velocity = [speed, 0.0, 0.0, 0.0, 0.0, 0.0]
        commander.add_custom_transform(name, [x0, Y, Z], [0, 0, 0], velocity=self.velocity, stamp=self.t0)
        self._run = threading.Event()
        self._run.set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def position(self, t: float) -> np.ndarray:
        return np.array([self.x0 + self.speed * (t - self.t0), Y, Z])

    def _loop(self) -> None:
        while not self._stop.is_set():
            if self._run.is_set():
                t = self.commander.core.robot_time()
                try:
                    self.commander.update_custom_transform_pose(self.name, list(self.position(t)), [0, 0, 0],
                                                                velocity=self.velocity, stamp=t)
                except ValueError:      # removed by the test
                    return
            time.sleep(self.period)

    def pause(self) -> None:
        self._run.clear()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(10.0)


@pytest.fixture
def mover(commander):
    movers = []

    def make(x0: float, speed: float, name: str = P + "belt_obj") -> _Mover:
        movers.append(_Mover(commander, name, x0, speed))
        return movers[-1]
    yield make
    for m in movers:
        m.stop()


def _errors_mm(commander, samples, mover: _Mover, offset) -> np.ndarray:
    """Distance of the end-effector from the target (frame's true position + offset) per sample [mm]."""
    return np.array([1000.0 * np.linalg.norm(_fk(commander, s.position)[:3, 3] - mover.position(s.time) - offset)
                     for s in samples])


def _robot_sleep(commander, seconds: float, timeout: float = 60.0) -> None:
    end, deadline = commander.core.robot_time() + seconds, time.monotonic() + timeout
    while commander.core.robot_time() < end and time.monotonic() < deadline:
        time.sleep(0.01)


def test_a_custom_frame_with_a_velocity_moves(commander):
    name = P + "moving"
    t0 = commander.core.robot_time()
    commander.add_custom_transform(name, [0.5, 0.0, 1.0], [0, 0, 0], velocity=[0.1, 0, 0, 0, 0, 0.2], stamp=t0)
    _robot_sleep(commander, 1.0)
    x1 = commander.core.frame_pose(name)[0, 3]
    t1 = commander.core.robot_time()
    assert 0.5 + 0.05 * (t1 - t0) < x1 < 0.5 + 0.15 * (t1 - t0) + 0.02, f"x {x1:.3f} after {t1 - t0:.2f} s"
    # Zero velocity: it stops where it is; bad velocities and stamps change nothing.
    commander.update_custom_transform_pose(name, velocity=[0.0] * 6)
    x2 = commander.core.frame_pose(name)[0, 3]
    for bad in ([0.1] * 5, [float("nan")] * 6, "fast"):
        with pytest.raises(ValueError, match="velocity"):
            commander.update_custom_transform_pose(name, velocity=bad)
    with pytest.raises(ValueError, match="stamp"):
        commander.update_custom_transform_pose(name, [0.6, 0, 1.0], [0, 0, 0], stamp=-1.0)
    _robot_sleep(commander, 0.5)
    assert abs(commander.core.frame_pose(name)[0, 3] - x2) < 0.005
    with pytest.raises(ValueError, match="velocity"):
        commander.add_custom_transform(P + "bad", [0.5, 0, 1], [0, 0, 0], velocity=[1, 2])
    assert P + "bad" not in commander.list_custom_transforms()


# The target's travel during the test depends on how soon tracking converges (robot seconds vary
# with load), so both cases keep the frame inside 0.35..0.9 m for any travel up to 0.5 m: starting at
# 1.05 m at -0.2 m/s met the arm stretched near its reach after a quick convergence, and too near
# the base after a slow one.
@pytest.mark.parametrize("speed,x0", [(0.1, 0.5), (-0.1, 0.85)])
def test_track_pose_converges_follows_descends_and_stops(commander, mover, speed, x0):
    m = mover(x0, speed)
    outcome = commander.track_pose(ABOVE, m.name, stale_after=STALE, wait=True, timeout=30.0)
    assert outcome.state is S.BUSY, outcome
    fb = commander.get_tracking_feedback()
    assert fb is not None and fb.converged, fb
    with _rec(commander) as rec:
        _robot_sleep(commander, 0.6)
    errors = _errors_mm(commander, rec.samples(), m, ABOVE[:3])
    print(f"\ntracking {speed} m/s ({type(commander.core).__name__}): {len(errors)} states, error median "
          f"{np.median(errors):.2f} mm, p95 {np.percentile(errors, 95):.2f} mm, max {errors.max():.2f} mm")
    assert np.median(errors) < 10.0 and np.percentile(errors, 95) < 25.0, errors
    # Descend 5 cm in the frame while it moves: converged again, 5 cm above it.
    commander.track_update([0.0, 0.0, 0.05, math.pi, 0.0, -math.pi / 2])
    assert commander.wait_for_tracking_converged(30.0), commander.get_latest_outcome()
    t = commander.core.robot_time()
    ee = commander.pose_in_frame_as_xyzrpy()
    assert abs(ee[2] - (Z + 0.05)) < 0.02 and abs(ee[0] - m.position(t)[0]) < 0.03, (ee, m.position(t))
    assert commander.stop_tracking(wait=True, timeout=20.0)
    latest = commander.get_latest_outcome()
    assert latest.state is S.SUCCEEDED and "after converging" in latest.message, latest
    assert commander.core.wait_until_at_rest(10.0)


def test_tracking_ends_when_the_frame_goes_stale_or_disappears(commander, mover):
    m = mover(0.55, 0.1)
    assert commander.track_pose(ABOVE, m.name, stale_after=STALE, wait=True, timeout=30.0).state is S.BUSY
    m.pause()
    assert _wait_final(commander) is S.ABORTED, commander.get_latest_outcome()
    latest = commander.get_latest_outcome()
    assert latest.error_code is C.UNKNOWN_NAME and "stale" in latest.message and m.name in latest.message, latest
    assert commander.core.wait_until_at_rest(10.0)
    commander.reset_state()
    m2 = mover(0.6, 0.05, name=P + "belt_obj2")
    assert commander.track_pose(ABOVE, m2.name, stale_after=STALE, wait=True, timeout=30.0).state is S.BUSY
    commander.remove_custom_transform(m2.name)
    assert _wait_final(commander) is S.ABORTED, commander.get_latest_outcome()
    latest = commander.get_latest_outcome()
    assert latest.error_code is C.UNKNOWN_NAME and "disappeared" in latest.message, latest
    assert commander.core.wait_until_at_rest(10.0)


def test_a_target_faster_than_the_arm_is_refused_and_nothing_moves(commander, mover):
    m = mover(0.6, 1.5)
    with _rec(commander) as rec:
        outcome = commander.track_pose(ABOVE, m.name, stale_after=STALE, wait=True, timeout=10.0)
    assert outcome.state is S.ABORTED and outcome.error_code is C.INVALID_INPUT, outcome
    assert "faster than the arm can track" in outcome.message and m.name in outcome.message, outcome
    moved = [max(abs(v) for v in s.velocity) for s in rec.samples()]
    assert not moved or max(moved) < 1e-3, f"the arm moved: {max(moved)} rad/s"


def test_a_target_leaving_the_reach_ends_the_tracking(commander, mover):
    # From 0.6 m the frame needs about 4 s of robot time to leave the reach (1.24 m at this
    # height): tracking has that long to start. From 0.7 m a loaded machine once used it up before
    # the goal began (refused at once: "leaves the reachable workspace 0.5 s ahead").
    m = mover(0.6, 0.15)
    assert commander.track_pose(ABOVE, m.name, stale_after=STALE, wait=True, timeout=30.0).state is S.BUSY
    assert _wait_final(commander, timeout=60.0) is S.ABORTED
    latest = commander.get_latest_outcome()
    assert latest.error_code is C.UNREACHABLE and "reachable workspace" in latest.message, latest
    assert commander.core.wait_until_at_rest(10.0)


def test_bad_tracking_goals(commander, mover):
    before = commander.current_joint_positions_as_list()
    cases = [(ABOVE, "no_such_frame", C.UNKNOWN_NAME, "no_such_frame"),
             (ABOVE, commander.get_end_effector_link(), C.INVALID_INPUT, "moves with the arm"),
             ([0.0, 0.0, float("nan"), 0, 0, 0], P + "x", C.INVALID_INPUT, "pose"),
             ([0.0, 0.0, 0.1], P + "x", C.INVALID_INPUT, "pose")]
    for pose, frame, code, needle in cases:
        outcome = commander.track_pose(pose, frame, wait=True, timeout=10.0)
        assert outcome.state is S.ABORTED and outcome.error_code is code and needle in outcome.message, outcome
        commander.reset_state()
    with pytest.raises(ValueError, match="track_pose"):
        commander.track_update(ABOVE)
    assert np.max(np.abs(np.array(commander.current_joint_positions_as_list()) - before)) < 1e-3
    # Stopped by the caller before it converged: ABORTED / CANCELLED.
    m = mover(0.3, 0.05)
    commander.track_pose(ABOVE, m.name, stale_after=STALE, wait=False)
    assert commander.stop_tracking(wait=True, timeout=20.0)
    latest = commander.get_latest_outcome()
    assert latest.state is S.ABORTED and latest.error_code is C.CANCELLED, latest
