#!/usr/bin/env python3
"""Integration test of the PyBullet UR10 driver through ROS (run by sim_driver.test).

launch/sim.launch runs the driver with /use_sim_time and real_time_factor > 1; this node talks
to it like a client would: the deprecated FollowJointTrajectory action, /joint_states, the command topic,
the e-stop topic, the stop / reset / capture services, robot_status and range_finder. Interface
names are read from the driver's parameters. Every wait is bounded in wall-clock time (sim time
stops if the driver dies); assertions are about behaviour, never about speed.
"""
import json
import os
import subprocess
import sys
import threading
import time
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import actionlib  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from arm_commander_pkg.msg import (  # noqa: E402
    FollowJointTrajectoryAction,
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    RobotStatus,
)
from arm_commander_pkg.srv import CaptureImage  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Image, JointState, Range  # noqa: E402
from std_msgs.msg import Bool, String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402

from cgras.cell import load_cell  # noqa: E402
from sim_test_helpers import Kinematics, camera_over_tile, travel_time  # noqa: E402

# s: goals that a stop / e-stop must catch mid-way; stopped as soon as the arm moves, so a
# client lagging the sim (loaded machine, 4x real time) still stops them seconds before their end.
STOP_GOAL_DURATION = 5.0
WALL_TIMEOUT = 60.0  # s: generous, for a loaded machine; the .test time-limit bounds the whole run
TERMINAL = {GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.PREEMPTED, GoalStatus.REJECTED,
            GoalStatus.RECALLED, GoalStatus.LOST}


# A separate process (so that this client's own work on a huge goal does not delay the
# callbacks) that records the wall-clock arrival of /joint_states until "done" on stdin.
GAP_MONITOR = """
import json, sys, threading, time
import rospy
from sensor_msgs.msg import JointState
arrivals = []
def on_state(msg):
    arrivals.append((time.monotonic(), msg.header.stamp.to_sec()))
rospy.init_node("joint_state_gap_monitor", anonymous=True, disable_signals=True)
rospy.Subscriber(sys.argv[1], JointState, on_state, queue_size=1000, tcp_nodelay=True)
while not arrivals:
    time.sleep(0.01)
print("ready", flush=True)
sys.stdin.readline()
wall = [b[0] - a[0] for a, b in zip(arrivals, arrivals[1:])] or [0.0]
stamp = [b[1] - a[1] for a, b in zip(arrivals, arrivals[1:])] or [0.0]
print(json.dumps({"count": len(arrivals), "max_wall_gap": max(wall), "max_stamp_gap": max(stamp)}), flush=True)
"""


def wait_for(predicate, timeout=WALL_TIMEOUT, what="condition"):
    """Poll `predicate` until true or `timeout` s of wall time; AssertionError naming `what`."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        if predicate():
            return
        time.sleep(0.01)
    if rospy.is_shutdown():
        raise AssertionError(f"ROS shut down while waiting for {what}")
    raise AssertionError(f"timed out after {timeout} s (wall) waiting for {what}")


class Observer:
    """Latest messages of the driver's topics."""

    def __init__(self, topics):
        self.lock = threading.Lock()
        self.joint_states = []
        self.status = None
        self.ranges = []
        self.command_status = []
        self.images = []
        self.clock = None
        rospy.Subscriber(topics["joint_states"], JointState, self._append("joint_states"), queue_size=200)
        rospy.Subscriber(topics["robot_status"], RobotStatus, self._set_status, queue_size=20)
        rospy.Subscriber(topics["range"], Range, self._append("ranges"), queue_size=50)
        rospy.Subscriber(topics["command_status"], String, self._append("command_status"), queue_size=20)
        rospy.Subscriber(topics["image"], Image, self._append("images"), queue_size=2)
        rospy.Subscriber("/clock", Clock, self._set_clock, queue_size=1)

    def _append(self, name):
        def callback(msg):
            with self.lock:
                items = getattr(self, name)
                items.append(msg)
                del items[:-2000]
        return callback

    def _set_status(self, msg):
        with self.lock:
            self.status = msg

    def _set_clock(self, msg):
        self.clock = msg.clock.to_sec()

    def last_joint_state(self):
        with self.lock:
            return self.joint_states[-1] if self.joint_states else None

    def fresh_joint_state(self):
        """The latest joint state once one stamped at or after the client's current (sim) time
        has arrived: on a loaded machine the subscriber's queue lags behind the driver, and a
        stale state makes a wrong start point (the goal is rejected) or a wrong verdict."""
        now = rospy.get_rostime()
        wait_for(lambda: self.last_joint_state() is not None and self.last_joint_state().header.stamp >= now,
                 what=f"a joint state stamped at or after {now.to_sec():.3f} s")
        return self.last_joint_state()

    def positions(self):
        return np.array(self.fresh_joint_state().position)

    def velocities(self):
        return np.array(self.fresh_joint_state().velocity)

    def wait_for_new_joint_states(self, count=3):
        with self.lock:
            start = len(self.joint_states), self.joint_states[-1].header.stamp if self.joint_states else None
        wait_for(lambda: self.last_joint_state() is not None and self.last_joint_state().header.stamp != start[1]
                 and len(self.joint_states) >= min(start[0] + count, 2000), what="new joint states")


class TestSimDriver(unittest.TestCase):
    """One driver for all cases; setUp brings it back to NORMAL at the home pose."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_sim_driver")
        driver = rospy.get_param("~driver", "sim_driver")
        wait_for(lambda: rospy.has_param(f"{driver}/topics"), what=f"parameters of {driver}")
        cls.topics = rospy.get_param(f"{driver}/topics")
        joints = rospy.get_param(f"{driver}/joints")
        cls.names = list(joints["names"])
        cls.home = np.array([joints["initial_positions"][n] for n in cls.names])
        cls.goal_position_tolerance = rospy.get_param(f"{driver}/tolerances/goal_position")
        cls.cell = load_cell(rospy.get_param(f"{driver}/cell_arg"))  # the cgras.cell factory's argument
        cls.kin = Kinematics(rospy.get_param("robot_description"))
        cls.obs = Observer(cls.topics)
        wait_for(lambda: cls.obs.clock is not None and cls.obs.last_joint_state() is not None,
                 what="/clock and joint states")
        cls.client = actionlib.SimpleActionClient(cls.topics["legacy_trajectory_action"], FollowJointTrajectoryAction)
        # Sim time is running (checked above), so this ROS-time timeout is a real bound.
        assert cls.client.wait_for_server(rospy.Duration(30.0)), "trajectory action server not up"
        cls.command_pub = rospy.Publisher(cls.topics["command"], JointTrajectory, queue_size=5)
        cls.estop_pub = rospy.Publisher(cls.topics["estop"], Bool, queue_size=5, latch=True)
        for name in ("stop_service", "reset_service", "capture_service"):
            rospy.wait_for_service(cls.topics[name], timeout=WALL_TIMEOUT)
        cls.stop = rospy.ServiceProxy(cls.topics["stop_service"], Trigger)
        cls.reset = rospy.ServiceProxy(cls.topics["reset_service"], Trigger)
        cls.capture = rospy.ServiceProxy(cls.topics["capture_service"], CaptureImage)
        wait_for(lambda: cls.command_pub.get_num_connections() > 0 and cls.estop_pub.get_num_connections() > 0,
                 what="driver subscriptions")

    def setUp(self):
        self.estop_pub.publish(Bool(data=False))
        wait_for(lambda: self.reset().success, what="a successful reset")
        wait_for(lambda: self.obs.status is not None and self.obs.status.mode == RobotStatus.NORMAL,
                 what="NORMAL mode")
        if np.max(np.abs(self.obs.positions() - self.home)) > 0.01:
            state, _ = self.move_to(self.home)
            self.assertEqual(state, GoalStatus.SUCCEEDED, "could not return home")

    # ----------------------------------------------------------------- helpers

    def trajectory(self, q1, duration, q0=None):
        q0 = self.obs.positions() if q0 is None else q0
        traj = JointTrajectory()
        traj.joint_names = self.names
        for t, q in ((0.0, q0), (duration, q1)):
            traj.points.append(JointTrajectoryPoint(positions=list(q), velocities=[0.0] * len(q),
                                                    time_from_start=rospy.Duration.from_sec(t)))
        return traj

    def send(self, q1, duration=None):
        duration = duration or travel_time(self.obs.positions(), q1, 1.0)
        self.client.send_goal(FollowJointTrajectoryGoal(trajectory=self.trajectory(q1, duration)))
        wait_for(lambda: self.client.get_state() != GoalStatus.PENDING, what="goal acceptance")
        return duration

    def result(self):
        wait_for(lambda: self.client.get_state() in TERMINAL, what="the goal's result")
        wait_for(lambda: self.client.get_result() is not None or self.client.get_state() == GoalStatus.LOST,
                 what="the result message")
        return self.client.get_state(), self.client.get_result()

    def move_to(self, q1, duration=None):
        self.send(q1, duration)
        return self.result()

    def over_tile(self, tile, height):
        return self.kin.ik("camera_optical_frame", camera_over_tile(self.cell, *tile, height), self.home)

    def wait_sim(self, seconds):
        start = self.obs.clock
        wait_for(lambda: self.obs.clock >= start + seconds, what=f"{seconds} s of sim time")

    def wait_settled(self, tolerance, window):
        """The joint positions once two samples `window` s of sim time apart differ by less than
        `tolerance` rad (bounded by wait_for's wall timeout)."""
        state = {"last": self.obs.positions(), "clock": self.obs.clock}

        def settled():
            if self.obs.clock < state["clock"] + window:
                return False
            now = self.obs.positions()
            done = np.max(np.abs(now - state["last"])) < tolerance
            state.update(last=now, clock=self.obs.clock)
            return done
        wait_for(settled, what=f"the arm settled within {tolerance} rad over {window} s")
        return state["last"]

    def send_long_goal_and_wait_until_moving(self, q1):
        """A goal long enough (STOP_GOAL_DURATION) that a stop sent once the arm moves arrives
        while it runs, even when this client lags the 4x-real-time sim by a second of sim time."""
        self.send(q1, STOP_GOAL_DURATION)
        wait_for(lambda: np.max(np.abs(self.obs.velocities())) > 0.05, what="the arm moving")
        self.assertEqual(self.client.get_state(), GoalStatus.ACTIVE, "the goal ended before the stop was sent")

    def assert_at_rest(self):
        self.obs.wait_for_new_joint_states()
        speeds = np.abs(self.obs.velocities())
        self.assertTrue(np.all(speeds < 1e-3), f"joint speeds {speeds} not below 1e-3 rad/s")

    def assert_goal_refused(self):
        self.client.send_goal(FollowJointTrajectoryGoal(trajectory=self.trajectory(self.home, 2.0)))
        state, result = self.result()
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertIn("reset", result.error_string)

    # ----------------------------------------------------------------- cases

    def test_joint_states_at_125_hz_of_sim_time(self):
        self.wait_sim(0.5)
        with self.obs.lock:
            stamps = [m.header.stamp.to_sec() for m in self.obs.joint_states[-60:]]
        periods = np.diff(stamps)
        self.assertTrue(np.allclose(periods, 0.008, atol=1e-6), f"periods {periods}")
        msg = self.obs.last_joint_state()
        self.assertEqual(list(msg.name), self.names)
        self.assertEqual(len(msg.effort), len(self.names))
        self.assertEqual(self.obs.status.mode_name, "NORMAL")

    def test_goal_reaches_the_target_within_tolerance(self):
        q1 = self.over_tile((1, 1), 0.10)
        state, result = self.move_to(q1)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.error_string)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.SUCCESSFUL)
        self.obs.wait_for_new_joint_states()
        error = np.max(np.abs(self.obs.positions() - q1))
        self.assertLess(error, self.goal_position_tolerance)

    def test_cancel_mid_way_stops_and_reports_preempted(self):
        q1 = self.over_tile((2, 0), 0.10)
        duration = self.send(q1, 2.0)
        self.wait_sim(duration / 2)
        self.assertGreater(np.max(np.abs(self.obs.velocities())), 0.1, "the arm should be moving")
        self.client.cancel_goal()
        state, _ = self.result()
        self.assertEqual(state, GoalStatus.PREEMPTED)
        self.assert_at_rest()
        self.assertGreater(np.max(np.abs(self.obs.positions() - q1)), 0.05, "it stopped short of the goal")

    def test_invalid_goals_are_rejected_with_their_code_and_do_not_move(self):
        q0 = self.obs.positions()
        q1 = q0 + 0.2
        cases = []
        bad_names = self.trajectory(q1, 2.0)
        bad_names.joint_names = self.names[:-1] + ["wrist_4_joint"]
        cases.append(("unknown joint", bad_names, FollowJointTrajectoryResult.INVALID_JOINTS, "wrist_4_joint"))
        duplicate = self.trajectory(q1, 2.0)
        duplicate.joint_names = self.names[:-1] + [self.names[0]]
        cases.append(("duplicate joint", duplicate, FollowJointTrajectoryResult.INVALID_JOINTS, "duplicate"))
        missing = self.trajectory(q1, 2.0)
        missing.joint_names = self.names[:-1]
        for p in missing.points:
            p.positions, p.velocities = p.positions[:-1], p.velocities[:-1]
        cases.append(("missing joint", missing, FollowJointTrajectoryResult.INVALID_JOINTS, "missing"))
        far = q1.copy()
        far[2] = 3.5
        cases.append(("position limit", self.trajectory(far, 2.0), FollowJointTrajectoryResult.INVALID_GOAL,
                      "outside its limits"))
        fast = self.trajectory(q1, 2.0)
        fast.points[1].velocities = [0.0, 0.0, 0.0, 0.0, 0.0, 5.0]
        cases.append(("velocity limit", fast, FollowJointTrajectoryResult.INVALID_GOAL, "exceeds its limit"))
        times = self.trajectory(q1, 2.0)
        times.points[1].time_from_start = rospy.Duration(0)
        cases.append(("times", times, FollowJointTrajectoryResult.INVALID_GOAL, "increase strictly"))
        nan = self.trajectory(q1, 2.0)
        nan.points[1].positions = list(q1[:-1]) + [float("nan")]
        cases.append(("nan", nan, FollowJointTrajectoryResult.INVALID_GOAL, "nan"))
        ragged = self.trajectory(q1, 2.0)
        ragged.points[1].velocities = [0.0] * 3
        cases.append(("lengths", ragged, FollowJointTrajectoryResult.INVALID_GOAL, "3 velocities"))
        start = self.trajectory(q1, 2.0, q0=q0 + 0.1)
        cases.append(("start state", start, FollowJointTrajectoryResult.INVALID_GOAL, "start point differs"))
        old = self.trajectory(q1, 2.0)
        wait_for(lambda: self.obs.clock > 3.0, what="sim time past 3 s")
        # Starts just after t = 0 and ends at t = 2 s: over before the current time.
        old.header.stamp = rospy.Time(0, 1000)
        cases.append(("old stamp", old, FollowJointTrajectoryResult.OLD_HEADER_TIMESTAMP, "too old"))
        for label, traj, code, fragment in cases:
            with self.subTest(label):
                self.client.send_goal(FollowJointTrajectoryGoal(trajectory=traj))
                state, result = self.result()
                self.assertEqual(state, GoalStatus.REJECTED, f"{label}: {result.error_string}")
                self.assertEqual(result.error_code, code, f"{label}: {result.error_string}")
                self.assertIn(fragment, result.error_string)
        self.obs.wait_for_new_joint_states()
        self.assertLess(np.max(np.abs(self.obs.positions() - q0)), 1e-4, "an invalid goal moved the arm")
        self.assert_at_rest()

    def test_huge_trajectories_are_rejected_in_the_goal_thread_and_joint_states_keep_flowing(self):
        # Was: a 300,000-point goal took 8 s to reject and stalled /joint_states for 0.67 s; a goal
        # with 1M values got a 5 MB result text. The point count is refused in the goal callback,
        # before any conversion; checks never run in the simulation loop.
        q0 = self.obs.positions()
        huge = JointTrajectory(joint_names=self.names)
        point = JointTrajectoryPoint(positions=list(q0), velocities=[0.0] * len(q0))
        huge.points = [point] * 300000   # one object, serialised 300,000 times
        wide = self.trajectory(q0, 2.0, q0=q0)
        wide.points[1].positions = [0.0] * 1000000
        monitor = subprocess.Popen([sys.executable, "-c", GAP_MONITOR, self.topics["joint_states"]],
                                   stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        try:
            self.assertEqual(monitor.stdout.readline().strip(), "ready")
            outcomes = []
            for label, traj, fragment in (("300000 points", huge, "300000 points, more than the maximum"),
                                          ("1000000 values", wide, "1000000 positions for 6 joints")):
                started = time.monotonic()
                self.client.send_goal(FollowJointTrajectoryGoal(trajectory=traj))
                state, result = self.result()
                outcomes.append(f"{label}: status {state} after {time.monotonic() - started:.2f} s (wall, with this "
                                f"client's serialisation), result text {len(result.error_string)} chars")
                self.assertEqual(state, GoalStatus.REJECTED, result.error_string)
                self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
                self.assertIn(fragment, result.error_string)
                self.assertLess(len(result.error_string), 2000)
                self.assertLess(len(self.client.get_goal_status_text()), 2000)
            out, _ = monitor.communicate("done\n", timeout=WALL_TIMEOUT)
        finally:
            if monitor.poll() is None:
                monitor.kill()
        gaps = json.loads(out.strip().splitlines()[-1])
        record = (f"[goals] {'; '.join(outcomes)}; /joint_states during the rejections: {gaps['count']} messages, "
                  f"max arrival gap {gaps['max_wall_gap']:.3f} s (wall), max stamp gap {gaps['max_stamp_gap']:.3f} s")
        print(record, flush=True)
        rospy.loginfo(record)
        self.assertGreater(gaps["count"], 10)
        self.assertLess(gaps["max_wall_gap"], 5.0, record)   # generous: a loaded 2-core machine
        self.obs.wait_for_new_joint_states()
        self.assertLess(np.max(np.abs(self.obs.positions() - q0)), 1e-4, "a rejected goal moved the arm")
        state, _ = self.move_to(q0 + 0.05, 2.0)   # and the driver still takes a normal goal
        self.assertEqual(state, GoalStatus.SUCCEEDED)

    def test_streaming_command_replaces_the_goal_in_progress(self):
        q1 = self.over_tile((0, 0), 0.12)
        q2 = self.over_tile((0, 3), 0.12)
        self.send(q1, 3.0)
        self.wait_sim(1.0)
        command = JointTrajectory(joint_names=self.names)
        command.points.append(JointTrajectoryPoint(positions=list(q2), velocities=[0.0] * 6,
                                                   time_from_start=rospy.Duration(2.5)))
        self.command_pub.publish(command)
        state, result = self.result()
        self.assertEqual(state, GoalStatus.PREEMPTED)
        self.assertIn("command", result.error_string)
        wait_for(lambda: np.max(np.abs(self.obs.positions() - q2)) < 0.005 and not self.obs.status.moving,
                 what="the streamed target")
        # A bad command is refused with a status message and does not move the arm. The driver's
        # "not moving" flag has its own threshold; the check below is tighter, so first wait until
        # the arm has settled to it (two samples 0.2 s of sim time apart within 2e-5 rad).
        held = self.wait_settled(2e-5, 0.2)
        bad = JointTrajectory(joint_names=self.names)
        bad.points.append(JointTrajectoryPoint(positions=list(held[:-1]) + [9.0],
                                               time_from_start=rospy.Duration(1.0)))
        count = len(self.obs.command_status)
        self.command_pub.publish(bad)
        wait_for(lambda: len(self.obs.command_status) > count, what="the command status")
        self.assertIn("rejected", self.obs.command_status[-1].data)
        self.assertIn("wrist_3_joint", self.obs.command_status[-1].data)
        self.wait_sim(0.5)
        self.assertLess(np.max(np.abs(self.obs.positions() - held)), 1e-4)

    def test_trajectory_into_the_tank_ends_in_protective_stop_until_reset(self):
        above = self.over_tile((1, 2), 0.10)
        state, _ = self.move_to(above)
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        state, result = self.move_to(self.over_tile((1, 2), -0.05), 2.0)
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("tank", result.error_string)
        wait_for(lambda: self.obs.status.mode == RobotStatus.PROTECTIVE_STOP, what="PROTECTIVE_STOP")
        self.assertIn("camera_housing touched tank", self.obs.status.message)
        self.assert_at_rest()
        self.assert_goal_refused()
        response = self.reset()
        self.assertTrue(response.success, response.message)
        wait_for(lambda: self.obs.status.mode == RobotStatus.NORMAL, what="NORMAL after reset")
        state, result = self.move_to(above, 2.0)  # backing out
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.error_string)

    def test_estop_halts_and_refuses_until_released_and_reset(self):
        self.send_long_goal_and_wait_until_moving(self.over_tile((2, 3), 0.10))
        self.estop_pub.publish(Bool(data=True))
        state, result = self.result()
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("ESTOP", result.error_string)
        wait_for(lambda: self.obs.status.mode == RobotStatus.ESTOP, what="ESTOP")
        self.assert_at_rest()
        self.assert_goal_refused()
        response = self.reset()
        self.assertFalse(response.success)
        self.assertIn("still engaged", response.message)
        self.estop_pub.publish(Bool(data=False))
        wait_for(lambda: self.reset().success, what="reset after release")
        wait_for(lambda: self.obs.status.mode == RobotStatus.NORMAL, what="NORMAL after reset")

    def test_stop_service_halts_and_refuses_until_reset(self):
        self.send_long_goal_and_wait_until_moving(self.over_tile((2, 0), 0.15))
        self.assertTrue(self.stop().success)
        state, result = self.result()
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("stop service", result.error_string)
        self.assert_at_rest()
        self.assert_goal_refused()

    def test_range_finder_over_the_tank_floor_matches_geometry(self):
        state, _ = self.move_to(self.over_tile((0, 2), 0.25))
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.wait_sim(0.2)
        with self.obs.lock:
            reading = self.obs.ranges[-1]
        q = self.obs.positions()
        T = self.kin.frame_pose(q, reading.header.frame_id)
        tank = self.cell.tank_pose(True)
        normal = tank[:3, 2]
        expected = np.dot(tank[:3, 3] - T[:3, 3], normal) / np.dot(T[:3, 0], normal)
        self.assertLess(abs(reading.range - expected), 0.005, f"range {reading.range} vs geometry {expected}")
        self.assertEqual(reading.radiation_type, Range.INFRARED)

    def test_captured_images_have_the_advertised_format_and_differ_between_tiles(self):
        frames = []
        for tile in ((0, 1), (2, 2)):
            state, _ = self.move_to(self.over_tile(tile, 0.10))
            self.assertEqual(state, GoalStatus.SUCCEEDED)
            count = len(self.obs.images)
            response = self.capture()
            self.assertTrue(response.success, response.message)
            image, info = response.image, response.camera_info
            self.assertEqual((image.width, image.height, image.encoding), (640, 480, "rgb8"))
            self.assertEqual(image.step, 3 * 640)
            self.assertEqual(len(image.data), 640 * 480 * 3)
            self.assertEqual((info.width, info.height), (640, 480))
            self.assertAlmostEqual(info.K[2], 319.5)
            self.assertEqual(image.header.frame_id, info.header.frame_id)
            wait_for(lambda count=count: len(self.obs.images) > count, what="the image on its topic")
            frames.append(np.frombuffer(image.data, np.uint8).reshape(480, 640, 3).astype(float))
        self.assertGreater(np.abs(frames[0] - frames[1]).mean(), 20.0, "images of two tiles look alike")


if __name__ == "__main__":
    # `rostest --text` makes rosunit print instead of writing the JUnit file (and rostest then
    # reports success whatever happened); the workspace runner reads the file, so always write it.
    rostest.rosrun("arm_commander_pkg", "sim_driver", TestSimDriver, [a for a in sys.argv if a != "--text"])
