#!/usr/bin/env python3
"""The sim as a stand-in for ur_robot_driver (run by ur_driver_interface.test).

A client written against the documented ur_robot_driver (ROS 1) API only: rospy, actionlib and
the control_msgs, ur_msgs, ur_dashboard_msgs, controller_manager_msgs, std_srvs, sensor_msgs and
std_msgs types; no arm_commander code. Names are ur_robot_driver's (relative to the arm's
namespace); the one sim-only interface used is sim/trigger_protective_stop. The driver starts
with the program stopped. Every wait is bounded in wall-clock time; no assertion is about speed.
"""
import sys
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal, FollowJointTrajectoryResult
from controller_manager_msgs.srv import ListControllers, SwitchController, SwitchControllerRequest
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from ur_dashboard_msgs.msg import RobotMode, SafetyMode
from ur_dashboard_msgs.srv import GetRobotMode, GetSafetyMode, IsProgramRunning
from ur_msgs.msg import IOStates
from ur_msgs.srv import SetIO, SetIORequest, SetSpeedSliderFraction

JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint"]
TRAJ = "scaled_pos_joint_traj_controller"
VEL = "joint_group_vel_controller"
HW = "ur_hardware_interface"
DASH = HW + "/dashboard"
WAIT = 60.0  # wall-clock seconds for anything


def wait_for(predicate, timeout=WAIT, what="condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class Latest:
    """The latest message of each topic."""

    def __init__(self):
        self.msgs = {}
        self.count = {}

    def keep(self, topic, msg_type):
        rospy.Subscriber(topic, msg_type, lambda m: self._put(topic, m), queue_size=50)

    def _put(self, topic, msg):
        self.msgs[topic] = msg
        self.count[topic] = self.count.get(topic, 0) + 1

    def __getitem__(self, topic):
        return self.msgs.get(topic)


class URDriverInterfaceTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node("ur_driver_interface_client")
        cls.latest = Latest()
        for topic, kind in (("joint_states", JointState), ("speed_scaling_factor", Float64),
                            (HW + "/robot_mode", RobotMode), (HW + "/safety_mode", SafetyMode),
                            (HW + "/robot_program_running", Bool), (HW + "/io_states", IOStates)):
            cls.latest.keep(topic, kind)
        cls.trigger = {}
        for name in ("play", "stop", "pause", "unlock_protective_stop", "brake_release", "power_on",
                     "close_safety_popup"):
            rospy.wait_for_service(f"{DASH}/{name}", WAIT)
            cls.trigger[name] = rospy.ServiceProxy(f"{DASH}/{name}", Trigger)
        cls.get_robot_mode = rospy.ServiceProxy(f"{DASH}/get_robot_mode", GetRobotMode)
        cls.get_safety_mode = rospy.ServiceProxy(f"{DASH}/get_safety_mode", GetSafetyMode)
        cls.program_running = rospy.ServiceProxy(f"{DASH}/program_running", IsProgramRunning)
        cls.set_slider = rospy.ServiceProxy(f"{HW}/set_speed_slider", SetSpeedSliderFraction)
        cls.set_io = rospy.ServiceProxy(f"{HW}/set_io", SetIO)
        cls.switch = rospy.ServiceProxy("controller_manager/switch_controller", SwitchController)
        cls.list_controllers = rospy.ServiceProxy("controller_manager/list_controllers", ListControllers)
        cls.protective_stop = rospy.ServiceProxy("sim/trigger_protective_stop", Trigger)
        for proxy in (cls.set_slider, cls.set_io, cls.switch, cls.list_controllers, cls.protective_stop):
            proxy.wait_for_service(WAIT)
        cls.velocity_pub = rospy.Publisher(f"{VEL}/command", Float64MultiArray, queue_size=10)
        cls.client = actionlib.SimpleActionClient(f"{TRAJ}/follow_joint_trajectory", FollowJointTrajectoryAction)
        assert cls.client.wait_for_server(rospy.Duration(WAIT)), "no trajectory action server"
        wait_for(lambda: all(cls.latest[t] is not None for t in
                             ("joint_states", HW + "/robot_mode", HW + "/safety_mode", HW + "/robot_program_running")),
                 what="joint states and the latched mode topics")

    # ------------------------------------------------------------------ helpers

    def q(self):
        return list(self.latest["joint_states"].position)

    def running(self):
        return self.latest[HW + "/robot_program_running"].data

    def play(self):
        if not self.running():
            self.assertTrue(self.trigger["play"]().success)
            wait_for(self.running, what="robot_program_running true")
        wait_for(lambda: self.controller_state(TRAJ) == "running" or self.controller_state(VEL) == "running",
                 what="a motion controller running")

    def controller_state(self, name):
        return {c.name: c.state for c in self.list_controllers().controller}.get(name)

    def goal(self, target, duration, names=None):
        traj = JointTrajectory(joint_names=names or JOINTS)
        traj.points = [JointTrajectoryPoint(positions=list(target), velocities=[0.0] * len(target),
                                            time_from_start=rospy.Duration.from_sec(duration))]
        return FollowJointTrajectoryGoal(trajectory=traj)

    def run_goal(self, goal, timeout=WAIT):
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(timeout)), "no result in time")
        return self.client.get_state(), self.client.get_result()

    def at_rest(self):
        return max(abs(v) for v in self.latest["joint_states"].velocity) < 1e-3

    def assert_unmoved(self, before, what):
        wait_for(self.at_rest, what="rest")
        moved = max(abs(a - b) for a, b in zip(self.q(), before, strict=True))
        self.assertLess(moved, 1e-3, f"{what}: the arm moved {moved} rad")

    def timed_move(self, delta, duration):
        """Sim time the joint takes from its first motion (1 mrad from the start) to half way,
        in a move of shoulder_pan by `delta`. On a rest-to-rest cubic both instants are fixed
        fractions of the executed trajectory time, so the figure is proportional to it, and the
        client's delay in sending the goal (under load) does not count."""
        start = self.q()
        target = list(start)
        target[0] += delta
        samples = []
        sub = rospy.Subscriber("joint_states", JointState,
                               lambda m: samples.append((m.header.stamp.to_sec(), m.position[0])), queue_size=500)
        wait_for(lambda: samples, what="joint states")
        state, result = self.run_goal(self.goal(target, duration))
        sub.unregister()
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.error_string)
        half = start[0] + delta / 2
        moving = [t for t, q in samples if abs(q - start[0]) > 1e-3]
        crossed = [t for t, q in samples if (q - half) * delta >= 0]
        self.assertTrue(moving and crossed, "the joint never passed half way")
        return crossed[0] - moving[0]

    # ------------------------------------------------------------------ tests (run in name order)

    def test_1_program_stopped_rejects_then_play_moves(self):
        self.assertFalse(self.running())
        self.assertEqual(self.latest[HW + "/robot_mode"].mode, RobotMode.RUNNING)
        self.assertEqual(self.latest[HW + "/safety_mode"].mode, SafetyMode.NORMAL)
        self.assertFalse(self.program_running().program_running)
        self.assertEqual(self.controller_state(TRAJ), "stopped")
        before = self.q()
        target = list(before)
        target[0] += 0.2
        state, result = self.run_goal(self.goal(target, 1.0))
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
        self.assert_unmoved(before, "goal while the program is stopped")
        self.play()
        self.assertEqual(self.get_robot_mode().robot_mode.mode, RobotMode.RUNNING)
        state, result = self.run_goal(self.goal(target, 1.0))
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.error_string)
        self.assertAlmostEqual(self.q()[0], target[0], delta=0.01)

    def test_2_speed_slider_half_doubles_the_time(self):
        self.play()
        wait_for(lambda: abs(self.latest["speed_scaling_factor"].data - 1.0) < 1e-9, what="speed scaling 1")
        nominal = self.timed_move(0.3, 2.0)
        self.assertFalse(self.set_slider(1.5).success)  # outside 0.01 .. 1
        self.assertTrue(self.set_slider(0.5).success)
        wait_for(lambda: abs(self.latest["speed_scaling_factor"].data - 0.5) < 1e-9, what="speed scaling 0.5")
        slow = self.timed_move(-0.3, 2.0)
        self.assertTrue(self.set_slider(1.0).success)
        self.assertGreater(slow / nominal, 1.8)  # twice as long (sim time), give or take tracking lag
        self.assertLess(slow / nominal, 2.2)

    def test_3_malformed_goals_get_the_real_errors_and_nothing_moves(self):
        self.play()
        before = self.q()
        wrong_joint = JOINTS[:-1] + ["wrist_4_joint"]
        cases = [
            ("unknown joint", self.goal(before, 1.0, wrong_joint), FollowJointTrajectoryResult.INVALID_JOINTS),
            ("missing joint", self.goal(before[:5], 1.0, JOINTS[:5]), FollowJointTrajectoryResult.INVALID_JOINTS),
            ("too few positions", self.goal(before[:5], 1.0), FollowJointTrajectoryResult.INVALID_GOAL),
        ]
        decreasing = self.goal(before, 1.0)
        decreasing.trajectory.points = [JointTrajectoryPoint(positions=before, time_from_start=rospy.Duration(2.0)),
                                        JointTrajectoryPoint(positions=before, time_from_start=rospy.Duration(1.0))]
        cases.append(("times not increasing", decreasing, FollowJointTrajectoryResult.INVALID_GOAL))
        empty = self.goal(before, 1.0)
        empty.trajectory.points = []
        cases.append(("no points", empty, FollowJointTrajectoryResult.INVALID_GOAL))
        for what, goal, code in cases:
            state, result = self.run_goal(goal)
            self.assertEqual(state, GoalStatus.REJECTED, what)
            self.assertEqual(result.error_code, code, f"{what}: {result.error_string}")
        self.assert_unmoved(before, "malformed goals")
        # Malformed calls of the other interfaces are refused and change nothing.
        self.assertFalse(self.set_slider(0.0).success)
        self.assertFalse(self.set_io(SetIORequest(fun=SetIORequest.FUN_SET_DIGITAL_OUT, pin=18, state=1.0)).success)
        self.assertFalse(self.set_io(SetIORequest(fun=SetIORequest.FUN_SET_FLAG, pin=0, state=1.0)).success)
        self.assertFalse(self.switch(start_controllers=["no_such_controller"], stop_controllers=[],
                                     strictness=SwitchControllerRequest.STRICT).ok)
        self.assertFalse(self.switch(start_controllers=[VEL], stop_controllers=[],
                                     strictness=SwitchControllerRequest.STRICT).ok)  # conflicts with TRAJ
        self.assertEqual(self.controller_state(TRAJ), "running")
        self.velocity_pub.publish(Float64MultiArray(data=[0.5] * 6))  # VEL not running: ignored
        time.sleep(0.5)
        self.assert_unmoved(before, "malformed calls")

    def test_4_io(self):
        for pin in (0, 9, 16):  # standard, configurable, tool
            self.assertTrue(self.set_io(SetIORequest(fun=SetIORequest.FUN_SET_DIGITAL_OUT, pin=pin,
                                                     state=SetIORequest.STATE_ON)).success)
            wait_for(lambda p=pin: self.latest[HW + "/io_states"].digital_out_states[p].state, what=f"output {pin} on")
            self.assertTrue(self.set_io(SetIORequest(fun=SetIORequest.FUN_SET_DIGITAL_OUT, pin=pin,
                                                     state=SetIORequest.STATE_OFF)).success)
            wait_for(lambda p=pin: not self.latest[HW + "/io_states"].digital_out_states[p].state,
                     what=f"output {pin} off")
        self.assertEqual(len(self.latest[HW + "/io_states"].digital_out_states), 18)

    def test_5_controller_switch_and_velocity_command(self):
        self.play()
        ok = self.switch(start_controllers=[VEL], stop_controllers=[TRAJ], strictness=SwitchControllerRequest.STRICT)
        self.assertTrue(ok.ok)
        self.assertEqual(self.controller_state(VEL), "running")
        self.assertEqual(self.controller_state(TRAJ), "stopped")
        before = self.q()
        state, result = self.run_goal(self.goal(before, 1.0))  # trajectory controller stopped
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
        wait_for(lambda: self.velocity_pub.get_num_connections() > 0, what="velocity command subscriber")
        deadline = time.monotonic() + WAIT
        while abs(self.q()[5] - before[5]) < 0.05 and time.monotonic() < deadline:
            self.velocity_pub.publish(Float64MultiArray(data=[0, 0, 0, 0, 0, 0.3]))
            time.sleep(0.01)
        self.assertGreater(self.q()[5] - before[5], 0.05, "the velocity command did not move wrist_3")
        # Stop publishing: the stale command brakes the arm to rest.
        wait_for(self.at_rest, what="rest after the commands stop")
        self.assertTrue(self.switch(start_controllers=[TRAJ], stop_controllers=[VEL],
                                    strictness=SwitchControllerRequest.STRICT).ok)
        self.assertEqual(self.controller_state(TRAJ), "running")

    def test_6_protective_stop_preempts_latches_and_unlocks(self):
        self.play()
        start = self.q()
        target = list(start)
        target[0] += 0.8
        self.client.send_goal(self.goal(target, 4.0))
        wait_for(lambda: abs(self.q()[0] - start[0]) > 0.02, what="motion")
        self.assertTrue(self.protective_stop().success)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(WAIT)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)  # its controller was stopped
        wait_for(lambda: self.latest[HW + "/safety_mode"].mode == SafetyMode.PROTECTIVE_STOP,
                 what="safety mode PROTECTIVE_STOP")
        self.assertEqual(self.get_safety_mode().safety_mode.mode, SafetyMode.PROTECTIVE_STOP)
        wait_for(lambda: not self.running(), what="program halted")
        self.assertEqual(self.latest["speed_scaling_factor"].data, 0.0)
        before = self.q()
        state, result = self.run_goal(self.goal(start, 2.0))
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
        self.assertFalse(self.trigger["play"]().success)  # not while the stop latches
        self.assert_unmoved(before, "goal during a protective stop")
        # The controller refuses an unlock for 5 s after the stop; then it works.
        def unlocked():
            time.sleep(0.25)  # ask again at most 4 times a second
            return self.trigger["unlock_protective_stop"]().success
        wait_for(unlocked, what="unlock accepted")
        wait_for(lambda: self.latest[HW + "/safety_mode"].mode == SafetyMode.NORMAL, what="NORMAL")
        self.assertFalse(self.running())  # the program must be played again
        self.play()
        state, result = self.run_goal(self.goal(start, 2.0))
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.error_string)

    def test_7_stop_and_pause(self):
        self.play()
        self.assertTrue(self.trigger["pause"]().success)
        wait_for(lambda: self.latest["speed_scaling_factor"].data == 0.0, what="speed scaling 0 while paused")
        self.assertTrue(self.running())
        self.assertTrue(self.trigger["play"]().success)
        self.assertTrue(self.trigger["stop"]().success)
        wait_for(lambda: not self.running(), what="program stopped")
        wait_for(lambda: self.controller_state(TRAJ) == "stopped", what="controller stopped with the program")
        self.play()
        self.assertEqual(self.controller_state(TRAJ), "running")


if __name__ == "__main__":
    rostest.rosrun("arm_commander_pkg", "rostest_ur_driver_interface", URDriverInterfaceTest, sys.argv)
