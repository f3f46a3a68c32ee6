"""The GeneralCommander contract suite (commander_contract.py) against the in-process core:
planning library + planning worker process + PyBullet SimDriver in a thread, no ROS master.

The simulation runs paced at 5x real time (the contract needs PyBullet stepping faster than
real time; pacing rather than "as fast as possible" leaves CPU to the planner and to others)."""
import pytest

from arm_commander.inprocess.core import InProcessCore
from arm_commander.planning.robot_config import RobotConfig
from cgras.cell import cell_description
from commander_contract import *  # noqa: F401,F403 - the contract tests and the `commander` fixture
from commander_contract_eef import *  # noqa: F401,F403 - named end-effector commands
from commander_contract_eef import ROBOT_CONFIG, robot_config_data
from commander_contract_robot import *  # noqa: F401,F403 - speed slider, protective stop, servo controllers
from commander_contract_track import *  # noqa: F401,F403 - moving frames, tracking moves


@pytest.fixture(scope="module")
def commander_core():
    robot_config = RobotConfig.from_dict(robot_config_data(), ROBOT_CONFIG)   # + end_effector_commands
    core = InProcessCore(robot_config, cell=cell_description(), real_time_factor=5.0)
    yield core
    core.shutdown()


class _SimControls:
    """The operator's and the sim-only trigger's side, on the in-process SimDriver."""

    def __init__(self, driver):
        self.driver = driver

    def set_speed_slider(self, fraction):
        ok, message = self.driver.set_speed_slider(fraction)
        assert ok, message

    def trigger_protective_stop(self):
        self.driver.trigger_protective_stop("protective stop triggered by the contract test")

    def running_controllers(self):
        return {c.name for c in self.driver.list_controllers() if c.state == "running"}

    def set_digital_input(self, pin, state):
        ok, message = self.driver.set_digital_input(pin, state)
        assert ok, message


@pytest.fixture
def robot_controls(commander_core):
    return _SimControls(commander_core.sim_driver)
