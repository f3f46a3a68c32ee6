#!/usr/bin/env python3
"""rostest node for task_server.test: the Task action server with the real simulation.

Drives the server through actionlib's ActionClient (goal handles, so each goal is followed by
its own id), checks feedback, results, rejections, cancel (the arm stops: joint velocities on
/joint_states below 1e-3 rad/s right after the CANCELLED result), the introspection topics and
services, the task status topic and the task_client CLI (exit codes, SIGINT -> cancel).
"""
import json
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time
import unittest

from arm_commander.workspace_venv import reexec_in_workspace_venv  # noqa: E402 - stdlib only

reexec_in_workspace_venv(__file__, "py_trees")  # py_trees, PyBullet, ... live in the workspace .venv

import actionlib  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from task_trees_pkg.msg import TaskAction, TaskGoal, TaskStatus  # noqa: E402

from task_trees.ros.status_msg import status_fields  # noqa: E402
from task_trees.views import tree_pictures  # noqa: E402

WAIT = 120.0
CLIENT = pathlib.Path(__file__).resolve().parents[1] / "nodes" / "task_client"
START_PAN_OFFSET = 2.5


def wait_for(predicate, timeout=WAIT, interval=0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return predicate()


class Goal:
    """One goal sent with actionlib.ActionClient: its transitions, feedback and result."""

    def __init__(self, client, name, parameters):
        self.feedback = []
        self.done = threading.Event()
        self.handle = client.send_goal(TaskGoal(name=name, parameters_json=parameters),
                                       transition_cb=self._on_transition, feedback_cb=self._on_feedback)

    def _on_transition(self, handle):
        if handle.get_comm_state() == actionlib.CommState.DONE:
            self.done.set()

    def _on_feedback(self, _handle, feedback):
        self.feedback.append(feedback)

    def wait(self, timeout=WAIT):
        assert self.done.wait(timeout), "no result in time"
        return self.handle.get_goal_status(), self.handle.get_result(), self.handle.get_goal_status_text()


class TestTaskServer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_task_server")
        cls.server = rospy.get_param("~server", "task")
        node = rospy.get_param("~node", "task_server")
        cls.tree_prefix = f"/{node}/tree"
        cls.snapshot_dir = rospy.get_param("~snapshot_dir")
        cls.client = actionlib.ActionClient(cls.server, TaskAction)
        assert cls.client.wait_for_server(rospy.Duration(WAIT)), f"no task server at {cls.server}"
        cls.status = []
        cls.joint_states = []
        cls.lock = threading.Lock()
        rospy.Subscriber("task_status", TaskStatus, lambda m: cls._append(cls.status, status_fields(m)))
        cls.joint_state_count = 0
        # queue_size: when this process falls behind, rospy drops the backlog instead of handing
        # out ever older messages (speed() should be about now).
        rospy.Subscriber("joint_states", JointState, cls._on_joint_state, queue_size=10)
        assert wait_for(lambda: cls.joint_states), "no joint states from the server's simulation"

    @classmethod
    def _on_joint_state(cls, msg):
        cls._append(cls.joint_states, msg)
        with cls.lock:
            cls.joint_state_count += 1

    @classmethod
    def _append(cls, store, item):
        with cls.lock:
            store.append(item)
            del store[:-500]

    def latest_joint_state(self):
        with self.lock:
            return self.joint_states[-1]

    def next_joint_state(self):
        """A joint state certainly measured after the call: the first one on a new subscription.

        Not "the next one the long-lived subscriber gets": under load that subscriber falls
        behind the 250 msg/s stream and its next message may be seconds old; a new connection
        starts at the messages published after it was made."""
        got = []
        done = threading.Event()

        def first(msg):
            if not got:
                got.append(msg)
                done.set()
        sub = rospy.Subscriber("joint_states", JointState, first, queue_size=1)
        try:
            assert done.wait(WAIT), "no joint state on a new subscription"
        finally:
            sub.unregister()
        return got[0]

    def speed(self):
        return max(abs(v) for v in self.latest_joint_state().velocity)

    # -- results ---------------------------------------------------------------------------
    def test_1_goal_reports_feedback_and_succeeds(self):
        goal = Goal(self.client, "MoveNamedPoseTask", '{"named_pose": "home"}')
        status, result, text = goal.wait()
        self.assertEqual(status, GoalStatus.SUCCEEDED, text)
        self.assertEqual(result.state, "SUCCEEDED")
        self.assertIn("WORKING", [f.state for f in goal.feedback])
        self.assertIn("move_to_named_pose", [f.running_behaviour for f in goal.feedback])
        goal_id = goal.handle.comm_state_machine.action_goal.goal_id.id
        self.assertTrue(wait_for(lambda: any(s["goal_id"] == goal_id and s["state"] == "SUCCEEDED"
                                             for s in list(self.status)), 10.0))
        # task_trees_pkg/TaskStatus: the task's name and a stamp with every report
        mine = [s for s in list(self.status) if s["goal_id"] == goal_id]
        self.assertTrue(all(s["name"] == "MoveNamedPoseTask" and s["stamp"] > 0 for s in mine), mine)

    def test_2_unknown_task_and_malformed_json_are_rejected_naming_the_problem(self):
        status, result, text = Goal(self.client, "FlyTask", "{}").wait()
        self.assertEqual(status, GoalStatus.REJECTED)
        self.assertEqual(result.state, "INVALID")
        self.assertIn("unknown task 'FlyTask'", result.result)
        self.assertIn("MoveNamedPoseTask", result.result)   # the known ones are listed
        status, result, text = Goal(self.client, "MoveNamedPoseTask", '{"named_pose": home}').wait()
        self.assertEqual(status, GoalStatus.REJECTED)
        self.assertEqual(result.state, "INVALID")
        self.assertIn("malformed parameters_json", result.result)
        self.assertIn("line 1 column 16", result.result)

    def test_2b_deep_huge_and_long_goals_are_rejected_naming_the_bound_then_a_task_runs(self):
        # Each used to stay PENDING forever (RecursionError / ValueError in the goal callback).
        cases = [("[" * 5000 + "]" * 5000, "nested 5000 levels deep"),
                 ('{"named_pose": "home", "n": ' + "9" * 5000 + "}", "an integer of 5000 digits"),
                 ('{"named_pose": "' + "x" * 70000 + '"}', "more than the maximum of 65536"),
                 ('{"n": NaN}', "NaN is not a JSON number")]
        for parameters, fragment in cases:
            started = time.monotonic()
            status, result, text = Goal(self.client, "MoveNamedPoseTask", parameters).wait(30.0)
            print(f"[goals] task goal {fragment!r}: {status} in {time.monotonic() - started:.2f} s", flush=True)
            self.assertEqual(status, GoalStatus.REJECTED, text)
            self.assertEqual(result.state, "INVALID")
            self.assertIn(fragment, result.result)
            self.assertLess(len(result.result), 2000)   # the echo is cut
        status, result, text = Goal(self.client, "T" * 300, "{}").wait(30.0)
        self.assertEqual(status, GoalStatus.REJECTED, text)
        self.assertIn("more than the maximum of 256", result.result)
        status, result, text = Goal(self.client, "MoveNamedPoseTask", '{"named_pose": "home"}').wait()
        self.assertEqual(status, GoalStatus.SUCCEEDED, text)

    def test_3_invalid_parameters_abort_the_goal_with_the_reason(self):
        status, result, text = Goal(self.client, "MoveNamedPoseTask", '{"named_pose": "nowhere"}').wait()
        self.assertEqual(status, GoalStatus.ABORTED, text)
        self.assertEqual(result.state, "INVALID")
        self.assertIn("unknown named pose 'nowhere'", result.result)

    def test_4_a_second_goal_is_refused_and_cancel_stops_the_arm(self):
        q = list(self.next_joint_state().position)
        target = list(q)
        target[0] += START_PAN_OFFSET
        first = Goal(self.client, "MoveJointTask", json.dumps({"joints": target}))
        self.assertTrue(wait_for(lambda: self.speed() > 0.1), "the arm did not start moving")
        status, result, text = Goal(self.client, "MoveNamedPoseTask", '{"named_pose": "home"}').wait()
        self.assertEqual(status, GoalStatus.REJECTED)
        self.assertEqual(result.state, "REFUSED")
        self.assertIn("is WORKING", result.result)
        self.assertFalse(first.done.is_set())            # the first goal is untouched
        self.assertEqual(first.handle.get_goal_status(), GoalStatus.ACTIVE)
        first.handle.cancel()
        status, result, text = first.wait()
        self.assertEqual(status, GoalStatus.PREEMPTED, text)
        self.assertEqual(result.state, "CANCELLED")
        after = self.next_joint_state()
        self.assertLess(max(abs(v) for v in after.velocity), 1e-3)
        self.assertGreater(abs(after.position[0] - target[0]), 0.1)   # stopped on the way

    # -- introspection ---------------------------------------------------------------------
    def test_5_introspection_topics_and_services(self):
        ascii_msgs, tip_msgs = [], []
        rospy.Subscriber(f"{self.tree_prefix}/ascii", String, lambda m: ascii_msgs.append(m.data))
        rospy.Subscriber(f"{self.tree_prefix}/tip", String, lambda m: tip_msgs.append(m.data))
        self.assertTrue(wait_for(lambda: ascii_msgs and tip_msgs, 20.0), "latched tree topics not received")
        self.assertIn("task_MoveNamedPoseTask", ascii_msgs[-1])
        # Nothing running: the idle leaf becomes the tip. The latched value may still be the tip of
        # the previous test's cancelled move until the next introspection update (2 Hz).
        self.assertTrue(wait_for(lambda: "idle" in tip_msgs[-1], 20.0), f"tip is not the idle leaf: {tip_msgs[-3:]}")
        for name, needle in (("dot", "digraph"), ("table", "DoMoveNamedPose")):
            rospy.wait_for_service(f"{self.tree_prefix}/{name}", 20.0)
            reply = rospy.ServiceProxy(f"{self.tree_prefix}/{name}", Trigger)()
            self.assertTrue(reply.success, reply.message)
            self.assertIn(needle, reply.message)
        reply = rospy.ServiceProxy(f"{self.tree_prefix}/snapshot", Trigger)()
        self.assertTrue(reply.success, reply.message)
        paths = json.loads(reply.message)
        for ext in ("dot", "png", "txt", "md"):
            self.assertTrue(os.path.getsize(paths[ext]) > 0, paths[ext])
            self.assertTrue(paths[ext].startswith(self.snapshot_dir))
        with open(paths["md"], encoding="utf-8") as f:
            self.assertIn("| Node Names | Behaviour Classes | Conditions | Parameters |", f.read())
        # task_server.launch's snapshot_max_width (2000 px): the whole tree as SVG, PNGs of parts
        # that fit, the index; every behaviour drawn in some part.
        self.assertTrue(os.path.getsize(paths["svg"]) > 0 and os.path.getsize(paths["html"]) > 0, paths)
        widths = [tree_pictures.png_size(p)[0] for p in paths.values() if p.endswith(".png")]
        self.assertTrue(widths and max(widths) <= 2000, widths)
        drawn = set()
        for key, path in paths.items():
            if key.startswith("part") and key.endswith(".svg"):
                drawn.update(tree_pictures.svg_texts(path))
        self.assertIn("task_MoveNamedPoseTask", drawn)

    # -- the CLI ---------------------------------------------------------------------------
    def _client(self, *args):
        return subprocess.Popen([sys.executable, str(CLIENT), *args, "--timeout", "120",
                                 "--connect-timeout", "120"], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)

    def test_6_cli_exit_codes_and_ctrl_c_cancels(self):
        proc = self._client("MoveNamedPoseTask", '{"named_pose": "home"}')
        out, _ = proc.communicate(timeout=WAIT)
        self.assertEqual(proc.returncode, 0, out)
        self.assertIn("result: SUCCEEDED", out)
        # Its output is a pipe, not a terminal: the progress as plain lines, no in-place rewriting.
        self.assertRegex(out, r"(?m)^MoveNamedPoseTask (SUBMITTED|WORKING)")
        self.assertNotIn("\r", out)
        self.assertNotIn("\x1b[K", out)
        proc = self._client("FlyTask")
        out, _ = proc.communicate(timeout=WAIT)
        self.assertEqual(proc.returncode, 2, out)
        self.assertIn("unknown task 'FlyTask'", out)
        proc = self._client("MoveNamedPoseTask", "{oops")
        out, _ = proc.communicate(timeout=WAIT)
        self.assertEqual(proc.returncode, 2, out)
        self.assertIn("malformed parameters JSON", out)
        # A joint state measured after the home move (the latest received may be older under load).
        target = list(self.next_joint_state().position)
        target[0] -= START_PAN_OFFSET
        proc = self._client("MoveJointTask", json.dumps({"joints": target}))
        moving = wait_for(lambda: self.speed() > 0.1 or proc.poll() is not None)
        if proc.poll() is not None:  # the task ended without moving: say why
            out, _ = proc.communicate(timeout=WAIT)
            self.fail(f"the task client exited ({proc.returncode}) before the arm moved:\n{out}")
        self.assertTrue(moving, "the arm did not start moving")
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=WAIT)
        self.assertEqual(proc.returncode, 130, out)
        self.assertIn("result: CANCELLED", out)
        after = self.next_joint_state()
        self.assertLess(max(abs(v) for v in after.velocity), 1e-3)


if __name__ == "__main__":
    # `rostest --text` makes rosunit print instead of writing the JUnit file (and rostest then
    # reports success whatever happened); the workspace runner reads the file, so always write it.
    rostest.rosrun("task_trees_pkg", "rostest_task_server", TestTaskServer, [a for a in sys.argv if a != "--text"])
