#!/usr/bin/env python3
"""The GeneralCommander contract suite (commander_contract.py) over the ROS core, as a rostest
test node (run by commander_ros_contract.test): the sim driver, robot_state_publisher and the
commander node are launched by the .test file with sim time and real_time_factor > 1; this node
runs the suite with pytest in-process, with a ``commander_core`` fixture that is a RosCore client
of that commander node, and writes pytest's JUnit XML where rostest asks for it
(``--gtest_output=xml:<file>``), so rostest and tests/test_rostest.py see every test case.

Private parameters: ``~commander`` (the commander node's namespace, default ``commander``),
``~joint_states`` (default ``joint_states``), ``~pytest_args`` (extra pytest arguments, e.g.
``-k abort``).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import pytest  # noqa: E402

from commander_contract import *  # noqa: F401,F403,E402 - the contract tests and the `commander` fixture


@pytest.fixture(scope="module")
def commander_core():
    import rospy

    from arm_commander.ros.client_core import RosCore

    core = RosCore(rospy.get_param("~commander", "commander"),
                   joint_states_topic=rospy.get_param("~joint_states", "joint_states"), connect_timeout=120.0)
    assert core.wait_until_ready(120.0), "the ROS core did not become ready (joint states, frame registry, action)"
    yield core
    core.shutdown()


if __name__ == "__main__":
    from rostest_commander_runner import run_pytest_node

    sys.exit(run_pytest_node(__file__, "rostest_commander_contract", sys.argv[1:]))
