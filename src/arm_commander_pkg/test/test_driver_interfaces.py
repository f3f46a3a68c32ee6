"""The robot config's driver section (names of the driver's interfaces), its overrides, the robot
state rules (why a move is held back, the speed scaling) and the launch files' parse-time checks
(robot:=real without ur_robot_driver stops roslaunch with a message naming it)."""
from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import pytest
import yaml

from arm_commander.moves.robot_state import RobotState, RobotStateMonitor, reset_sequence
from arm_commander.planning.driver_interfaces import FRANKA_DRIVER, UR_DRIVER, with_overrides
from arm_commander.planning.robot_config import RobotConfig, RobotConfigError
from arm_commander.ros.launch_check import check_choice, check_package, missing_package_message
from arm_commander.validation.config_loader import ConfigError

REPO = Path(__file__).resolve().parents[3]
UR10 = REPO / "config" / "robots" / "ur10_camera.yaml"


def _config_with(tmp_path, driver):
    doc = yaml.safe_load(UR10.read_text())
    doc["urdf"] = str((UR10.parent / doc["urdf"]).resolve())
    if driver is not None:
        doc["driver"] = driver
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_defaults_are_the_ur_drivers():
    d = RobotConfig.load(str(UR10)).driver
    assert d == UR_DRIVER
    assert d.trajectory_action == "scaled_pos_joint_traj_controller/follow_joint_trajectory"
    assert d.velocity_command == "joint_group_vel_controller/command"
    assert d.switch_controller == "controller_manager/switch_controller"
    assert d.safety_mode == "ur_hardware_interface/safety_mode"
    assert d.speed_scaling == "speed_scaling_factor" and d.can_servo


def test_a_franka_driver_is_a_config_change(tmp_path):
    franka = {k: v for k, v in FRANKA_DRIVER.as_dict().items() if v != UR_DRIVER.as_dict()[k]}
    d = RobotConfig.load(str(_config_with(tmp_path, franka))).driver
    assert d == FRANKA_DRIVER
    assert d.trajectory_action == "position_joint_trajectory_controller/follow_joint_trajectory"
    assert not d.can_servo and d.joint_states == "joint_states"


def test_partial_section_keeps_the_other_defaults(tmp_path):
    d = RobotConfig.load(str(_config_with(tmp_path, {"joint_states": "/arm1/joint_states"}))).driver
    assert d.joint_states == "/arm1/joint_states" and d.trajectory_action == UR_DRIVER.trajectory_action


@pytest.mark.parametrize("driver, needle", [
    ({"trajectory_actoin": "x"}, "driver: unknown key(s) trajectory_actoin"),
    ({"trajectory_action": ""}, "trajectory_action must be given"),
    ({"safety_mode": "has space"}, "safety_mode: a ROS name has no white space"),
    ({"velocity_command": ""}, "velocity_controller 'joint_group_vel_controller' needs velocity_command"),
    ({"speed_scaling": 5}, "driver.speed_scaling: expected a string"),
])
def test_bad_driver_sections_name_file_and_key(tmp_path, driver, needle):
    with pytest.raises(RobotConfigError) as info:
        RobotConfig.load(str(_config_with(tmp_path, driver)))
    assert str(tmp_path / "robot.yaml") in str(info.value) and needle in str(info.value)


def test_node_overrides():
    d = with_overrides(UR_DRIVER, {"trajectory_action": "pos_joint_traj_controller/follow_joint_trajectory"})
    assert d.trajectory_action == "pos_joint_traj_controller/follow_joint_trajectory"
    assert d.safety_mode == UR_DRIVER.safety_mode
    with pytest.raises(ConfigError, match="/commander ~driver: driver: unknown key"):
        with_overrides(UR_DRIVER, {"bogus": "x"}, "/commander ~driver")
    with pytest.raises(ConfigError, match="trajectory_action must be given"):
        with_overrides(UR_DRIVER, {"trajectory_action": ""})


def test_node_params_shorthands_override_the_config():
    from arm_commander.ros.node.commander_node import NodeParams

    p = NodeParams.from_mapping({"robot_config": str(UR10), "trajectory_action": "follow_joint_trajectory",
                                 "driver": {"speed_scaling": ""}}, "test")
    d = p.driver_names(UR_DRIVER, "test")
    assert d.trajectory_action == "follow_joint_trajectory" and d.speed_scaling == ""
    assert d.joint_states == "joint_states"


# ------------------------------------------------------------------ robot state
@pytest.mark.parametrize("state, needle", [
    (RobotState(7, 3, True, 0.0), "protective stop (safety mode PROTECTIVE_STOP)"),
    (RobotState(3, 7, False, 0.0), "emergency stop (safety mode ROBOT_EMERGENCY_STOP)"),
    (RobotState(3, 1, False, 0.0), "the robot is not running (robot mode POWER_OFF)"),
    (RobotState(7, 1, False, 1.0), "the robot program is not running"),
    (RobotState(7, 5, True, 1.0), "safeguard stop (safety mode SAFEGUARD_STOP)"),
])
def test_blocking_reasons_name_the_stop(state, needle):
    assert needle in state.blocking_reason()


def test_normal_reduced_and_unknown_states_do_not_block():
    assert RobotState(7, 1, True, 1.0).blocking_reason() == ""
    assert RobotState(7, 2, True, 0.3).blocking_reason() == ""     # REDUCED: moves, slower
    assert RobotState().blocking_reason() == "" and RobotState().scaling == 1.0   # a driver without them
    assert RobotState(speed_scaling=0.5).scaling == 0.5 and RobotState(speed_scaling=7).scaling == 1.0


def test_monitor_updates_listeners_and_waits():
    m = RobotStateMonitor()
    seen = []
    remove = m.add_listener(seen.append)
    m.update(safety_mode=3)
    assert "protective stop" in m.blocking_reason() and seen[-1].safety_mode == 3
    assert not m.wait_for(lambda s: s.safety_mode == 1, 0.05)
    m.update(safety_mode=1, speed_scaling=0.5)
    assert m.wait_for(lambda s: s.safety_mode == 1, 0.05) and m.scaling() == 0.5
    remove()
    m.update(program_running=False)
    assert len(seen) == 2 and "program is not running" in m.blocking_reason()


def test_moves_outcome_table_names_driver_codes():
    from arm_commander.moves.execution import ExecutionStatus
    from arm_commander.moves.outcomes import EXECUTION_OUTCOMES, driver_error_text

    assert driver_error_text(-4, "joint 3 off") == "PATH_TOLERANCE_VIOLATED (-4): joint 3 off"
    assert driver_error_text(-1, "") == "INVALID_GOAL (-1)" and driver_error_text(0, "ok") == "ok"
    row = EXECUTION_OUTCOMES[ExecutionStatus.ROBOT_STOPPED]
    assert row.state.name == "ABORTED" and not row.moved


# ------------------------------------------------------------------ launch checks
def test_launch_check_functions():
    assert check_package("surely_not_a_package_xyz") is None
    assert check_package("arm_commander_pkg")
    assert check_choice("robot", "sim", ["sim", "real"]) == ""
    assert "robot:='foo' is not one of sim, real" in check_choice("robot", "foo", ["sim", "real"])
    msg = missing_package_message("ur_robot_driver", "robot:=real")
    assert "robot:=real needs the ROS package 'ur_robot_driver'" in msg and "robot:=sim" in msg


def _roslaunch(*args):
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:1")   # parse-time checks need no master
    return subprocess.run(["roslaunch", *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(check_package("ur_robot_driver") is not None, reason="ur_robot_driver is installed here")
@pytest.mark.parametrize("launch_file", ["launch/arm.launch", "launch/cgras.launch"])
def test_robot_real_without_the_ur_driver_stops_with_a_clear_message(launch_file):
    run = _roslaunch(launch_file, "robot:=real", "robot_ip:=1.2.3.4")
    out = run.stdout + run.stderr
    assert run.returncode != 0, out[-2000:]
    assert "robot:=real needs the ROS package 'ur_robot_driver', which is not installed" in out, out[-2000:]


def test_robot_arg_must_be_sim_or_real():
    run = _roslaunch("launch/arm.launch", "robot:=simulated")
    assert run.returncode != 0 and "robot:='simulated' is not one of sim, real" in run.stdout + run.stderr


def test_robot_sim_launches_the_sim_and_no_ur_driver():
    run = _roslaunch("--nodes", "launch/cgras.launch")
    assert run.returncode == 0, run.stderr[-2000:]
    assert set(run.stdout.split()) >= {"/sim_driver", "/robot_state_publisher", "/commander", "/task_server"}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__]))


# ------------------------------------------------------------------ review fixes: robot state and reset
def test_a_non_finite_speed_scaling_is_refused_naming_the_topic():
    m = RobotStateMonitor()
    m.expect(speed_scaling="/arm/speed_scaling_factor")
    m.update(speed_scaling=0.4)
    for bad in (float("nan"), float("inf")):
        refused = m.update(speed_scaling=bad)
        assert "/arm/speed_scaling_factor" in refused and "kept 0.4" in refused, refused
        assert m.scaling() == 0.4
    assert m.update(speed_scaling=float("nan"), safety_mode=1) and m.state.safety_mode == 1


def test_an_expected_state_never_reported_blocks_and_fails_the_reset():
    m = RobotStateMonitor()
    m.expect(robot_mode="/hw/robot_mode", safety_mode="/hw/safety_mode", speed_scaling="")
    assert m.blocking_reason() == "no robot state on /hw/robot_mode, /hw/safety_mode"
    calls = []
    t0 = time.monotonic()
    ok, message = reset_sequence(m, lambda c: (calls.append(c), (True, "ok"))[1], 0.2)
    assert not ok and "no robot state on /hw/robot_mode" in message and not calls, message
    assert time.monotonic() - t0 < 1.0
    m.update(robot_mode=7, safety_mode=1)
    assert m.blocking_reason() == "" and m.wait_until_reported(0.0) == ""
    with pytest.raises(ValueError, match="unknown robot state"):
        m.expect(nonsense="/x")


@pytest.mark.parametrize("state, needle", [
    (dict(robot_mode=7, safety_mode=7, program_running=False), "emergency stop"),
    (dict(robot_mode=7, safety_mode=5, program_running=False), "safeguard stop"),
    (dict(robot_mode=3, safety_mode=1, program_running=False), "POWER_OFF"),
])
def test_reset_fails_at_once_on_a_stop_the_dashboard_cannot_clear(state, needle):
    m = RobotStateMonitor()
    m.update(**state)
    calls = []
    t0 = time.monotonic()
    ok, message = reset_sequence(m, lambda c: (calls.append(c), (True, "ok"))[1], 10.0)
    assert not ok and needle in message and "nothing sent" in message and not calls, message
    assert time.monotonic() - t0 < 1.0


def _stopped_then_played(restore):
    m = RobotStateMonitor()
    m.update(robot_mode=7, safety_mode=3, program_running=False)

    def call(command):
        if command == "unlock_protective_stop":
            m.update(safety_mode=1)
        else:
            m.update(program_running=True)
        return True, f"{command} done"
    return reset_sequence(m, call, 5.0, restore_controllers=restore)


def test_reset_restores_the_trajectory_controller_after_play():
    budgets = []
    ok, message = _stopped_then_played(lambda t: (budgets.append(t), (True, "controllers: switched back"))[1])
    assert ok and "unlock_protective_stop" in message and "play" in message and "switched back" in message
    assert budgets and 0 < budgets[0] <= 5.0
    ok, message = _stopped_then_played(lambda t: (False, "switch refused"))
    assert not ok and "switch refused" in message


# ------------------------------------------------------------------ review fixes: bounded service calls
def test_bounded_returns_reraises_and_times_out():
    from arm_commander.ros.service_call import CallTimeout, bounded
    assert bounded(lambda: 3, 1.0) == 3
    with pytest.raises(KeyError):
        bounded(lambda: {}["x"], 1.0)
    release = threading.Event()
    t0 = time.monotonic()
    with pytest.raises(CallTimeout, match="the hung service did not answer within 0.1 s"):
        bounded(release.wait, 0.1, "the hung service")
    assert time.monotonic() - t0 < 1.0
    release.set()


class _FakeProxy:
    def __init__(self, answer=None, hang=None):
        self.answer, self.hang, self.requests, self.closed = answer, hang, [], False

    def __call__(self, *request):
        self.requests.append(request)
        if self.hang is not None:
            self.hang.wait(5.0)
        return self.answer

    def close(self):
        self.closed = True


def _fake_ros(monkeypatch, proxy):
    import rospy
    monkeypatch.setattr(rospy, "resolve_name", lambda name: "/" + name.lstrip("/"))
    monkeypatch.setattr(rospy, "wait_for_service", lambda name, timeout=None: None)
    monkeypatch.setattr(rospy, "ServiceProxy", lambda name, cls: proxy)


def test_a_hung_dashboard_call_fails_naming_the_service(monkeypatch):
    from arm_commander.ros import robot_state as ros_robot_state
    hang = threading.Event()
    _fake_ros(monkeypatch, _FakeProxy(hang=hang))
    t0 = time.monotonic()
    ok, message = ros_robot_state._trigger("hw/dashboard/play", 0.2)
    hang.set()
    assert not ok and "/hw/dashboard/play" in message and "did not answer" in message, message
    assert time.monotonic() - t0 < 1.5


class _Controllers:
    """A fake controller manager: list_controllers and switch_controller proxies."""

    def __init__(self, running):
        self.running, self.switches = set(running), []

    def proxy(self, name, cls):
        def call(*request):
            if name.endswith("list_controllers"):
                return types.SimpleNamespace(controller=[types.SimpleNamespace(name=n, state="running")
                                                         for n in sorted(self.running)])
            r = request[0]
            self.switches.append((list(r.start_controllers), list(r.stop_controllers), r.strictness))
            self.running = (self.running - set(r.stop_controllers)) | set(r.start_controllers)
            return types.SimpleNamespace(ok=True)
        call.close = lambda: None  # type: ignore[attr-defined]
        return call


@pytest.mark.parametrize("running, switched", [
    ({"scaled_pos_joint_traj_controller"}, []),
    ({"joint_group_vel_controller"}, [(["scaled_pos_joint_traj_controller"], ["joint_group_vel_controller"], 1)]),
    (set(), [(["scaled_pos_joint_traj_controller"], [], 1)]),
])
def test_restore_trajectory_controller_switches_back_best_effort(monkeypatch, running, switched):
    import rospy

    from arm_commander.ros.controller_switch import list_controllers_name, restore_trajectory_controller
    fake = _Controllers(running)
    _fake_ros(monkeypatch, None)
    monkeypatch.setattr(rospy, "ServiceProxy", fake.proxy)
    assert list_controllers_name(UR_DRIVER) == "controller_manager/list_controllers"
    ok, message = restore_trajectory_controller(UR_DRIVER, 1.0)
    assert ok, message
    assert fake.switches == switched
    assert fake.running == {"scaled_pos_joint_traj_controller"}


def _servo_server(monkeypatch, switch):
    from arm_commander.ros.node import servo_action
    server = servo_action.ServoActionServer.__new__(servo_action.ServoActionServer)
    server.driver, server.switch_timeout, server._order = UR_DRIVER, 0.5, None
    server.refusal = lambda: ""   # no shared workspace
    server.group = types.SimpleNamespace(robot=types.SimpleNamespace(joint_names=["a", "b", "c"]))
    monkeypatch.setattr(server, "_joint_order", lambda: "")
    monkeypatch.setattr(servo_action, "switch_controllers", switch)
    return server


def test_servo_releases_best_effort_and_after_a_failed_start_switch(monkeypatch):
    from arm_commander.ros.controller_switch import BEST_EFFORT, STRICT
    calls = []

    def switch(driver, start, stop, strictness, timeout):
        calls.append((start, stop, strictness))
        return "timed out" if strictness == STRICT else ""
    server = _servo_server(monkeypatch, switch)
    assert "timed out" in server._prepare()
    assert calls == [("joint_group_vel_controller", "scaled_pos_joint_traj_controller", STRICT),
                     ("scaled_pos_joint_traj_controller", "joint_group_vel_controller", BEST_EFFORT)]


def test_servo_streams_in_the_velocity_controllers_joint_order(monkeypatch):
    from arm_commander.ros.node.servo_action import velocity_order
    assert velocity_order(["a", "b", "c"], None) == (None, "")
    assert velocity_order(["a", "b", "c"], ["a", "b", "c"]) == (None, "")
    assert velocity_order(["a", "b", "c"], ["c", "a", "b"]) == ([2, 0, 1], "")
    order, why = velocity_order(["a", "b", "c"], ["a", "b", "x"])
    assert order is None and "['a', 'b', 'x']" in why and "['a', 'b', 'c']" in why
    server = _servo_server(monkeypatch, lambda *a: "")
    published = []
    server._command_pub = types.SimpleNamespace(publish=lambda msg: published.append(list(msg.data)))
    server._order = [2, 0, 1]
    server._stream(["a", "b", "c"], [0.0] * 3, [1.0, 2.0, 3.0], 0.1)
    assert published == [[3.0, 1.0, 2.0]]


def test_trajectory_client_holds_a_move_back_without_robot_state():
    from arm_commander.moves.execution import ExecutionStatus
    from arm_commander.ros.trajectory_client import FollowJointTrajectoryExecutor
    ex = FollowJointTrajectoryExecutor.__new__(FollowJointTrajectoryExecutor)
    ex.robot_state, ex.state_timeout, ex.action_name = RobotStateMonitor(), 0.05, "/traj"
    ex.robot_state.expect(safety_mode="/hw/safety_mode")
    ex.server_connected = lambda: True  # type: ignore[method-assign]
    result = ex.execute(None, None)  # type: ignore[arg-type]
    assert result.status is ExecutionStatus.ROBOT_STOPPED and "no robot state on /hw/safety_mode" in result.message
