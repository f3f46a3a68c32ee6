"""The GeneralCommander contract suite (commander_contract.py) against the in-process core:
planning library + planning worker process + PyBullet SimDriver in a thread, no ROS master.

The simulation runs paced at 5x real time (the contract needs PyBullet stepping faster than
real time; pacing rather than "as fast as possible" leaves CPU to the planner and to others)."""
import pytest

from arm_commander.inprocess.core import InProcessCore
from cgras.cell import cell_description
from commander_contract import *  # noqa: F401,F403 - the contract tests and the `commander` fixture


@pytest.fixture(scope="module")
def commander_core():
    core = InProcessCore(cell=cell_description(), real_time_factor=5.0)
    yield core
    core.shutdown()
