"""The UR-controller imitation of SimDriver without ROS: mode machine, speed slider, I/O,
exclusive controllers and the stale velocity command brake. The real SimDriver with real
PyBullet and the real URDF (robot alone); assertions on sim-time behaviour only.
"""
from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest

from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.controllers import BEST_EFFORT, STRICT, ControllerManager
from arm_commander.sim.driver import DriverListener, SimDriver
from arm_commander.sim.io import FUN_SET_ANALOG_OUT, FUN_SET_DIGITAL_OUT, FUN_SET_FLAG, FUN_SET_TOOL_VOLTAGE, IOState
from arm_commander.sim.motion import GoalStatus
from arm_commander.sim.robot_modes import ProgramState, RobotMode, RobotModes, URSafetyMode
from arm_commander.sim.speed_scaling import SpeedScaling
from arm_commander.sim.trajectory import ErrorCode, TrajectoryCommand, TrajectoryGoal, TrajectoryPoint
from sim_test_helpers import JOINTS, URDF

TRAJ, VEL = "scaled_pos_joint_traj_controller", "joint_group_vel_controller"


class Recorder(DriverListener):
    def __init__(self):
        self.accepted, self.rejected, self.finished, self.states, self.speed, self.io = [], [], [], [], [], []

    def on_goal_accepted(self, goal_id):
        self.accepted.append(goal_id)

    def on_goal_rejected(self, goal_id, code, message):
        self.rejected.append((goal_id, code, message))

    def on_goal_finished(self, outcome):
        self.finished.append(outcome)

    def on_robot_state(self, time, state):
        self.states.append(state)

    def on_speed_scaling(self, time, factor):
        self.speed.append(factor)

    def on_io_states(self, time, io):
        self.io.append(io)

    def outcome(self, goal_id):
        found = [o for o in self.finished if o.goal_id == goal_id]
        return found[-1] if found else None


@pytest.fixture
def make_driver():
    drivers = []

    def make(**controller):
        config = SimDriverConfig().replace(range_finder=dataclasses.replace(SimDriverConfig().range_finder, frame=""),
                                           camera=dataclasses.replace(SimDriverConfig().camera, frame=""))
        if controller:
            config = config.replace(robot_controller=dataclasses.replace(config.robot_controller, **controller))
        rec = Recorder()
        d = SimDriver(config, URDF.read_text(), rec)
        drivers.append(d)
        return d, rec
    yield make
    for d in drivers:
        d.close()


def run_until(d, predicate, limit):
    end = d.time + limit
    while d.time < end:
        d.step()
        if predicate():
            return True
    return predicate()


def pan_goal(d, delta, duration):
    q = d.measurement.position.copy()
    target = q.copy()
    target[0] += delta
    points = (TrajectoryPoint(duration, tuple(target), (0.0,) * 6),)
    return TrajectoryGoal(TrajectoryCommand(JOINTS, points, None)), target


def executed_time(d, rec, goal_id, delta, duration):
    """Sim time from acceptance until the arm passes half way, doubled (a rest-to-rest cubic is
    symmetric), so settling is not counted."""
    goal, target = pan_goal(d, delta, duration)
    start = d.measurement.position[0]
    d.submit_goal(goal_id, goal)
    d.step()
    t0 = d.time
    assert run_until(d, lambda: (d.measurement.position[0] - (start + delta / 2)) * delta >= 0, 4 * duration + 2)
    half = d.time - t0
    assert run_until(d, lambda: rec.outcome(goal_id) is not None, 4 * duration + 2)
    assert rec.outcome(goal_id).status is GoalStatus.SUCCEEDED, rec.outcome(goal_id)
    return 2 * half


# ---------------------------------------------------------------------- pure state machines

def test_mode_machine_power_brakes_program_protective_stop_and_estop():
    m = RobotModes(program_running=False, unlock_delay=5.0)
    assert m.robot_mode is RobotMode.RUNNING and not m.program_running and not m.moving_allowed
    assert m.play() == (True, "Starting program") and m.moving_allowed
    assert m.pause()[0] and m.program is ProgramState.PAUSED and m.program_running and not m.moving_allowed
    assert m.play()[0] and m.stop() == (True, "Stopped") and not m.stop()[0]
    assert m.play()[0]
    assert m.protective_stop("contact", now=10.0) and not m.protective_stop("again", now=10.1)
    assert m.safety_mode is URSafetyMode.PROTECTIVE_STOP and not m.program_running
    assert m.play() == (False, "Failed to execute: play")
    ok, answer = m.unlock_protective_stop(now=12.0)
    assert not ok and "5s after occurrence" in answer
    assert m.unlock_protective_stop(now=15.0) == (True, "Protective stop releasing")
    assert m.safety_mode is URSafetyMode.NORMAL and not m.program_running  # play again
    assert m.play()[0]
    assert m.set_estop(True)
    assert m.safety_mode is URSafetyMode.ROBOT_EMERGENCY_STOP and m.robot_mode is RobotMode.POWER_OFF
    assert not m.power_on()[0] and not m.recover(20.0)[0]
    assert m.set_estop(False) and m.safety_mode is URSafetyMode.NORMAL and m.robot_mode is RobotMode.POWER_OFF
    assert not m.brake_release()[0] and not m.play()[0]
    assert m.power_on() == (True, "Powering on") and m.robot_mode is RobotMode.IDLE
    assert m.brake_release() == (True, "Brake releasing") and m.robot_mode is RobotMode.RUNNING
    assert m.play()[0] and m.moving_allowed


def test_speed_slider_bounds_and_factor():
    s = SpeedScaling()
    for bad in (0.0, 0.005, 1.01, float("nan"), "x"):
        ok, message = s.set_slider(bad)
        assert not ok and "speed slider" in message
    assert s.slider == 1.0
    assert s.set_slider(0.25)[0] and s.factor(True) == 0.25 and s.factor(False) == 0.0


def test_io_pins_functions_and_refusals():
    io = IOState()
    assert io.set_io(FUN_SET_DIGITAL_OUT, 3, 1.0)[0] and io.snapshot().digital_out[3]
    assert io.set_io(FUN_SET_DIGITAL_OUT, 17, 1.0)[0] and io.snapshot().digital_out[17]  # tool output 1
    assert not io.set_io(FUN_SET_DIGITAL_OUT, 18, 1.0)[0]
    assert not io.set_io(FUN_SET_DIGITAL_OUT, 2, 0.5)[0]
    assert io.set_io(FUN_SET_ANALOG_OUT, 1, 0.4)[0] and io.snapshot().analog_out[1] == pytest.approx(0.4)
    assert not io.set_io(FUN_SET_ANALOG_OUT, 1, 1.5)[0]
    assert io.set_io(FUN_SET_TOOL_VOLTAGE, 0, 24)[0] and io.snapshot().tool_voltage == 24
    assert not io.set_io(FUN_SET_TOOL_VOLTAGE, 0, 5)[0]
    ok, message = io.set_io(FUN_SET_FLAG, 0, 1.0)
    assert not ok and "not (yet) supported" in message
    assert io.set_digital_input(4, True)[0] and io.snapshot().digital_in[4]


def test_controllers_are_exclusive_and_follow_the_program():
    c = ControllerManager(JOINTS, TRAJ, VEL)
    assert c.active == TRAJ
    ok, message, _, _ = c.switch([VEL], [], STRICT)
    assert not ok and "resource conflict" in message and c.active == TRAJ
    assert not c.switch(["nope"], [], STRICT)[0]
    assert not c.switch([TRAJ], [], STRICT)[0]       # already running
    assert c.switch([TRAJ, "nope"], [], BEST_EFFORT)[0] and c.active == TRAJ
    assert c.switch([VEL], [TRAJ], STRICT)[0] and c.active == VEL
    assert c.program_stopped() == [VEL] and c.active == ""
    assert c.program_started() == [VEL] and c.active == VEL
    states = {i.name: i.state for i in c.list()}
    assert states == {TRAJ: "stopped", VEL: "running", "joint_state_controller": "running",
                      "speed_scaling_state_controller": "running"}


def test_a_bad_strictness_code_is_refused_and_nothing_switches():
    c = ControllerManager(JOINTS, TRAJ, VEL)
    for code in (3, 99, -1):
        ok, message, stopped, started = c.switch([VEL], [TRAJ], code)
        assert not ok and f"strictness {code}" in message and (stopped, started) == ([], [])
        assert c.active == TRAJ
    assert c.switch([TRAJ, "nope"], [], 0)[0] and c.active == TRAJ   # 0 = unset = BEST_EFFORT


# ---------------------------------------------------------------------- with the real SimDriver

def test_goal_rejected_while_the_program_is_stopped_then_accepted_after_play(make_driver):
    d, rec = make_driver(start_program_running=False)
    q0 = d.measurement.position.copy()
    goal, target = pan_goal(d, 0.2, 1.0)
    d.submit_goal("early", goal)
    d.run_for(0.5)
    (_, code, message), = rec.rejected
    assert code is ErrorCode.INVALID_GOAL and "Controller is not running" in message and "play" in message
    assert np.allclose(d.measurement.position, q0, atol=1e-4)
    assert d.dashboard("play") == (True, "Starting program")
    d.submit_goal("g", goal)
    assert run_until(d, lambda: rec.outcome("g") is not None, 5.0)
    assert rec.outcome("g").status is GoalStatus.SUCCEEDED
    assert rec.states[-1].modes.program_running


@pytest.mark.parametrize("slider", [0.5, 0.25])
def test_slider_stretches_trajectory_time_by_one_over_slider(make_driver, slider):
    d, rec = make_driver()
    nominal = executed_time(d, rec, "nominal", 0.3, 1.0)
    assert d.set_speed_slider(slider)[0]
    d.step()
    assert rec.speed and rec.states[-1].speed_scaling == pytest.approx(slider)
    slow = executed_time(d, rec, "slow", -0.3, 1.0)
    assert slow / nominal == pytest.approx(1 / slider, rel=0.05)


def test_protective_stop_latches_and_needs_unlock_then_play(make_driver):
    d, rec = make_driver(unlock_delay=5.0)
    goal, _ = pan_goal(d, 0.8, 4.0)
    d.submit_goal("g", goal)
    d.run_for(1.0)
    d.trigger_protective_stop()
    assert run_until(d, lambda: rec.outcome("g") is not None, 3.0)
    outcome = rec.outcome("g")
    assert outcome.controller_stopped and "PROTECTIVE_STOP" in outcome.message
    assert rec.states[-1].modes.safety_mode is URSafetyMode.PROTECTIVE_STOP and rec.speed[-1] == 0.0
    ok, answer = d.dashboard("unlock_protective_stop")
    assert not ok and "5s" in answer
    d.run_for(5.0)
    assert d.dashboard("unlock_protective_stop")[0]
    d.submit_goal("refused", pan_goal(d, -0.2, 1.0)[0])
    d.step()
    assert rec.rejected[-1][0] == "refused"  # the program is not running yet
    assert d.dashboard("play")[0]
    d.submit_goal("ok", pan_goal(d, -0.2, 1.0)[0])
    assert run_until(d, lambda: rec.outcome("ok") is not None, 5.0)
    assert rec.outcome("ok").status is GoalStatus.SUCCEEDED


def test_velocity_controller_moves_and_a_stale_command_brakes(make_driver):
    d, rec = make_driver()
    goal, _ = pan_goal(d, 0.5, 3.0)
    d.submit_goal("g", goal)
    d.run_for(0.5)
    assert d.velocity_command([0.0] * 6)[0] is False  # velocity controller not running
    assert d.switch_controllers([VEL], [TRAJ], STRICT)[0]
    d.step()
    assert run_until(d, lambda: rec.outcome("g") is not None, 3.0)
    assert rec.outcome("g").status is GoalStatus.PREEMPTED and rec.outcome("g").controller_stopped
    assert not d.velocity_command([0.1] * 5)[0]
    start = d.measurement.position[5]
    for _ in range(50):  # 1 s of commands, each 0.02 s apart (fresher than the 0.1 s timeout)
        d.velocity_command([0, 0, 0, 0, 0, 0.3])
        d.run_for(0.02)
    assert d.measurement.position[5] - start > 0.2
    assert abs(d.measurement.velocity[5] - 0.3) < 0.05
    d.run_for(0.6)  # no more commands: stale after 0.1 s, then braked
    assert np.all(np.abs(d.measurement.velocity) < 1e-2)
    d.submit_goal("refused", pan_goal(d, 0.1, 1.0)[0])
    d.step()
    assert rec.rejected[-1][1] is ErrorCode.INVALID_GOAL
    assert d.switch_controllers([TRAJ], [VEL], STRICT)[0]
    d.submit_goal("back", pan_goal(d, 0.1, 1.0)[0])
    assert run_until(d, lambda: rec.outcome("back") is not None, 5.0)
    assert rec.outcome("back").status is GoalStatus.SUCCEEDED


def test_io_through_the_driver_is_published(make_driver):
    d, rec = make_driver()
    assert d.set_io(FUN_SET_DIGITAL_OUT, 16, 1.0)[0]
    d.step()
    assert rec.io[-1].digital_out[16]


@pytest.mark.parametrize("at", [0.02, 0.5, 1.0, 1.9])
def test_stop_service_aborts_the_goal_wherever_it_is_despite_the_program_stop_hand_off(make_driver, at):
    # The deprecated stop service latches a protective stop, which stops the program and so the
    # trajectory controller (queued hand-off, PREEMPTED): the goal must still end once, ABORTED
    # with the stop service's reason (controller_stopped, so a control_msgs client hears PREEMPTED).
    d, rec = make_driver()
    goal, _ = pan_goal(d, 0.6, 2.0)
    d.submit_goal("g", goal)
    d.run_for(at)
    d.request_stop("stopped by the stop service")
    assert run_until(d, lambda: rec.outcome("g") is not None, 3.0)
    d.run_for(0.5)
    (outcome,) = [o for o in rec.finished if o.goal_id == "g"]
    assert outcome.status is GoalStatus.ABORTED and outcome.error_code is ErrorCode.PATH_TOLERANCE_VIOLATED
    assert "stop service" in outcome.message and outcome.controller_stopped
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)
    d.submit_goal("refused", pan_goal(d, -0.1, 1.0)[0])
    d.step()
    assert rec.rejected[-1][0] == "refused" and "reset" in rec.rejected[-1][2]
    assert d.reset() is not None
    d.step()
    d.submit_goal("after", pan_goal(d, -0.1, 1.0)[0])
    assert run_until(d, lambda: rec.outcome("after") is not None, 4.0)
    assert rec.outcome("after").status is GoalStatus.SUCCEEDED


def test_dashboard_stop_mid_goal_preempts_it(make_driver):
    d, rec = make_driver()
    d.submit_goal("g", pan_goal(d, 0.6, 2.0)[0])
    d.run_for(1.0)
    assert d.dashboard("stop")[0]
    assert run_until(d, lambda: rec.outcome("g") is not None, 3.0)
    outcome = rec.outcome("g")
    assert outcome.status is GoalStatus.PREEMPTED and outcome.controller_stopped
    assert np.all(np.abs(d.measurement.velocity) < 1e-3)


def test_a_switch_landing_between_the_requests_and_the_step_never_makes_the_arm_jump(make_driver):
    # A switch (or the controller stopper's dashboard stop/play) from another thread that lands
    # after step() ran the queued requests and before it stepped the physics: the sim must keep
    # stepping in the mode of the last hand-over it ran (not the service's new state on stale
    # references: a velocity reference still at zeros, or the Hold from before the velocity
    # controller ran). Deterministic: the wrapper below opens that window on every few steps.
    d, rec = make_driver()
    actions = [lambda: d.switch_controllers([VEL], [TRAJ], STRICT),
               lambda: d.velocity_command([0.2, -0.2, 0.2, 0.3, -0.3, 0.3]),
               lambda: d.switch_controllers([TRAJ], [VEL], STRICT),
               lambda: d.switch_controllers([VEL], [TRAJ], STRICT),
               lambda: d.velocity_command([-0.2, 0.2, -0.2, -0.3, 0.3, -0.3]),
               lambda: d.dashboard("stop"),
               lambda: d.dashboard("play"),
               lambda: d.switch_controllers([TRAJ], [VEL], STRICT),
               lambda: d.dashboard("stop"),
               lambda: d.dashboard("play")]
    rounds = 20 * len(actions)
    window, switched = threading.Event(), threading.Event()
    errors = []

    def switcher():
        try:
            for i in range(rounds):
                if not window.wait(10.0):
                    errors.append("the sim thread never opened the window")
                    return
                window.clear()
                actions[i % len(actions)]()
                switched.set()
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(repr(exc))
            switched.set()

    run_requests = d._run_requests
    done = [0]

    def run_requests_then_switch():
        run_requests()
        if done[0] < rounds and d.steps % 3 == 0:
            done[0] += 1
            window.set()
            assert switched.wait(10.0), "the switching thread did not answer"
            switched.clear()
    d._run_requests = run_requests_then_switch
    thread = threading.Thread(target=switcher, daemon=True)
    thread.start()
    max_step = d.limits.velocity * d.config.physics_dt * 1.5 + 1e-6
    previous = d.measurement.position.copy()
    for _ in range(3 * rounds + 3):
        d.step()
        q = d.measurement.position.copy()
        jump = np.abs(q - previous)
        assert np.all(jump <= max_step), f"step {d.steps}: the arm jumped by {jump} rad (limit {max_step})"
        previous = q
    thread.join(10.0)
    assert not errors and done[0] == rounds
    d._run_requests = run_requests
    d.run_for(0.5)
    assert d.list_controllers()  # still answering; the arm settles where it is
    assert np.all(np.abs(d.measurement.velocity) < 1e-2)


def test_a_goal_ended_by_the_velocity_controllers_hand_back_gets_its_result(make_driver):
    # Reachable through the public calls: a goal submitted while the velocity controller runs,
    # then a switch back before the sim thread ran it. The goal is judged on the sim thread, when
    # the service state already says the trajectory controller runs, so it is accepted; the
    # queued hand-back (velocity stopped: hold, brake) then ends it, and must report that.
    d, rec = make_driver()
    assert d.switch_controllers([VEL], [TRAJ], STRICT)[0]
    d.run_for(0.1)
    d.submit_goal("g", pan_goal(d, 0.3, 1.0)[0])
    assert d.switch_controllers([TRAJ], [VEL], STRICT)[0]
    d.step()
    assert "g" in rec.accepted
    outcome = rec.outcome("g")
    assert outcome is not None and outcome.status is GoalStatus.PREEMPTED and outcome.controller_stopped
    assert VEL in outcome.message
    d.run_for(0.5)
    assert [o.goal_id for o in rec.finished].count("g") == 1
    d.submit_goal("after", pan_goal(d, 0.1, 1.0)[0])
    assert run_until(d, lambda: rec.outcome("after") is not None, 4.0)
    assert rec.outcome("after").status is GoalStatus.SUCCEEDED
