#!/usr/bin/env python3
"""Liveness faults with real nodes (run by commander_liveness.test: the commander node from
launch/commander.launch, sim time at 4x real time; this module starts, SIGKILLs and restarts
the sim driver itself).

1. An orphaned trajectory: a client process sends a slow FollowJointTrajectory goal straight to
   the driver and is SIGKILLed mid-motion: the arm brakes to rest short of the target and the
   goal is ABORTED naming the owner (the driver's orphan watchdog).
2. The driver SIGKILLed mid-move: the commander's move goal ends ABORTED naming the driver, the
   commander's ~status says ERROR.
3. The driver restarted (its /clock back at 0): the commander says READY again and a move sent
   right away succeeds (no refusal until the new clock passes the old one).

Measured latencies are printed (LATENCY lines) and written to $LIVENESS_REPORT if set; no
assertion is about how fast (the bounds are generous).
"""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import actionlib  # noqa: E402
import rospy  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from arm_commander_pkg.msg import MoveAction, MoveGoal  # noqa: E402
from control_msgs.msg import FollowJointTrajectoryActionResult  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

WALL = 60.0
NS = "/commander"
ACTION = "/scaled_pos_joint_traj_controller/follow_joint_trajectory"
LATENCIES = {}


def record(name, seconds):
    LATENCIES[name] = seconds
    line = f"LATENCY {name}: {seconds:.3f} s"
    print(line, flush=True)
    path = os.environ.get("LIVENESS_REPORT")
    if path:
        with open(path, "a") as f:
            f.write(line + "\n")


class Joints:
    def __init__(self):
        self.lock = threading.Lock()
        self.latest = None
        self.wall = 0.0
        rospy.Subscriber("/joint_states", JointState, self._cb, queue_size=10)

    def _cb(self, msg):
        with self.lock:
            self.latest, self.wall = msg, time.monotonic()

    def get(self):
        with self.lock:
            return self.latest

    def wait(self, predicate, timeout=WALL):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            m = self.get()
            if m is not None and predicate(m):
                return m
            time.sleep(0.01)
        return None


def speed(m):
    return float(np.max(np.abs(m.velocity))) if m.velocity else 0.0


class Status:
    def __init__(self):
        self.value = ""
        rospy.Subscriber(f"{NS}/status", String, self._cb, queue_size=10)

    def _cb(self, msg):
        self.value = msg.data

    def wait(self, prefix, timeout=WALL):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.value.startswith(prefix):
                return True
            time.sleep(0.02)
        return False


def start_driver():
    return subprocess.Popen(["rosrun", "arm_commander_pkg", "sim_driver", "__name:=sim_driver"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def kill(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=WALL)


@pytest.fixture(scope="module")
def world():
    joints, status = Joints(), Status()
    procs = {"driver": start_driver()}
    yield joints, status, procs
    for p in procs.values():
        if p.poll() is None:
            kill(p)


def wait_ready(joints, status, timeout=120.0):
    assert joints.wait(lambda m: True, timeout) is not None, "no joint states from the sim driver"
    assert status.wait("READY", timeout), f"commander status: {status.value!r}"


CLIENT = textwrap.dedent("""
    import sys, rospy, actionlib
    from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectoryPoint
    rospy.init_node("orphan_client")
    js = rospy.wait_for_message("/joint_states", JointState, timeout=60)
    client = actionlib.ActionClient(sys.argv[1], FollowJointTrajectoryAction)
    client.wait_for_server(rospy.Duration(60))
    goal = FollowJointTrajectoryGoal()
    goal.trajectory.joint_names = list(js.name)
    q0 = list(js.position)
    q1 = list(q0); q1[0] += 1.2
    point = lambda q, t: JointTrajectoryPoint(positions=q, velocities=[0.0] * 6, time_from_start=rospy.Duration(t))
    goal.trajectory.points = [point(q0, 0.0), point(q1, 12.0)]
    handle = client.send_goal(goal)
    print("GOAL", handle.comm_state_machine.action_goal.goal_id.id, flush=True)
    rospy.spin()
""")


def test_orphaned_trajectory_is_stopped_and_aborted(world):
    joints, status, procs = world
    wait_ready(joints, status)
    results = []
    sub = rospy.Subscriber(f"{ACTION}/result", FollowJointTrajectoryActionResult, results.append, queue_size=20)
    q_start = joints.get().position[0]
    client = subprocess.Popen([sys.executable, "-c", CLIENT, ACTION], stdout=subprocess.PIPE, text=True,
                              start_new_session=True)
    procs["client"] = client
    line = client.stdout.readline()
    assert line.startswith("GOAL"), line
    goal_id = line.split()[1]
    assert joints.wait(lambda m: speed(m) > 0.02) is not None, "the client's trajectory never moved the arm"
    kill(client)
    t_kill = time.monotonic()
    rest = joints.wait(lambda m: speed(m) < 1e-3, 20.0)
    assert rest is not None, "the arm did not stop after its owner was killed"
    record("orphan: client SIGKILL -> arm at rest", time.monotonic() - t_kill)
    deadline = time.monotonic() + 20.0
    ours = []
    while time.monotonic() < deadline and not ours:
        ours = [r for r in list(results) if r.status.goal_id.id == goal_id]
        time.sleep(0.01)
    assert ours, "no result for the orphaned goal"
    record("orphan: client SIGKILL -> goal result", time.monotonic() - t_kill)
    r = ours[0]
    assert r.status.status == GoalStatus.ABORTED and "/orphan_client" in r.status.text, r.status
    print("orphan result:", r.status.text, flush=True)
    # It stays stopped, short of the 1.2 rad target.
    time.sleep(1.0)
    now = joints.get()
    assert abs(now.position[0] - rest.position[0]) < 1e-3 and speed(now) < 1e-3
    assert abs(now.position[0] - q_start) < 1.1
    sub.unregister()


@pytest.fixture(scope="module")
def mover():
    client = actionlib.ActionClient(f"{NS}/move", MoveAction)
    assert client.wait_for_server(rospy.Duration(WALL))
    return client


def send_move(mover, joints, delta):
    q = list(joints.get().position)
    q[0] += delta
    done = threading.Event()
    handle = mover.send_goal(MoveGoal(kind=MoveGoal.JOINT, joint_positions=q),
                             transition_cb=lambda gh: gh.get_comm_state() == actionlib.CommState.DONE and done.set())
    return handle, done


def test_driver_killed_mid_move_aborts_the_move_naming_the_driver(world, mover):
    joints, status, procs = world
    wait_ready(joints, status)
    handle, done = send_move(mover, joints, -1.0)
    assert joints.wait(lambda m: speed(m) > 0.05) is not None, "the move never moved the arm"
    kill(procs["driver"])
    t_kill = time.monotonic()
    assert done.wait(WALL), "the move goal got no result after the driver died"
    latency = time.monotonic() - t_kill
    record("driver SIGKILL mid-move -> move result", latency)
    result = handle.get_result()
    assert handle.get_goal_status() == GoalStatus.ABORTED, (handle.get_goal_status(), result)
    assert "driver" in result.message and "/sim_driver" in result.message, result.message
    print("move result:", result.state, result.message, flush=True)
    assert latency < 10.0
    assert status.wait("ERROR", WALL), status.value
    record("driver SIGKILL -> commander status ERROR", time.monotonic() - t_kill)
    assert "/sim_driver" in status.value
    # A move now is refused (not queued) with the reason.
    handle2, done2 = send_move(mover, joints, 0.1)
    assert done2.wait(WALL)
    assert handle2.get_goal_status() in (GoalStatus.ABORTED, GoalStatus.REJECTED)
    assert "driver" in handle2.get_result().message, handle2.get_result().message


def test_after_a_driver_restart_the_next_move_succeeds_at_once(world, mover):
    joints, status, procs = world
    before = joints.get().header.stamp.to_sec()
    procs["driver"] = start_driver()
    t_start = time.monotonic()
    fresh = joints.wait(lambda m: m.header.stamp.to_sec() < before - 1.0, 120.0)
    assert fresh is not None, "no joint state of the restarted driver (clock from 0)"
    assert status.wait("READY", 120.0), status.value
    record("driver restart -> commander READY", time.monotonic() - t_start)
    t_send = time.monotonic()
    handle, done = send_move(mover, joints, 0.3)
    assert done.wait(WALL), "no result for the move after the restart"
    result = handle.get_result()
    assert handle.get_goal_status() == GoalStatus.SUCCEEDED, result.message
    record("move after the restart: sent -> SUCCEEDED", time.monotonic() - t_send)


if __name__ == "__main__":
    from rostest_commander_runner import run_pytest_node

    sys.exit(run_pytest_node(__file__, "rostest_commander_liveness", sys.argv[1:]))
