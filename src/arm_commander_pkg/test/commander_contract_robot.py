"""Contract cases of the robot's side (issue 12): the speed slider, a protective stop and its
reset, servoing through the velocity controller. Imported by both contract modules next to
commander_contract.py; each defines a ``robot_controls`` fixture (what a teach-pendant operator
or the sim-only trigger would do) with

    set_speed_slider(fraction) -> None
    trigger_protective_stop() -> None
    running_controllers() -> set of controller names running now

No test asserts on wall time: durations compared are the robot-time execution times the
commander reports.
"""
from __future__ import annotations

import threading
import time

from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from commander_contract import FAR, START, _rec, _wait_final, _wait_moving

__all__ = ["test_speed_slider_half_takes_twice_as_long_in_robot_time",
           "test_protective_stop_mid_move_aborts_naming_it_and_reset_recovers",
           "test_servo_switches_to_the_velocity_controller_and_back",
           "test_protective_stop_during_servo_then_reset_restores_the_trajectory_controller"]

S, C = GeneralCommanderStates, CommanderErrorCode
TRAJECTORY_CONTROLLER = "scaled_pos_joint_traj_controller"
VELOCITY_CONTROLLER = "joint_group_vel_controller"


def test_speed_slider_half_takes_twice_as_long_in_robot_time(commander, robot_controls):
    full = commander.move_to_joint_pose(FAR)
    assert full.state is S.SUCCEEDED, full
    commander.reset_state()
    assert commander.move_to_joint_pose(START).state is S.SUCCEEDED
    commander.reset_state()
    robot_controls.set_speed_slider(0.5)
    try:
        half = commander.move_to_joint_pose(FAR)
    finally:
        robot_controls.set_speed_slider(1.0)
    assert half.state is S.SUCCEEDED, half
    assert full.execution_time > 0
    ratio = half.execution_time / full.execution_time
    assert ratio > 1.5, f"slider 0.5: {half.execution_time:.2f} s vs {full.execution_time:.2f} s at 1.0"


def test_protective_stop_mid_move_aborts_naming_it_and_reset_recovers(commander, robot_controls):
    rec = _rec(commander)
    commander.move_to_joint_pose(FAR, wait=False)
    try:
        _wait_moving(commander, rec)
    finally:
        rec.stop()
    robot_controls.trigger_protective_stop()
    assert _wait_final(commander) is S.ABORTED
    outcome = commander.get_latest_outcome()
    assert "protective stop (safety mode PROTECTIVE_STOP)" in outcome.message, outcome
    assert outcome.error_code is C.EXECUTION_FAILED
    commander.reset_state()
    # A new move during the stop: ABORTED naming it, nothing sent.
    refused = commander.move_to_joint_pose(START)
    assert refused.state is S.ABORTED and "protective stop" in refused.message, refused
    commander.reset_state()
    ok, message = commander.reset_robot(timeout=20.0)
    assert ok, message
    assert "unlock_protective_stop" in message and "play" in message, message
    again = commander.move_to_joint_pose(START)
    assert again.state is S.SUCCEEDED, again


def test_servo_switches_to_the_velocity_controller_and_back(commander, robot_controls):
    assert TRAJECTORY_CONTROLLER in robot_controls.running_controllers()
    seen = []
    stop = threading.Event()

    def watch() -> None:
        while not stop.is_set():
            seen.append(frozenset(robot_controls.running_controllers()))
            time.sleep(0.05)
    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        outcome = commander.servo_robot([0.0, 0.0, 0.03, 0.0, 0.0, 0.0], time=1.5)
    finally:
        stop.set()
        watcher.join(5.0)
    assert outcome.state is S.SUCCEEDED, outcome
    assert any(VELOCITY_CONTROLLER in s and TRAJECTORY_CONTROLLER not in s for s in seen), seen
    running = robot_controls.running_controllers()
    assert TRAJECTORY_CONTROLLER in running and VELOCITY_CONTROLLER not in running, running
    commander.reset_state()
    # Cancelled servo: switched back too.
    commander.servo_robot([0.02, 0.0, 0.0, 0.0, 0.0, 0.0], wait=False, time=10.0)
    deadline = time.monotonic() + 30.0
    while VELOCITY_CONTROLLER not in robot_controls.running_controllers():
        assert time.monotonic() < deadline, "the velocity controller never started"
        time.sleep(0.05)
    assert commander.abort_move(wait=True, timeout=20.0)
    deadline = time.monotonic() + 20.0
    while TRAJECTORY_CONTROLLER not in robot_controls.running_controllers():
        assert time.monotonic() < deadline, "not switched back to the trajectory controller after the cancel"
        time.sleep(0.05)
    # A trajectory runs again.
    commander.reset_state()
    assert commander.move_to_joint_pose(START).state is S.SUCCEEDED


def test_protective_stop_during_servo_then_reset_restores_the_trajectory_controller(commander, robot_controls):
    # The driver's controller stopper stops the velocity controller on the stop; the servo's
    # switch back (BEST_EFFORT) and the reset's controller check leave the trajectory controller
    # running, so moves run again after reset_robot.
    commander.servo_robot([0.0, 0.0, 0.02, 0.0, 0.0, 0.0], wait=False, time=20.0)
    deadline = time.monotonic() + 30.0
    while VELOCITY_CONTROLLER not in robot_controls.running_controllers():
        assert time.monotonic() < deadline, "the velocity controller never started"
        time.sleep(0.05)
    robot_controls.trigger_protective_stop()
    assert _wait_final(commander) is not S.SUCCEEDED
    commander.reset_state()
    ok, message = commander.reset_robot(timeout=20.0)
    assert ok, message
    running = robot_controls.running_controllers()
    assert TRAJECTORY_CONTROLLER in running and VELOCITY_CONTROLLER not in running, (running, message)
    again = commander.move_to_joint_pose(START)
    assert again.state is S.SUCCEEDED, again
