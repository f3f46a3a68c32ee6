#!/usr/bin/env python3
"""rostest node for action_util.test: guarded_goal / guarded_cancel / guarded_service with a
real actionlib ActionServer and ActionClient and a real rospy service, in this one process.

Goal callbacks that raise (before and after accepting), a goal with a too-long string, a goal a
cancel reaches while it is still PENDING and whose thread then fails, and a failing service:
each gets its answer (REJECTED / ABORTED / RECALLED-or-REJECTED, success=false) with the reason,
within a generous bound; none stays PENDING, ACTIVE or RECALLING.
"""
import os
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import actionlib  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from arm_commander_pkg.msg import MoveAction, MoveGoal, MoveResult  # noqa: E402
from std_srvs.srv import Trigger, TriggerResponse  # noqa: E402

from arm_commander.ros.action_util import fail_goal, guarded_cancel, guarded_goal, guarded_service  # noqa: E402

WAIT = 30.0


def error_result(reason):
    return MoveResult(state="ERROR", error_code=MoveResult.INTERNAL, message=reason)


class Server:
    """A Move action whose goal callback does what the goal's description says."""

    def __init__(self):
        self.pending = {}
        self.server = actionlib.ActionServer("guarded_move", MoveAction, self.on_goal, self.on_cancel,
                                             auto_start=False)
        self.server.start()
        self.service = rospy.Service("guarded_trigger", Trigger, self.on_trigger)

    @guarded_goal("test move", result_of=error_result)
    def on_goal(self, handle):
        what = handle.get_goal().description
        if what == "raise":
            raise RecursionError("maximum recursion depth exceeded " + "x" * 100000)
        if what == "accept-then-raise":
            handle.set_accepted("running")
            raise ValueError("failed after the accept")
        if what == "pending-then-fail":   # left PENDING for a later thread (as the sim driver does)
            self.pending[handle.get_goal_id().id] = handle
            return
        handle.set_accepted("running")
        handle.set_succeeded(MoveResult(state="SUCCEEDED"), "done")

    @guarded_cancel("test move")
    def on_cancel(self, handle):
        handle = self.pending.pop(handle.get_goal_id().id, None)
        if handle is not None:  # the goal's "thread" fails after the cancel: RECALLING must end
            threading.Thread(target=lambda: fail_goal(handle, "test move", KeyError("lost"), error_result)).start()
        raise RuntimeError("cancel callback failure (logged, not raised into actionlib)")

    @guarded_service(TriggerResponse, "test trigger")
    def on_trigger(self, _request):
        raise ZeroDivisionError("division by zero")


class TestActionUtil(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_action_util")
        cls.server = Server()
        cls.client = actionlib.ActionClient("guarded_move", MoveAction)
        assert cls.client.wait_for_server(rospy.Duration(WAIT)), "no action server"

    def send(self, goal):
        done = threading.Event()

        def transition(handle):
            if handle.get_comm_state() == actionlib.CommState.DONE:
                done.set()
        started = time.monotonic()
        handle = self.client.send_goal(goal, transition_cb=transition)
        return handle, done, started

    def finish(self, handle, done, started, label):
        self.assertTrue(done.wait(WAIT), f"{label}: no result within {WAIT} s")
        print(f"[goals] {label}: status {handle.get_goal_status()} after {time.monotonic() - started:.3f} s",
              flush=True)
        return handle.get_goal_status(), handle.get_result(), handle.get_goal_status_text()

    def test_a_raising_goal_callback_rejects_the_goal_with_the_reason(self):
        status, result, text = self.finish(*self.send(MoveGoal(description="raise")), "raise")
        self.assertEqual(status, GoalStatus.REJECTED)
        self.assertIn("test move: goal callback failed: RecursionError: maximum recursion", text)
        self.assertEqual(result.state, "ERROR")
        self.assertEqual(result.error_code, MoveResult.INTERNAL)
        self.assertLess(len(result.message), 1100)   # the 100,000-character text is cut

    def test_a_goal_callback_raising_after_the_accept_aborts_the_goal(self):
        status, result, text = self.finish(*self.send(MoveGoal(description="accept-then-raise")), "accept-raise")
        self.assertEqual(status, GoalStatus.ABORTED)
        self.assertIn("ValueError: failed after the accept", result.message)

    def test_a_too_long_string_is_rejected_before_the_callback(self):
        status, result, text = self.finish(*self.send(MoveGoal(named_pose="p" * 5000, description="ok")), "long")
        self.assertEqual(status, GoalStatus.REJECTED)
        self.assertIn("named_pose: a string of 5000 characters, more than the maximum of 4096", text)

    def test_a_cancelled_pending_goal_whose_thread_fails_does_not_stay_recalling(self):
        handle, done, started = self.send(MoveGoal(description="pending-then-fail"))
        deadline = time.monotonic() + WAIT
        # the server's PENDING status (the comm state; get_goal_status() reads PENDING before any
        # status arrived): a cancel sent earlier could reach the server first and RECALL the goal
        while handle.get_comm_state() != actionlib.CommState.PENDING and time.monotonic() < deadline:
            time.sleep(0.01)
        handle.cancel()
        status, result, text = self.finish(handle, done, started, "cancel while pending")
        self.assertEqual(status, GoalStatus.REJECTED, text)
        self.assertIn("KeyError", text)

    def test_a_normal_goal_still_succeeds(self):
        status, _, text = self.finish(*self.send(MoveGoal(description="ok")), "normal")
        self.assertEqual(status, GoalStatus.SUCCEEDED, text)

    def test_a_raising_service_answers_success_false_with_the_reason(self):
        rospy.wait_for_service("guarded_trigger", timeout=WAIT)
        answer = rospy.ServiceProxy("guarded_trigger", Trigger)()
        self.assertFalse(answer.success)
        self.assertIn("test trigger failed: ZeroDivisionError: division by zero", answer.message)


if __name__ == "__main__":
    rostest.rosrun("arm_commander_pkg", "rostest_action_util", TestActionUtil, [a for a in sys.argv if a != "--text"])
