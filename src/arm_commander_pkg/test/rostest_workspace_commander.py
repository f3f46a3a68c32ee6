#!/usr/bin/env python3
"""Tests of the workspace_arbiter node and of the commander node in a shared workspace (run by
workspace_commander.test). arm1 is the simulated UR10 (its commander's GeneralCommander over the
ROS core); arm2's joint states come from this node (as its driver would publish them).

The arbiter through the commander's client (WorkspaceClient): obstacles named after the other
arm; a reservation granted, the other arm's refused naming it and the distance, granted after the
release; ~changes counts; bad requests answered; a reservation held by a node that is then killed
(SIGKILL) is released. The move pipeline: a blocked move fails naming arm2 (after the node's
workspace_wait), a waiting move goes once arm2 has left, a servo session reserves a zone (refused
next to arm2). Every wait is bounded in wall time; no assertion is about how long something took.
"""
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import rospy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from arm_commander.api.general_commander import GeneralCommander  # noqa: E402
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates  # noqa: E402
from arm_commander.planning.shared_workspace import WorkspaceConflict  # noqa: E402
from arm_commander.ros.client_core import RosCore  # noqa: E402
from arm_commander.ros.workspace_client import WorkspaceClient  # noqa: E402

S, C = GeneralCommanderStates, CommanderErrorCode
WALL = 120.0
ARBITER = "/workspace_arbiter"
ARM1 = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
ARM2 = [f"arm2_{j}" for j in ARM1]
UPRIGHT = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]       # arm1's start (config/sim_driver.yaml)
REACH = [0.0, -1.0, 1.0, -1.57, -1.57, 0.0]                   # arm1 reaching towards arm2
PARK = [0.0, -1.6, 1.8, -1.57, -1.57, 0.0]                    # arm2 clear of arm1 upright, not of arm1 at REACH
TUCKED = [0.0, -2.4, 1.57, -1.57, -1.57, 0.0]                 # arm2 out of the way


#: a separate node that reserves arm1's reaching motion and then hangs (killed by the test).
OWNER = f"""
import time, numpy as np, rospy
from arm_commander.ros.workspace_client import WorkspaceClient
rospy.init_node("doomed_owner")
c = WorkspaceClient("{ARBITER}", {ARM1!r}, timeout=30.0)
r = c.reserve("arm1", np.linspace({UPRIGHT!r}, {REACH!r}, 12))
print("RESERVED", r.id, flush=True)
time.sleep(600)
"""


class Arm2:
    """arm2's joint states, as its driver would publish them."""

    def __init__(self):
        self.q = list(PARK)
        self.pub = rospy.Publisher("/arm2/joint_states", JointState, queue_size=5)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set() and not rospy.is_shutdown():
            self.pub.publish(JointState(name=ARM2, position=self.q, velocity=[0.0] * 6))
            time.sleep(0.02)


@pytest.fixture(scope="module")
def rig():
    arm2 = Arm2()
    core = RosCore("commander")
    g = GeneralCommander(core, name="arm1")
    assert g.wait_for_ready_to_move(WALL)
    g.set_scaling(1.0, 1.0)
    yield g, arm2, WorkspaceClient(ARBITER, ARM2, timeout=30.0)
    arm2.stop.set()
    core.shutdown()


def test_0_arbiter_reserve_refuse_release(rig):
    g, arm2, two = rig
    arm2.q = list(TUCKED)
    one = WorkspaceClient(ARBITER, ARM1, timeout=30.0)
    deadline = time.monotonic() + WALL
    while not (one.obstacles_for("arm1") and two.obstacles_for("arm2")):
        assert time.monotonic() < deadline, "the arbiter has no joint states of the arms"
        time.sleep(0.1)
    assert all(b.name.startswith("arm2/arm2_") for b in one.obstacles_for("arm1"))
    assert all(b.name.startswith("arm1/") for b in two.obstacles_for("arm2"))
    before = two.version
    granted = one.reserve("arm1", np.linspace(UPRIGHT, REACH, 12))
    assert two.wait_for_change(WALL, before), "no ~changes message after a reservation"
    with pytest.raises(WorkspaceConflict) as refused:
        two.reserve("arm2", np.linspace(TUCKED, PARK, 10))
    assert refused.value.blocking_arm == "arm1" and refused.value.distance < 0.05
    assert "arm 'arm1'" in str(refused.value) and "reserved motion" in str(refused.value)
    names = [b.name for b in two.obstacles_for("arm2")]
    assert names and all(n.startswith("arm1/") for n in names)
    assert two.blocking_arm(f"goal in collision with object {names[0]}", "arm2") == "arm1"
    assert one.release("arm1", granted.id) and not one.release("arm1", granted.id)
    assert two.release("arm2", two.reserve("arm2", np.linspace(TUCKED, PARK, 10)).id)
    with pytest.raises(RuntimeError, match="arm3"):
        one.reserve("arm3", np.linspace(UPRIGHT, REACH, 3))
    with pytest.raises(RuntimeError, match="shoulder_pan_joint"):
        two.reserve("arm1", np.linspace(UPRIGHT, REACH, 3))      # arm2's joint names for arm1
    one.close()


def test_1_a_killed_owner_releases_its_reservation(rig):
    _, arm2, two = rig
    arm2.q = list(TUCKED)
    proc = subprocess.Popen([sys.executable, "-c", OWNER], stdout=subprocess.PIPE, text=True)
    try:
        line, deadline = "", time.monotonic() + WALL
        while time.monotonic() < deadline and not line.startswith("RESERVED"):
            line = proc.stdout.readline()
        assert line.startswith("RESERVED"), f"the owner did not reserve: {line!r}"
        with pytest.raises(WorkspaceConflict):
            two.reserve("arm2", np.linspace(TUCKED, PARK, 10))
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    deadline = time.monotonic() + WALL
    while True:
        try:
            res = two.reserve("arm2", np.linspace(TUCKED, PARK, 10))
            break
        except WorkspaceConflict:
            assert time.monotonic() < deadline, "the killed owner's reservation was never released"
            time.sleep(0.1)
    assert two.release("arm2", res.id)


def test_a_blocked_move_fails_naming_the_other_arm(rig):
    g, arm2, _ = rig
    arm2.q = list(PARK)
    time.sleep(0.5)
    before = np.array(g.current_joint_positions_as_list())
    outcome = g.move_to_joint_pose(REACH)
    g.reset_state()
    assert outcome.state is S.ABORTED and outcome.error_code is C.TIMEOUT, outcome
    assert "arm 'arm2'" in outcome.message and "10 s of robot time" in outcome.message, outcome.message
    assert np.allclose(g.current_joint_positions_as_list(), before, atol=1e-3), "the blocked arm moved"


def test_b_a_waiting_move_goes_once_the_other_arm_left(rig):
    g, arm2, ws2 = rig
    arm2.q = list(PARK)
    g.move_to_joint_pose(REACH, wait=False)
    time.sleep(0.5)          # ~2 s of robot time of the 10 s wait
    assert g.get_commander_state() is S.BUSY
    arm2.q = list(TUCKED)
    assert g.wait_for_busy_end(WALL) is S.SUCCEEDED, g.get_latest_outcome()
    g.reset_state()
    assert np.allclose(g.current_joint_positions_as_list(), REACH, atol=0.01)
    # The arbiter follows arm1's real joint states, and the move's reservation is gone: arm2 going
    # back to PARK now is refused by arm1 where it is (not by a reserved motion).
    deadline = time.monotonic() + WALL
    while True:
        try:
            ws2.release("arm2", ws2.reserve("arm2", np.linspace(TUCKED, PARK, 10)).id)
        except WorkspaceConflict as exc:
            assert exc.blocking_arm == "arm1" and "where it is now" in str(exc), str(exc)
            break
        assert time.monotonic() < deadline, "the arbiter never saw arm1 at REACH"
        time.sleep(0.1)
    assert g.move_to_joint_pose(UPRIGHT).state is S.SUCCEEDED
    g.reset_state()


def test_c_servo_reserves_a_zone_and_is_refused_next_to_the_other_arm(rig):
    g, arm2, two = rig
    arm2.q = list(TUCKED)
    time.sleep(0.5)
    g.servo_robot([0.0, 0.0, 0.03, 0.0, 0.0, 0.0], time=2.0, wait=False)
    zoned = False            # arm2 sees arm1's zone as reserved spheres ("arm1/motion/k") while it servoes
    deadline = time.monotonic() + WALL
    while g.get_commander_state() is S.BUSY and time.monotonic() < deadline:
        zoned = zoned or any(b.name.startswith("arm1/motion/") for b in two.obstacles_for("arm2"))
    outcome = g.get_latest_outcome()
    g.reset_state()
    assert outcome.state is S.SUCCEEDED, outcome
    assert zoned, "the servo session reserved no zone at the arbiter"
    while any(b.name.startswith("arm1/motion/") for b in two.obstacles_for("arm2")):
        assert time.monotonic() < deadline, "the zone was not released after the servo session"
        time.sleep(0.05)
    arm2.q = [0.0, -1.0, 1.0, -1.57, -1.57, 0.0]     # arm2 reaching towards arm1
    time.sleep(0.5)
    outcome = g.servo_robot([0.0, 0.0, 0.03, 0.0, 0.0, 0.0], time=1.0)
    g.reset_state()
    assert outcome.error_code is C.NOT_READY and "blocked by arm 'arm2'" in outcome.message, outcome
    arm2.q = list(TUCKED)


if __name__ == "__main__":
    from rostest_commander_runner import run_pytest_node

    sys.exit(run_pytest_node(__file__, "rostest_workspace_commander", sys.argv[1:]))
