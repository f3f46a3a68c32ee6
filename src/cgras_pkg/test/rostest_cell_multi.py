#!/usr/bin/env python3
"""rostest node for cell_multi.test: two UR10s in one sim world (launch/cell_multi.launch with the
commanders only), over ROS with the real simulation, commanders and workspace arbiter.

Ordered cases over one launch (the arms keep their state between them):
/tf has no duplicate or clashing frames (one parent and one publisher per child frame, both
arms' links under `world`, each commander's scene objects and cell frames with its prefix);
commands, cancels and protective stops of arm1 leave arm2's joints and safety mode unchanged,
and arm2's move running meanwhile succeeds; moves of the two arms whose straight paths would
collide, sent at the same time, both end SUCCEEDED with no protective stop and the arms' sphere models
never overlapping (one waits for the other or plans around it); killing arm1's commander leaves
arm2's commander and its move running. After every case: no protective stop that the case did
not trigger itself.
"""
import os
import threading
import unittest

from arm_commander.workspace_venv import reexec_in_workspace_venv  # noqa: E402 - stdlib only

reexec_in_workspace_venv(__file__, "py_trees")

import numpy as np  # noqa: E402
import rosnode  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

from arm_commander.api.general_commander import GeneralCommander  # noqa: E402
from arm_commander.api.states import GeneralCommanderStates as S  # noqa: E402
from arm_commander.ros.arm_observer import ArmObserver, wait_for  # noqa: E402
from arm_commander.ros.client_core import RosCore  # noqa: E402

ARMS = ("arm1", "arm2")
STARTUP = 240.0     # wall s: driver, arbiter, commanders up
MOVE_TIMEOUT = 240.0
STILL = 1e-4        # rad: an arm that was not commanded moves less than this
TANK = (0.75, 0.0, 0.5)   # the tank frame's origin in the world (config/cgras_cell_multi.yaml, nominal)
HOVER = 0.35              # ee_tip above the tank floor, clear of the rim (config/cgras_scene.yaml)


def tank_pose(x, y, z=HOVER, yaw=0.0):
    """xyzrpy in the world of ee_tip looking straight down over tank-frame (x, y, z)."""
    return [TANK[0] + x, TANK[1] + y, TANK[2] + z, np.pi, 0.0, yaw]


class TfRecorder:
    """Every (child, parent, publisher) seen on /tf and /tf_static."""

    def __init__(self):
        self.lock = threading.Lock()
        self.parents, self.publishers = {}, {}
        self.subs = [rospy.Subscriber(t, TFMessage, self.on_tf, queue_size=200) for t in ("/tf", "/tf_static")]

    def on_tf(self, msg):
        caller = msg._connection_header.get("callerid", "?")
        with self.lock:
            for t in msg.transforms:
                self.parents.setdefault(t.child_frame_id, set()).add(t.header.frame_id)
                self.publishers.setdefault(t.child_frame_id, set()).add(caller)

    def frames(self):
        with self.lock:
            return set(self.parents)


class TestCellMulti(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_cell_multi")
        cls.tf = TfRecorder()
        cls.observers = {arm: ArmObserver(f"/{arm}/joint_states", f"/{arm}/ur_hardware_interface/safety_mode",
                                          f"/{arm}/scaled_pos_joint_traj_controller/follow_joint_trajectory")
                         for arm in ARMS}
        cls.commanders = {arm: GeneralCommander(RosCore(f"/{arm}/commander", joint_states_topic=f"/{arm}/joint_states",
                                                        connect_timeout=STARTUP), name=arm) for arm in ARMS}
        for arm in ARMS:
            cls.commanders[arm].set_scaling(1.0, 1.0)
            assert cls.observers[arm].wait_at_rest(None, STARTUP), f"{arm}: no joint states at rest"
        cls.expected_stops = {arm: 0 for arm in ARMS}
        cls.spheres = None
        cls.min_gap = [np.inf]

    @classmethod
    def _sphere_models(cls):
        from arm_commander.planning.arm_spheres import SphereModel
        from arm_commander.planning.robot_config import RobotConfig
        config_dir = rospy.get_param("~config_dir")
        return {arm: SphereModel.from_robot(RobotConfig.load(os.path.join(
            config_dir, "robots", "multi", f"{arm}_ur10_camera.yaml")).robot_model(), margin=0.0) for arm in ARMS}

    @classmethod
    def _gap(cls, q1, q2):
        """Closest approach of the two arms' sphere models (surfaces; < 0: they overlap)."""
        c1, c2 = cls.spheres["arm1"].centres(q1), cls.spheres["arm2"].centres(q2)
        r1, r2 = cls.spheres["arm1"].radii, cls.spheres["arm2"].radii
        return float((np.linalg.norm(c1[:, None] - c2[None], axis=2) - r1[:, None] - r2[None]).min())

    @classmethod
    def _ik(cls, arm, pose):
        from arm_commander.geometry import transforms as tf
        from arm_commander.planning.kinematics import solve_ik
        robot = cls.spheres[arm].robot
        result = solve_ik(robot, tf.xyzrpy_to_matrix(pose), seed=cls.observers[arm].joint_positions())
        assert result.success, f"{arm}: no IK for {pose}"
        return result.q

    @classmethod
    def _track_gap(cls, _event):
        q = {arm: cls.observers[arm].joint_positions() for arm in ARMS}
        if any(v is None for v in q.values()):
            return
        cls.min_gap[0] = min(cls.min_gap[0], cls._gap(q["arm1"], q["arm2"]))

    def tearDown(self):
        for arm in ARMS:
            stops = self.observers[arm].protective_stops()
            self.assertEqual(len(stops), self.expected_stops[arm], f"{arm} left NORMAL mode unexpectedly: {stops}")

    # -- helpers ------------------------------------------------------------------------------
    def move(self, arm, pose, wait=True):
        commander = self.commanders[arm]
        if commander.get_commander_state() != S.BUSY:
            commander.reset_state()   # the previous command's outcome has been read
        return commander.move_to_pose(pose, "world", wait=wait)

    def wait_end(self, arm, outcome, what):
        commander = self.commanders[arm]
        self.assertTrue(wait_for(lambda: commander.get_outcome(outcome.command_id).done, MOVE_TIMEOUT, 0.05),
                        f"{arm}: {what} did not end within {MOVE_TIMEOUT} s")
        return commander.get_outcome(outcome.command_id)

    def assert_succeeded(self, arm, outcome, what):
        self.assertEqual(outcome.state, S.SUCCEEDED, f"{arm}: {what}: {outcome.state} {outcome.message}")

    def trigger_protective_stop(self, arm):
        rospy.wait_for_service(f"/{arm}/sim/trigger_protective_stop", 30.0)
        self.assertTrue(rospy.ServiceProxy(f"/{arm}/sim/trigger_protective_stop", Trigger)().success)
        self.expected_stops[arm] += 1

    def unlock(self, arm):
        """Unlock the protective stop and play the program again (as on a UR)."""
        for service in ("unlock_protective_stop", "play"):
            name = f"/{arm}/ur_hardware_interface/dashboard/{service}"
            rospy.wait_for_service(name, 30.0)
            self.assertTrue(rospy.ServiceProxy(name, Trigger)().success, f"{arm}: {service} refused")
        from std_msgs.msg import Bool
        topic = f"/{arm}/ur_hardware_interface/robot_program_running"
        self.assertTrue(wait_for(lambda: rospy.wait_for_message(topic, Bool, timeout=10.0).data, 30.0, 0.1),
                        f"{arm}: the program did not run again")

    # -- cases, in order ------------------------------------------------------------------------
    def test_1_tf_has_no_duplicate_or_clashing_frames(self):
        for arm, y in zip(ARMS, (0.2, -0.2), strict=True):   # the same name in both commanders
            self.commanders[arm].add_box_to_scene("marker_box", [0.05, 0.05, 0.05], [0.2, y, 1.2])
        wanted = {f"{arm}_{link}" for arm in ARMS for link in ("base_link", "tool0", "camera_optical_frame")}
        wanted |= {f"{arm}_marker_box" for arm in ARMS}
        self.assertTrue(wait_for(lambda: wanted <= self.tf.frames(), 30.0, 0.1),
                        f"missing on /tf: {sorted(wanted - self.tf.frames())}")
        rospy.sleep(1.0)   # sim time: every broadcaster has sent a few rounds
        with self.tf.lock:
            parents = {k: set(v) for k, v in self.tf.parents.items()}
            publishers = {k: set(v) for k, v in self.tf.publishers.items()}
        for child, ps in parents.items():
            self.assertEqual(len(ps), 1, f"/tf: {child} has several parents {sorted(ps)}")
            self.assertEqual(len(publishers[child]), 1, f"/tf: {child} is published by {sorted(publishers[child])}")
        self.assertNotIn("marker_box", parents, "an unprefixed scene object on /tf")
        self.assertNotIn("tank", parents, "an unprefixed cell frame on /tf")
        for arm in ARMS:
            # one tree: each arm's links up to world
            frame, seen = f"{arm}_tool0", set()
            while frame in parents and frame not in seen:
                seen.add(frame)
                frame = next(iter(parents[frame]))
            self.assertEqual(frame, "world", f"{arm}_tool0 does not lead to world on /tf (ends at {frame})")
            self.commanders[arm].remove_object("marker_box")

    def test_2_commands_cancels_and_stops_of_one_arm_leave_the_other(self):
        a1, a2 = self.commanders["arm1"], self.commanders["arm2"]
        self.assert_succeeded("arm1", self.move("arm1", tank_pose(-0.15, -0.1)), "move over the tank")
        q2 = self.observers["arm2"].joint_positions()
        # a move of arm1, cancelled in the middle: slow, so that at the sim's real 4x it cannot end
        # (at full speed, 0.15 s wall) before the abort arrives
        a1.set_scaling(0.1, 0.1)
        try:
            outcome = self.move("arm1", tank_pose(-0.15, 0.2), wait=False)
        finally:
            a1.set_scaling(1.0, 1.0)   # copied into the request when issued: the move keeps 0.1
        self.assertTrue(wait_for(lambda: self.observers["arm1"].max_joint_speed() > 0.01, 60.0, 0.02),
                        "arm1 did not start moving")
        a1.abort_move(wait=True)
        outcome = self.wait_end("arm1", outcome, "the cancelled move")
        self.assertNotEqual(outcome.state, S.SUCCEEDED)
        # a protective stop of arm1, then its unlock
        self.trigger_protective_stop("arm1")
        rospy.sleep(0.5)
        self.unlock("arm1")
        self.assertLess(float(np.max(np.abs(self.observers["arm2"].joint_positions() - q2))), STILL,
                        "arm2 moved while only arm1 was commanded")
        self.assertEqual(self.observers["arm2"].protective_stops(), [])
        # arm2 moving while arm1 is commanded, cancelled and stopped again
        moving = self.move("arm2", tank_pose(0.15, 0.1, yaw=np.pi), wait=False)
        self.assertTrue(wait_for(lambda: self.observers["arm2"].max_joint_speed() > 0.05, 60.0, 0.02),
                        "arm2 did not start moving")
        other = self.move("arm1", tank_pose(-0.2, -0.1), wait=False)
        a1.abort_move(wait=True)
        self.wait_end("arm1", other, "arm1's cancelled move")
        self.trigger_protective_stop("arm1")
        self.assert_succeeded("arm2", self.wait_end("arm2", moving, "arm2's move"), "arm2's move")
        self.assertEqual(self.observers["arm2"].protective_stops(), [], "arm1's protective stop stopped arm2")
        rospy.sleep(0.5)
        self.unlock("arm1")
        self.assertTrue(wait_for(lambda: a2.get_commander_state() in (S.READY, S.SUCCEEDED), 10.0),
                        f"arm2's commander is {a2.get_commander_state()}")

    def test_3_crossing_moves_end_without_contact(self):
        # arm1 sweeps along the tank's y at x = -0.05 while arm2 comes in along x to x = 0.05: at
        # the same time arm1 would hit arm2 halfway (checked below on the sphere models). Starts
        # and goals are clear of each other, so each move can end: one arm waits for the other's
        # reserved motion or plans around it.
        starts = {"arm1": tank_pose(-0.05, -0.25), "arm2": tank_pose(0.22, 0.0, yaw=np.pi)}
        goals = {"arm1": tank_pose(-0.05, 0.25), "arm2": tank_pose(0.05, 0.0, yaw=np.pi)}
        type(self).spheres = self._sphere_models()
        halfway = self._gap(self._ik("arm1", tank_pose(-0.05, 0.0)), self._ik("arm2", goals["arm2"]))
        self.assertLess(halfway, 0.0, "the test's paths would not meet: it would not test anything")
        for arm in ARMS:
            self.assert_succeeded(arm, self.move(arm, starts[arm]), "the move to the start")
        self.min_gap[0] = np.inf
        watch = rospy.Timer(rospy.Duration(0.02), self._track_gap)   # sim time: 50 joint-state pairs per sim s
        try:
            outcomes = {arm: self.move(arm, goals[arm], wait=False) for arm in ARMS}
            ended = {arm: self.wait_end(arm, outcomes[arm], "the crossing move") for arm in ARMS}
        finally:
            watch.shutdown()
        for arm in ARMS:
            self.assert_succeeded(arm, ended[arm], "the crossing move")
        rospy.loginfo(f"crossing moves: the arms' spheres came within {self.min_gap[0] * 1000:.0f} mm")
        self.assertGreater(self.min_gap[0], 0.0, "the arms' sphere models overlapped during the crossing moves")

    def test_4_killing_one_arms_commander_leaves_the_other_running(self):
        a2 = self.commanders["arm2"]
        moving = self.move("arm2", tank_pose(0.2, 0.0, yaw=np.pi), wait=False)
        self.assertTrue(wait_for(lambda: self.observers["arm2"].max_joint_speed() > 0.05, 60.0, 0.02),
                        "arm2 did not start moving")
        self.assertEqual(rosnode.kill_nodes(["/arm1/commander"])[1], [], "could not kill /arm1/commander")
        self.assert_succeeded("arm2", self.wait_end("arm2", moving, "arm2's move"),
                              "arm2's move after arm1's commander died")
        self.assert_succeeded("arm2", self.move("arm2", tank_pose(0.15, -0.1, yaw=np.pi)), "arm2's next move")
        self.assertNotIn("marker_box", a2.list_object_names())   # arm2's commander still answers its services


if __name__ == "__main__":
    rostest.rosrun("cgras_pkg", "rostest_cell_multi", TestCellMulti)
