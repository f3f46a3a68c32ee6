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
import shlex
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import pytest  # noqa: E402

from commander_contract import *  # noqa: F401,F403,E402 - the contract tests and the `commander` fixture


@pytest.fixture(scope="module")
def commander_core():
    import rospy

    from arm_commander.commander.ros_core import RosCore

    core = RosCore(rospy.get_param("~commander", "commander"),
                   joint_states_topic=rospy.get_param("~joint_states", "joint_states"), connect_timeout=120.0)
    assert core.wait_until_ready(120.0), "the ROS core did not become ready (joint states, frame registry, action)"
    yield core
    core.shutdown()


def junit_path(argv):
    """The result file rostest passes as --gtest_output=xml:<path> (None when run by hand)."""
    for arg in argv:
        if arg.startswith("--gtest_output=xml:"):
            return arg[len("--gtest_output=xml:"):]
    return None


def main(argv) -> int:
    import rospy

    rospy.init_node("rostest_commander_contract", anonymous=True)
    args = [os.path.abspath(__file__), "-p", "no:cacheprovider", "-o", "junit_family=xunit1",
            "-W", "ignore::DeprecationWarning"]
    args += shlex.split(rospy.get_param("~pytest_args", "") or "")
    xml = junit_path(argv)
    if xml is None:
        # Run by hand: extra pytest arguments on the command line (not ROS remappings).
        args += [a for a in argv if ":=" not in a]
    if xml:
        os.makedirs(os.path.dirname(xml) or ".", exist_ok=True)
        args.append(f"--junitxml={xml}")
    code = pytest.main(args)
    rospy.signal_shutdown("contract suite done")
    return int(code)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
