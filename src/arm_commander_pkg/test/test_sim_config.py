"""SimDriverConfig: the defaults file matches the dataclasses; bad parameters are named."""
import copy

import pytest
import yaml

from arm_commander.sim.config import ConfigError, SimDriverConfig
from sim_test_helpers import DRIVER_CONFIG


@pytest.fixture(scope="module")
def defaults_file():
    return yaml.safe_load(DRIVER_CONFIG.read_text())


def test_config_file_lists_exactly_the_defaults(defaults_file):
    assert SimDriverConfig.from_mapping(defaults_file, str(DRIVER_CONFIG)) == SimDriverConfig()
    # Every parameter is in the file (so the file documents them all).
    assert set(defaults_file) == {f for f in SimDriverConfig.__dataclass_fields__}


def test_fixed_rates_fit_the_physics_step():
    c = SimDriverConfig()
    assert c.steps_per(c.joint_state_rate) * c.physics_dt == pytest.approx(0.008)
    assert c.steps_per(c.clock_rate) == 1


@pytest.mark.parametrize("change, fragment", [
    ({"no_such_key": 1}, "no_such_key"),
    ({"tolerances": {"goal_postion": 0.1}}, "tolerances: unknown key(s) goal_postion"),
    ({"tolerances": {"goal_position": "abc"}}, "tolerances.goal_position: expected a number, got 'abc'"),
    ({"gui": "yes"}, "gui: expected true or false"),
    ({"camera": {"width": 640.5}}, "camera.width: expected an integer"),
    ({"joint_state_rate": 130.0}, "joint_state_rate: 130.0 Hz must divide physics_rate"),
    ({"physics_rate": -5.0}, "physics_rate: must be > 0"),
    ({"range_finder": {"max_range": 0.01}}, "range_finder.max_range: must exceed min_range"),
    ({"stop": {"hard_deceleration_scale": 1.5}}, "stop.hard_deceleration_scale: must be <= 1"),
    ({"gravity": [0.0, -9.81]}, "gravity: expected 3 values"),
    ({"safety": {"allowed_contacts": [["forearm_link"]]}}, "safety.allowed_contacts[0]: expected 2 values"),
    ({"joints": {"names": []}}, "joints.names: must not be empty"),
    ({"joints": {"names": ["elbow_joint", "elbow_joint"]}}, "joints.names: duplicate joint names"),
    ({"joints": {"acceleration_limits": {"elbow_joint": 0.0}}}, "joints.acceleration_limits.elbow_joint: must be > 0"),
    ({"tolerances": {"goal_time": -1.0}}, "tolerances.goal_time: must be >= 0"),
    ({"camera": {"vertical_fov_deg": 180.0}}, "camera.vertical_fov_deg: must be in (0, 180)"),
    ({"camera": {"far": 0.005}}, "camera.far: must exceed camera.near"),
    ({"sim_plugins": ["no_colon"]}, "sim_plugins[0]: expected a 'module:attr' plug-in spec"),
    ({"sim_plugins": [3]}, "sim_plugins[0]: expected a string"),
    ({"range_finder": {"rate": 0}}, "range_finder.rate: must be > 0"),
])
def test_bad_parameter_is_named(defaults_file, change, fragment):
    params = copy.deepcopy(defaults_file)
    for key, value in change.items():
        if isinstance(value, dict) and isinstance(params.get(key), dict):
            for sub, v in value.items():
                if isinstance(v, dict) and isinstance(params[key].get(sub), dict):
                    params[key][sub].update(v)
                else:
                    params[key][sub] = v
        else:
            params[key] = value
    with pytest.raises(ConfigError) as err:
        SimDriverConfig.from_mapping(params, "test.yaml")
    assert fragment in str(err.value)
    assert str(err.value).startswith("test.yaml: ")


def test_joint_tables_must_cover_the_joints(defaults_file):
    params = copy.deepcopy(defaults_file)
    del params["joints"]["initial_positions"]["elbow_joint"]
    with pytest.raises(ConfigError, match=r"joints.initial_positions: .*missing \['elbow_joint'\]"):
        SimDriverConfig.from_mapping(params, "test.yaml")
    params = copy.deepcopy(defaults_file)
    params["joints"]["acceleration_limits"]["wrist_4_joint"] = 1.0
    with pytest.raises(ConfigError, match=r"unknown \['wrist_4_joint'\]"):
        SimDriverConfig.from_mapping(params, "test.yaml")


def test_integer_values_are_accepted_for_floats():
    # roslaunch passes real_time_factor:=4 as an int.
    assert SimDriverConfig.from_mapping({"real_time_factor": 4}).real_time_factor == 4.0


def test_replace_checks_the_rules_across_fields():
    c = SimDriverConfig()
    assert c.replace(real_time_factor=0.0).real_time_factor == 0.0
    with pytest.raises(ConfigError, match=r"^replace\(\): clock_rate: 300.0 Hz must divide physics_rate"):
        c.replace(clock_rate=300.0)


def test_config_error_is_the_kernel_one():
    from arm_commander.validation import config_loader
    assert ConfigError is config_loader.ConfigError
