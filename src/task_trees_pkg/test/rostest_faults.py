#!/usr/bin/env python3
"""rostest node for faults.test: kill the sim driver, the commander and the task server in the
middle of a move, each in turn, with SIGKILL and with SIGTERM (6 cases), through their real PIDs
(the master's lookupNode + the node's getPid).

For each case it asserts, with generous bounds (NO_ANSWER_BOUND, not the ~1 s the system aims
at; the measured latencies are printed and written to ~report_file for the lead's note):

* the others report the death: the commander ends its move ABORTED naming the lost driver, the
  task server ends the task FAILED (its goal ABORTED) naming it; a Task client notices a dead task
  server (its action server connection goes);
* the arm stops: joint velocities fall below REST_VELOCITY (commander or task server killed: the
  driver stops the orphaned trajectory); the driver killed: no motion after its restart (the new
  sim world starts at its initial positions and stays there);
* roslaunch restarts the node (a new PID; respawn in launch/*.launch) and the next task SUCCEEDS
  without a restart of the other nodes (their PIDs are unchanged).
"""
import json
import os
import pathlib
import signal
import sys
import threading
import time
import unittest
import xmlrpc.client

from arm_commander.workspace_venv import reexec_in_workspace_venv  # noqa: E402 - stdlib only

reexec_in_workspace_venv(__file__, "py_trees")  # py_trees, PyBullet, ... live in the workspace .venv

import actionlib  # noqa: E402
import rosgraph  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from arm_commander_pkg.msg import MoveAction, MoveActionResult  # noqa: E402
from control_msgs.msg import FollowJointTrajectoryAction  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from task_trees_pkg.msg import TaskAction, TaskGoal, TaskStatus  # noqa: E402

from arm_commander.ros.action_util import action_server_connected  # noqa: E402
from task_trees.ros.status_msg import status_fields  # noqa: E402

NO_ANSWER_BOUND = 10.0     # wall s: "the others report it" (the aim is about 1 s; measured, not asserted)
RESTART_BOUND = 90.0       # wall s: the killed node is back (respawn_delay + its start-up)
STATUS_SETTLE = 1.0        # wall s: an actionlib status message (5 Hz) after the connections are up
TASK_BOUND = 120.0         # wall s: a task after the restart ends
REST_VELOCITY = 1e-3       # rad/s
PAN_SWING = 3.0            # rad: the long move that is interrupted
CALLER = "/rostest_faults"


def wait_for(predicate, timeout, interval=0.02):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    return predicate()


class Graph:
    """The master's view: node PIDs (lookupNode + getPid over XML-RPC, as rosnode info does)."""

    def __init__(self) -> None:
        self.master = xmlrpc.client.ServerProxy(rosgraph.get_master_uri())

    def pid(self, node: str):
        """The PID of `node` now, or None (not registered, or its XML-RPC server is gone)."""
        try:
            code, _, uri = self.master.lookupNode(CALLER, node)
            if code != 1:
                return None
            code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(CALLER)
            return int(pid) if code == 1 else None
        except (OSError, xmlrpc.client.Error):
            return None


    def linked(self, server: str, client: str, action: str) -> bool:
        """Whether `client` is connected to the action `action` of node `server` both ways (the
        server's bus info: the goal topic in from the client, the status topic out to it), as
        after a restart the client reconnects only when the master tells it."""
        try:
            code, _, uri = self.master.lookupNode(CALLER, server)
            code_client, _, client_uri = self.master.lookupNode(CALLER, client)
            if code != 1 or code_client != 1:
                return False
            code, _, info = xmlrpc.client.ServerProxy(uri).getBusInfo(CALLER)
        except (OSError, xmlrpc.client.Error):
            return False
        if code != 1:
            return False
        # getBusInfo names a subscriber connection's peer by its XML-RPC URI, a publisher's by name
        seen = {(c[2], c[4]) for c in info if c[1] in (client, client_uri) and (len(c) < 6 or c[5])}
        # all five topics: the client's actionlib counts the server as there only then (and
        # after a status message over them), see arm_commander.ros.action_util
        return all(("i", action + t) in seen for t in ("/goal", "/cancel")) and \
            all(("o", action + t) in seen for t in ("/status", "/result", "/feedback"))


class Recorder:
    """Everything the cases look at, stamped with the wall clock of its arrival."""

    def __init__(self, commander_ns: str) -> None:
        self.lock = threading.Lock()
        self.joint_states = []     # (wall, stamp, positions, velocities)
        self.task_status = []      # (wall, dict)
        self.move_results = []     # (wall, status, state, message)
        rospy.Subscriber("joint_states", JointState, self._on_joint_state, queue_size=20, tcp_nodelay=True)
        rospy.Subscriber("task_status", TaskStatus, self._on_status, queue_size=50)
        rospy.Subscriber(commander_ns + "/move/result", MoveActionResult, self._on_move_result, queue_size=20)

    def _keep(self, store, item, size=3000):
        with self.lock:
            store.append(item)
            del store[:-size]

    def _on_joint_state(self, msg):
        self._keep(self.joint_states, (time.monotonic(), msg.header.stamp.to_sec(), tuple(msg.position),
                                       tuple(msg.velocity)))

    def _on_status(self, msg):
        self._keep(self.task_status, (time.monotonic(), status_fields(msg)))

    def _on_move_result(self, msg):
        self._keep(self.move_results, (time.monotonic(), msg.status.status, msg.result.state, msg.result.message))

    def since(self, store, wall):
        with self.lock:
            return [item for item in store if item[0] >= wall]

    def latest_joint_state(self):
        with self.lock:
            return self.joint_states[-1] if self.joint_states else None

    def speed(self):
        js = self.latest_joint_state()
        return max(abs(v) for v in js[3]) if js and js[3] else float("inf")


class TaskCase:
    """One Task goal followed through its handle."""

    def __init__(self, client, name, parameters):
        self.done = threading.Event()
        self.done_wall = None
        self.handle = client.send_goal(TaskGoal(name=name, parameters_json=json.dumps(parameters)),
                                       transition_cb=self._on_transition)

    def _on_transition(self, handle):
        if handle.get_comm_state() == actionlib.CommState.DONE and not self.done.is_set():
            self.done_wall = time.monotonic()
            self.done.set()

    def outcome(self):
        result = self.handle.get_result()
        return self.handle.get_goal_status(), (result.state if result else ""), (result.result if result else "")


class TestFaults(unittest.TestCase):
    report = {}

    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_faults")
        cls.nodes = {"driver": rospy.get_param("~driver_node", "/sim_driver"),
                     "commander": rospy.get_param("~commander_node", "/commander"),
                     "task_server": rospy.get_param("~task_server_node", "/task_server")}
        cls.report_file = rospy.get_param("~report_file", "")
        cls.graph = Graph()
        cls.rec = Recorder(cls.nodes["commander"])
        cls.client = actionlib.ActionClient(rospy.get_param("~action", "task"), TaskAction)
        # only to see that the commander's and the driver's action servers are up (no goals)
        cls.servers = {
            "commander": actionlib.ActionClient(cls.nodes["commander"] + "/move", MoveAction),
            "driver": actionlib.ActionClient(rospy.get_param("~trajectory_action", "scaled_pos_joint_traj_controller/"
                                                             "follow_joint_trajectory"), FollowJointTrajectoryAction),
            "task_server": cls.client}
        assert wait_for(lambda: action_server_connected(cls.client), 180.0), "no task server"
        assert wait_for(cls.rec.latest_joint_state, 60.0), "no joint states"
        cls.started = time.monotonic()

    @classmethod
    def tearDownClass(cls):
        cls.report["wall_s"] = round(time.monotonic() - cls.started, 1)
        text = json.dumps(cls.report, indent=1, sort_keys=True)
        print("fault test report:\n" + text, flush=True)
        if cls.report_file:
            pathlib.Path(cls.report_file).write_text(text + "\n")

    # -- helpers ---------------------------------------------------------------------------
    def pids(self):
        return {key: self.graph.pid(name) for key, name in self.nodes.items()}

    def run_task(self, name, parameters, bound=TASK_BOUND):
        task = TaskCase(self.client, name, parameters)
        self.assertTrue(task.done.wait(bound), f"{name} {parameters}: no result within {bound:g} s")
        return task.outcome()

    def ready(self):
        """Every node up (a PID; the actions of driver, commander and task server connected, fresh
        joint states); the arm at rest. The PIDs."""
        pids = wait_for(lambda: (lambda p: p if all(p.values()) else None)(self.pids()), RESTART_BOUND, 0.2)
        self.assertTrue(pids, f"a node is not up: {self.pids()}")
        for key, client in self.servers.items():
            self.assertTrue(wait_for(lambda c=client: action_server_connected(c), RESTART_BOUND),
                            f"the action server of {self.nodes[key]} is not up")
        commander, task_server = self.nodes["commander"], self.nodes["task_server"]
        self.assertTrue(wait_for(lambda: self.graph.linked(commander, task_server, commander + "/move"),
                                 RESTART_BOUND), f"{task_server} is not connected to {commander}/move")
        time.sleep(STATUS_SETTLE)   # the server's next status message crosses the new connections
        self.assertTrue(wait_for(lambda: (lambda js: js and time.monotonic() - js[0] < 1.0)(
            self.rec.latest_joint_state()), RESTART_BOUND), "no fresh joint states")
        self.assertTrue(wait_for(lambda: self.rec.speed() < REST_VELOCITY, 30.0), "the arm is not at rest")
        return pids

    def start_long_move(self):
        """A long pan swing (a task); returns it once the arm is moving."""
        q = list(self.rec.latest_joint_state()[2])
        target = [None] * len(q)
        target[0] = q[0] - PAN_SWING if q[0] > 0 else q[0] + PAN_SWING
        task = TaskCase(self.client, "MoveJointTask", {"joints": target})
        moving = wait_for(lambda: self.rec.speed() > 0.05 or task.done.is_set(), 60.0)
        self.assertTrue(moving and not task.done.is_set(), f"the arm did not start moving: {task.outcome()}")
        time.sleep(0.3)
        self.assertFalse(task.done.is_set(), f"the move ended before the kill: {task.outcome()}")
        return task, target[0]

    def first_rest_after(self, wall):
        for w, _stamp, _q, v in self.rec.since(self.rec.joint_states, wall):
            if v and max(abs(x) for x in v) < REST_VELOCITY:
                return w
        return None

    def kill_case(self, key, sig):
        # long: one fault case read top to bottom: kill, what each other node reports, the restart.
        case = f"{key}_{signal.Signals(sig).name}"
        before = self.ready()
        task, target_pan = self.start_long_move()
        victim = before[key]
        t0 = time.monotonic()
        os.kill(victim, sig)
        entry = {"signal": signal.Signals(sig).name, "node": self.nodes[key]}
        rec = self.rec

        # --- the others report it (bounded generously; measured) ---
        if key != "task_server":
            self.assertTrue(task.done.wait(NO_ANSWER_BOUND + 5.0), f"{case}: the task goal got no result")
            status, state, text = task.outcome()
            entry["task_goal_s"] = round(task.done_wall - t0, 3)
            entry["task_state"], entry["task_text"] = state, text[:300]
            self.assertEqual(status, GoalStatus.ABORTED, f"{case}: {status} {state} {text}")
            self.assertEqual(state, "FAILED", f"{case}: {text}")
            # the status topic and the goal result travel on different connections: either may come first
            failed = wait_for(lambda: [w for w, s in rec.since(rec.task_status, t0) if s.get("state") == "FAILED"],
                              NO_ANSWER_BOUND)
            self.assertTrue(failed, f"{case}: no FAILED on the task status topic")
            entry["task_status_failed_s"] = round(failed[0] - t0, 3)
            self.assertLess(entry["task_goal_s"], NO_ANSWER_BOUND, f"{case}: the task failed too late: {entry}")
        else:
            lost = wait_for(lambda: not action_server_connected(self.client), NO_ANSWER_BOUND)
            self.assertTrue(lost, f"{case}: the client still sees a task server")
            entry["client_noticed_s"] = round(time.monotonic() - t0, 3)
            ended = wait_for(lambda: rec.since(rec.move_results, t0), NO_ANSWER_BOUND)
            self.assertTrue(ended, f"{case}: the commander did not end the orphaned move")
            entry["commander_move_end_s"] = round(ended[0][0] - t0, 3)
            entry["commander_message"] = ended[0][3][:300]
        if key == "driver":
            aborted = wait_for(lambda: [r for r in rec.since(rec.move_results, t0)], NO_ANSWER_BOUND)
            self.assertTrue(aborted, f"{case}: the commander's move got no result")
            w, status, state, message = aborted[0]
            entry["commander_abort_s"] = round(w - t0, 3)
            entry["commander_state"], entry["commander_message"] = state, message[:300]
            self.assertEqual(status, GoalStatus.ABORTED, f"{case}: {state} {message}")
            self.assertIn(state, ("ABORTED", "ERROR"), f"{case}: {message}")
        else:
            rest = wait_for(lambda: self.first_rest_after(t0), NO_ANSWER_BOUND)
            self.assertTrue(rest, f"{case}: the arm did not stop (speed {rec.speed():.3f} rad/s)")
            entry["arm_stopped_s"] = round(rest - t0, 3)
            q = rec.latest_joint_state()[2]
            self.assertGreater(abs(q[0] - target_pan), 0.1, f"{case}: the move was completed, not stopped")

        # --- the node comes back (new PID), the others were not restarted ---
        back = wait_for(lambda: (lambda p: p if p and p != victim else None)(self.graph.pid(self.nodes[key])),
                        RESTART_BOUND, 0.2)
        self.assertTrue(back, f"{case}: {self.nodes[key]} was not restarted within {RESTART_BOUND:g} s")
        entry["restarted_pid_s"] = round(time.monotonic() - t0, 3)
        after = self.ready()
        entry["ready_s"] = round(time.monotonic() - t0, 3)
        for other in self.nodes:
            if other != key:
                self.assertEqual(after[other], before[other], f"{case}: {other} was restarted too")
        if key == "driver":
            # the new sim world: the arm at its restart pose, and nothing moves it there after
            wall = time.monotonic()
            time.sleep(2.0)
            states = rec.since(rec.joint_states, wall)
            self.assertTrue(states, f"{case}: no joint states from the restarted driver")
            spread = max(max(abs(a - b) for a, b in zip(s[2], states[0][2], strict=True)) for s in states)
            self.assertLess(spread, 1e-3, f"{case}: the arm moved after the driver's restart")

        # --- the next task succeeds ---
        t1 = time.monotonic()
        status, state, text = self.run_task("MoveNamedPoseTask", {"named_pose": "home"})
        entry["next_task_s"] = round(time.monotonic() - t1, 3)
        self.assertEqual((status, state), (GoalStatus.SUCCEEDED, "SUCCEEDED"), f"{case}: next task: {text}")
        self.report[case] = entry
        print(f"fault case {case}: {json.dumps(entry)}", flush=True)

    # -- the six cases ---------------------------------------------------------------------
    def test_1_driver_sigkill(self):
        self.kill_case("driver", signal.SIGKILL)

    def test_2_driver_sigterm(self):
        self.kill_case("driver", signal.SIGTERM)

    def test_3_commander_sigkill(self):
        self.kill_case("commander", signal.SIGKILL)

    def test_4_commander_sigterm(self):
        self.kill_case("commander", signal.SIGTERM)

    def test_5_task_server_sigkill(self):
        self.kill_case("task_server", signal.SIGKILL)

    def test_6_task_server_sigterm(self):
        self.kill_case("task_server", signal.SIGTERM)


if __name__ == "__main__":
    rostest.rosrun("task_trees_pkg", "rostest_faults", TestFaults, sys.argv)
