#!/usr/bin/env python3
"""The sim driver node hosting two prefixed UR10s (run by sim_multi.test): each arm's interfaces in
its namespace with prefixed joint names, one /clock, a goal on arm1 moves arm1 only, a protective
stop of arm2 leaves arm1 running. Every wait is bounded in wall-clock time; no speed assertion."""
import sys
import time
import unittest

import actionlib
import control_msgs.msg as control_msgs
import numpy as np
import rosgraph
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectoryPoint
from ur_dashboard_msgs.msg import SafetyMode

WALL_TIMEOUT = 60.0
ACTION = "scaled_pos_joint_traj_controller/follow_joint_trajectory"
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint")


def latest(topic, cls):
    return rospy.wait_for_message(topic, cls, timeout=WALL_TIMEOUT)


class SimMulti(unittest.TestCase):
    def state(self, arm):
        msg = latest(f"/{arm}/joint_states", JointState)
        return list(msg.name), np.array(msg.position)

    def safety(self, arm):
        return latest(f"/{arm}/ur_hardware_interface/safety_mode", SafetyMode).mode

    def goal(self, arm, q1, duration=1.0):
        client = actionlib.SimpleActionClient(f"/{arm}/{ACTION}", control_msgs.FollowJointTrajectoryAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(WALL_TIMEOUT)))
        names, q0 = self.state(arm)
        goal = control_msgs.FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = names
        goal.trajectory.points = [JointTrajectoryPoint(positions=list(q0), velocities=[0.0] * 6,
                                                       time_from_start=rospy.Duration(0.0)),
                                  JointTrajectoryPoint(positions=list(q1), velocities=[0.0] * 6,
                                                       time_from_start=rospy.Duration(duration))]
        client.send_goal(goal)
        self.assertTrue(client.wait_for_result(rospy.Duration(WALL_TIMEOUT)))
        return client.get_state(), client.get_result()

    def test_1_prefixed_joint_states_in_each_namespace_one_clock(self):
        for arm in ("arm1", "arm2"):
            names, _ = self.state(arm)
            self.assertEqual(names, [f"{arm}_{j}" for j in JOINTS])
        _, q2 = self.state("arm2")
        self.assertAlmostEqual(q2[0], 0.1, delta=0.01)   # the entry's initial_positions
        publishers = dict(rosgraph.Master("/rostest_sim_multi").getSystemState()[0])
        self.assertEqual(publishers.get("/clock"), ["/sim_driver"])

    def test_2_a_goal_of_arm1_moves_arm1_only(self):
        _, q1 = self.state("arm1")
        _, q2 = self.state("arm2")
        target = q1 + np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
        status, result = self.goal("arm1", target)
        self.assertEqual(status, GoalStatus.SUCCEEDED, result)
        self.assertTrue(np.allclose(self.state("arm1")[1], target, atol=0.01))
        self.assertTrue(np.allclose(self.state("arm2")[1], q2, atol=1e-3))

    def test_2b_controllers_switch_per_arm_under_ur_robot_drivers_names(self):
        from controller_manager_msgs.srv import ListControllers, SwitchController
        switch = rospy.ServiceProxy("/arm2/controller_manager/switch_controller", SwitchController)
        listing = rospy.ServiceProxy("/arm2/controller_manager/list_controllers", ListControllers)
        switch.wait_for_service(WALL_TIMEOUT)

        def running(arm):
            proxy = rospy.ServiceProxy(f"/{arm}/controller_manager/list_controllers", ListControllers)
            return sorted(c.name for c in proxy().controller if c.state == "running")

        self.assertIn("scaled_pos_joint_traj_controller", [c.name for c in listing().controller])
        self.assertTrue(switch(start_controllers=["joint_group_vel_controller"],
                               stop_controllers=["scaled_pos_joint_traj_controller"], strictness=2).ok)
        self.assertIn("joint_group_vel_controller", running("arm2"))
        # arm1's controllers are its own: untouched.
        self.assertIn("scaled_pos_joint_traj_controller", running("arm1"))
        self.assertNotIn("joint_group_vel_controller", running("arm1"))
        self.assertTrue(switch(start_controllers=["scaled_pos_joint_traj_controller"],
                               stop_controllers=["joint_group_vel_controller"], strictness=2).ok)
        self.assertIn("scaled_pos_joint_traj_controller", running("arm2"))

    def test_3_a_protective_stop_of_arm2_leaves_arm1_running(self):
        stop = rospy.ServiceProxy("/arm2/sim/trigger_protective_stop", Trigger)
        stop.wait_for_service(WALL_TIMEOUT)
        self.assertTrue(stop().success)
        deadline = time.monotonic() + WALL_TIMEOUT
        while self.safety("arm2") != SafetyMode.PROTECTIVE_STOP and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertEqual(self.safety("arm2"), SafetyMode.PROTECTIVE_STOP)
        self.assertEqual(self.safety("arm1"), SafetyMode.NORMAL)
        _, q1 = self.state("arm1")
        status, result = self.goal("arm1", q1 - np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]))
        self.assertEqual(status, GoalStatus.SUCCEEDED, result)
        self.assertEqual(self.safety("arm1"), SafetyMode.NORMAL)
        self.assertEqual(self.safety("arm2"), SafetyMode.PROTECTIVE_STOP)


if __name__ == "__main__":
    rospy.init_node("rostest_sim_multi")
    rostest.rosrun("arm_commander_pkg", "rostest_sim_multi", SimMulti, sys.argv)
