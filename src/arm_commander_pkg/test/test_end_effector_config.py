"""The robot config's ``end_effector_commands`` (arm_commander.planning.end_effector_config): the
format, its errors naming file, key path and value, the driver's I/O names, and the setup
assistant keeping the key when it regenerates a config. (Switching them: the contract suite,
commander_contract_eef.py, on both cores.)"""
from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from arm_commander.planning.driver_interfaces import FRANKA_DRIVER, UR_DRIVER, DriverInterfaces
from arm_commander.planning.end_effector_config import commands_as_dict, parse_end_effector_commands
from arm_commander.planning.robot_config import RobotConfig, RobotConfigError
from arm_commander.planning.setup_assistant import main as setup_assistant
from arm_commander.validation.config_loader import ConfigError

REPO = Path(__file__).resolve().parents[3]
UR10_CONFIG = REPO / "config" / "robots" / "ur10_camera.yaml"
COMMANDS_YAML = """
suction:
  states:
    "on": [{fun: 1, pin: 0, state: 1.0}]
    "off": [{fun: 1, pin: 0, state: 0.0}]
    blow: {io: [{fun: 1, pin: 1, state: 1}, {fun: 3, pin: 0, state: 0.25}], detach: true}
  sensors:
    held: {digital_in: 0}
gripper:
  states:
    close: [{fun: 1, pin: 16, state: 1}]
    open: {io: [{fun: 1, pin: 16, state: 0}], detach: false}
"""


def _commands():
    return yaml.safe_load(COMMANDS_YAML)


def test_short_and_long_forms_and_which_states_detach():
    commands = parse_end_effector_commands(_commands(), "robot.yaml")
    suction, gripper = commands["suction"], commands["gripper"]
    assert list(suction.states) == ["on", "off", "blow"]
    assert [(c.fun, c.pin, c.state) for c in suction.states["blow"]] == [(1, 1, 1.0), (3, 0, 0.25)]
    assert suction.detach == ("off", "blow")          # "off" by its name, "blow" by detach: true
    assert gripper.detach == ()                       # "open" says detach: false
    assert suction.sensors == {"held": 0} and gripper.sensors == {}
    # The long form written back reads back the same.
    assert parse_end_effector_commands(commands_as_dict(commands), "again") == commands


def test_the_robot_config_carries_them_and_none_by_default():
    data = yaml.safe_load(UR10_CONFIG.read_text())
    assert RobotConfig.from_dict(copy.deepcopy(data), str(UR10_CONFIG)).end_effector_commands == {}
    data["end_effector_commands"] = _commands()
    config = RobotConfig.from_dict(data, str(UR10_CONFIG))
    assert sorted(config.end_effector_commands) == ["gripper", "suction"]


def _set(doc, path, value):
    *parents, last = path
    for key in parents:
        doc = doc[key]
    doc[last] = value


@pytest.mark.parametrize("path, value, needles", [
    (("suction", "states", "on", 0, "pin"), 18, ["suction.states.on[0]", "digital output pin 18", "16-17 tool"]),
    (("suction", "states", "on", 0, "pin"), -1, ["digital output pin -1"]),
    (("suction", "states", "on", 0, "fun"), 4, ["fun 4", "1 (digital output)"]),
    (("suction", "states", "on", 0, "state"), 0.5, ["digital output state 0.5", "expected 0 (off) or 1 (on)"]),
    (("suction", "states", "blow", "io", 1, "state"), 1.5, ["suction.states.blow.io[1]", "analog output state 1.5"]),
    (("suction", "states", "blow", "io", 1, "pin"), 2, ["analog output pin 2", "0-1"]),
    (("suction", "states", "on"), [], ["suction.states.on", "must not be empty"]),
    (("suction", "states", "on", 0, "port"), 3, ["suction.states.on[0]", "unknown key(s) port"]),
    (("suction", "sensors", "held", "digital_in"), 18, ["suction.sensors.held.digital_in", "must be <= 17"]),
    (("suction", "states", "on"), [{"fun": 1, "pin": 0, "state": 1}, {"fun": 1, "pin": 0, "state": 0}],
     ["suction.states.on", "contradicts digital output 0 = 1"]),
    (("suction", "states"), {}, ["suction.states", "must not be empty"]),
    (("suction", "colour"), "red", ["suction", "unknown key(s) colour"]),
    (("vacuum pump",), {"states": {"on": [{"fun": 1, "pin": 0, "state": 1}]}}, ["vacuum pump", "without spaces"]),
])
def test_bad_commands_name_the_file_key_and_value(path, value, needles):
    doc = _commands()
    _set(doc, path, value)
    data = yaml.safe_load(UR10_CONFIG.read_text())
    data["end_effector_commands"] = doc
    with pytest.raises(RobotConfigError) as err:
        RobotConfig.from_dict(data, str(UR10_CONFIG))
    for needle in [str(UR10_CONFIG), "end_effector_commands", *needles]:
        assert needle in str(err.value), f"{needle!r} not in {err.value}"


def test_unquoted_on_off_says_to_quote_them():
    doc = yaml.safe_load("suction: {states: {on: [{fun: 1, pin: 0, state: 1}], off: [{fun: 1, pin: 0, state: 0}]}}")
    with pytest.raises(ConfigError, match=r'YAML boolean .* quote the state name, e.g. "on"'):
        parse_end_effector_commands(doc, "robot.yaml")


def test_the_drivers_io_names():
    assert UR_DRIVER.set_io == "ur_hardware_interface/set_io"
    assert UR_DRIVER.io_states == "ur_hardware_interface/io_states"
    assert (FRANKA_DRIVER.set_io, FRANKA_DRIVER.io_states) == ("", "")
    with pytest.raises(ConfigError, match="set_io .* and io_states '' go together"):
        DriverInterfaces.from_mapping({"io_states": ""}, "robot.yaml")


def test_regenerating_a_config_keeps_its_end_effector_commands(tmp_path):
    out = tmp_path / "ur10_suction.yaml"
    args = ["--urdf", str(REPO / "urdf" / "ur10_camera.urdf"), "--end-effector-link", "ee_tip",
            "--samples", "200", "--output", str(out)]
    assert setup_assistant(args) == 0
    doc = yaml.safe_load(out.read_text())
    assert "end_effector_commands" not in doc
    doc["end_effector_commands"] = _commands()       # wired by hand
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    assert setup_assistant(args) == 0
    regenerated = yaml.safe_load(out.read_text())
    assert regenerated["end_effector_commands"] == _commands()
    assert sorted(RobotConfig.load(str(out)).end_effector_commands) == ["gripper", "suction"]
