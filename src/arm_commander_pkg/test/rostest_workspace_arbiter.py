#!/usr/bin/env python3
"""rostest node for workspace_arbiter.test: the arbiter node with the two prefixed UR10s, used
through the commander node's client (arm_commander.ros.workspace_client.WorkspaceClient).

This node publishes /arm1/joint_states and /arm2/joint_states (what the drivers publish), then:
obstacles for each arm name the other one; arm1's reaching motion is granted, arm2's is refused
naming arm1 and the distance, granted after arm1's release; ~changes counts the changes; a
reservation held by a node that is then killed (SIGKILL) is released by the arbiter, so the
other arm can reserve again. Bounded waits only; no timing assertions.
"""
import os
import signal
import subprocess
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import JointState

from arm_commander.planning.shared_workspace import WorkspaceConflict
from arm_commander.ros.workspace_client import WorkspaceClient

WAIT = 60.0
ARBITER = "/workspace_arbiter"
JOINTS = {arm: [f"{arm}_{j}" for j in ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                                       "wrist_2_joint", "wrist_3_joint")] for arm in ("arm1", "arm2")}
TUCKED = [0.0, -2.4, 1.57, -1.57, -1.57, 0.0]
REACH = [0.0, -1.0, 1.0, -1.57, -1.57, 0.0]
PATH = np.linspace(TUCKED, REACH, 12)

#: a separate process that reserves arm1's reaching motion and then hangs (killed by the test).
OWNER = f"""
import time, numpy as np, rospy
from arm_commander.ros.workspace_client import WorkspaceClient
rospy.init_node("doomed_owner")
c = WorkspaceClient("{ARBITER}", {JOINTS['arm1']!r}, timeout=30.0)
r = c.reserve("arm1", np.linspace({TUCKED!r}, {REACH!r}, 12))
print("RESERVED", r.id, flush=True)
time.sleep(600)
"""


class TestWorkspaceArbiter(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_workspace_arbiter")
        cls.pubs = {arm: rospy.Publisher(f"/{arm}/joint_states", JointState, queue_size=5) for arm in JOINTS}
        cls.stop = threading.Event()
        cls.feeder = threading.Thread(target=cls._publish_states, daemon=True)
        cls.feeder.start()
        cls.clients = {arm: WorkspaceClient(ARBITER, JOINTS[arm], timeout=WAIT) for arm in JOINTS}

    @classmethod
    def tearDownClass(cls):
        cls.stop.set()
        cls.feeder.join(5)

    @classmethod
    def _publish_states(cls):
        while not cls.stop.is_set() and not rospy.is_shutdown():
            for arm, pub in cls.pubs.items():
                pub.publish(JointState(name=JOINTS[arm], position=TUCKED, velocity=[0.0] * 6))
            time.sleep(0.05)

    def _obstacles_when_ready(self, arm):
        deadline = time.monotonic() + WAIT
        while time.monotonic() < deadline:
            bodies = self.clients[arm].obstacles_for(arm)
            if bodies:
                return bodies
            time.sleep(0.1)
        self.fail(f"no obstacles for {arm} within {WAIT} s (joint states not reaching the arbiter?)")

    def test_1_obstacles_reserve_refuse_release(self):
        one, two = self.clients["arm1"], self.clients["arm2"]
        self.assertTrue(all(b.name.startswith("arm2/arm2_") for b in self._obstacles_when_ready("arm1")))
        self.assertTrue(all(b.name.startswith("arm1/arm1_") for b in self._obstacles_when_ready("arm2")))
        before = one.version
        granted = one.reserve("arm1", PATH)
        self.assertTrue(granted.id)
        self.assertTrue(two.wait_for_change(WAIT, before), "no ~changes message after a reservation")
        with self.assertRaises(WorkspaceConflict) as refused:
            two.reserve("arm2", PATH)
        self.assertEqual(refused.exception.blocking_arm, "arm1")
        self.assertLess(refused.exception.distance, 0.05)
        self.assertIn("arm 'arm1'", str(refused.exception))
        names = [b.name for b in two.obstacles_for("arm2")]
        self.assertTrue(names and all(n.startswith("arm1/") for n in names))
        self.assertEqual(two.blocking_arm(f"goal in collision with object {names[0]}", "arm2"), "arm1")
        self.assertTrue(one.release("arm1", granted.id))
        self.assertFalse(one.release("arm1", granted.id))
        second = two.reserve("arm2", PATH)
        self.assertTrue(two.release("arm2", second.id))

    def test_2_bad_requests_are_answered(self):
        with self.assertRaisesRegex(RuntimeError, "arm3"):
            WorkspaceClient(ARBITER, JOINTS["arm1"], timeout=WAIT).reserve("arm3", PATH)
        with self.assertRaisesRegex(RuntimeError, "arm1_shoulder_pan_joint|joint"):
            WorkspaceClient(ARBITER, ["a", "b", "c", "d", "e", "f"], timeout=WAIT).reserve("arm1", PATH)

    def test_3_a_killed_owner_releases_its_reservation(self):
        env = dict(os.environ)
        proc = subprocess.Popen([sys.executable, "-c", OWNER], stdout=subprocess.PIPE, text=True, env=env)
        try:
            line = ""
            deadline = time.monotonic() + WAIT
            while time.monotonic() < deadline and not line.startswith("RESERVED"):
                line = proc.stdout.readline()
            self.assertTrue(line.startswith("RESERVED"), f"the owner did not reserve: {line!r}")
            with self.assertRaises(WorkspaceConflict):
                self.clients["arm2"].reserve("arm2", PATH)
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)
        deadline = time.monotonic() + WAIT
        while True:
            try:
                res = self.clients["arm2"].reserve("arm2", PATH)
                break
            except WorkspaceConflict:
                self.assertLess(time.monotonic(), deadline, "the killed owner's reservation was never released")
                time.sleep(0.1)
        self.assertTrue(self.clients["arm2"].release("arm2", res.id))


if __name__ == "__main__":
    rostest.rosrun("arm_commander_pkg", "rostest_workspace_arbiter", TestWorkspaceArbiter,
                   [a for a in sys.argv if a != "--text"])
