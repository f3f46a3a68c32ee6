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
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import pytest  # noqa: E402

from commander_contract import *  # noqa: F401,F403,E402 - the contract tests and the `commander` fixture
from commander_contract_eef import *  # noqa: F401,F403,E402 - named end-effector commands
from commander_contract_robot import *  # noqa: F401,F403,E402 - speed slider, protective stop, servo controllers
from commander_contract_track import *  # noqa: F401,F403,E402 - moving frames, tracking moves


@pytest.fixture(scope="module")
def commander_core():
    import rospy

    from arm_commander.ros.client_core import RosCore

    core = RosCore(rospy.get_param("~commander", "commander"),
                   joint_states_topic=rospy.get_param("~joint_states", "joint_states"), connect_timeout=120.0)
    assert core.wait_until_ready(120.0), "the ROS core did not become ready (joint states, frame registry, action)"
    yield core
    core.shutdown()


@pytest.fixture
def named_poses_dir():
    """A fresh directory inside the commander node's first allowed named-pose directory
    (``~named_poses_dirs``: its save/load services refuse every other place)."""
    import pathlib
    import shutil
    import tempfile

    import rospy

    from arm_commander.validation.safe_files import split_dirs

    node = rospy.resolve_name(rospy.get_param("~commander", "commander"))
    first = split_dirs(rospy.get_param(f"{node}/named_poses_dirs"))[0]
    os.makedirs(first, exist_ok=True)
    path = os.path.realpath(tempfile.mkdtemp(prefix="contract_", dir=first))
    yield pathlib.Path(path)
    shutil.rmtree(path, ignore_errors=True)


class _DriverControls:
    """The operator's side over the real driver's interfaces (speed slider, list_controllers)
    and the sim-only protective-stop trigger (sim/trigger_protective_stop)."""

    def __init__(self):
        import rospy

        self.rospy = rospy

    def _call(self, name, srv_type, *args):
        self.rospy.wait_for_service(name, timeout=30.0)
        return self.rospy.ServiceProxy(name, srv_type)(*args)

    def set_speed_slider(self, fraction):
        from ur_msgs.srv import SetSpeedSliderFraction

        assert self._call("ur_hardware_interface/set_speed_slider", SetSpeedSliderFraction, fraction).success
        # The commander scales its budgets by the factor it hears: wait until it is published.
        from std_msgs.msg import Float64

        deadline = time.monotonic() + 30.0
        while abs(self.rospy.wait_for_message("speed_scaling_factor", Float64, timeout=30.0).data - fraction) > 1e-3:
            assert time.monotonic() < deadline, "speed_scaling_factor never reached the slider"

    def trigger_protective_stop(self):
        from std_srvs.srv import Trigger

        assert self._call("sim/trigger_protective_stop", Trigger).success

    def running_controllers(self):
        from controller_manager_msgs.srv import ListControllers

        return {c.name for c in self._call("controller_manager/list_controllers", ListControllers).controller
                if c.state == "running"}

    def set_digital_input(self, pin, state):
        from ur_msgs.srv import SetIO

        answer = self._call("sim/set_digital_input", SetIO, SetIO._request_class.FUN_SET_DIGITAL_OUT, pin, float(state))
        assert answer.success, f"sim/set_digital_input({pin}, {state}) refused"


@pytest.fixture
def robot_controls():
    return _DriverControls()


if __name__ == "__main__":
    from rostest_commander_runner import run_pytest_node

    sys.exit(run_pytest_node(__file__, "rostest_commander_contract", sys.argv[1:]))
