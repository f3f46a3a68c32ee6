#!/usr/bin/env python3
"""Servoing through the ROS core with the sim at a high real-time factor (run by servo_fast.test).

The commander node switches the driver to its velocity controller (wall time: seconds of robot
time at 20x real time) and streams velocity commands answering joint states (their latency is wall time
too). A servo for 1 s of robot time must move the arm about as far as commanded, a servo kept
alive by twist updates must keep moving, and a velocity stream at 50 Hz of wall time (well within
the driver's velocity_command_timeout on a real robot) must hold the arm's velocity between its
commands (a command expiring in sim time, 0.1 s there, braked it between them; a duration counted
from before the switch left the arm where it was)."""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import pytest  # noqa: E402
import rospy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from arm_commander.api.published_names import ControllerState  # noqa: E402
from arm_commander.api.states import GeneralCommanderStates as S  # noqa: E402

WALL = 60.0                 # s: bound of every wait (never asserted on)
SPEED = 0.04                # m/s along z
START = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]


@pytest.fixture(scope="module")
def commander():
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.ros.client_core import RosCore

    core = RosCore("commander")
    try:
        gc = GeneralCommander(core, name="servo_fast")
        gc.set_scaling(1.0, 1.0)
        assert gc.wait_for_ready_to_move(WALL)
        assert gc.move_to_joint_pose(START, wait=True).state is S.SUCCEEDED
        gc.reset_state()
        yield gc
    finally:
        core.shutdown()


def test_a_timed_servo_moves_the_arm_as_far_as_commanded(commander):
    gc = commander
    start = gc.pose_in_frame_as_xyzrpy()
    outcome = gc.servo_robot([0.0, 0.0, -SPEED, 0.0, 0.0, 0.0], time=1.0, wait=True)
    assert outcome.state is S.SUCCEEDED, outcome
    gc.reset_state()
    here = gc.pose_in_frame_as_xyzrpy()
    dz = here[2] - start[2]
    # 1 s at 4 cm/s plus the ramps: about -0.04 m. More when the commander's joint states lag:
    # it ends the servo by their robot time, and at 20x 25 wall ms of lag are 0.5 s of robot
    # time (the bound of servo_and_reset.py, the example).
    assert -2.0 * SPEED < dz < -0.7 * SPEED, (start, here)
    assert abs(here[0] - start[0]) < 0.01 and abs(here[1] - start[1]) < 0.01, (start, here)


def test_a_servo_kept_alive_by_updates_keeps_moving(commander):
    gc = commander
    twist = [0.0, 0.0, SPEED / 4, 0.0, 0.0, 0.0]
    z_start = gc.pose_in_frame_as_xyzrpy()[2]
    outcome = gc.servo_robot(twist, wait=False, deadman_timeout=0.5)
    assert outcome.state is S.BUSY

    def update_while(condition, wall: float) -> None:
        deadline = time.monotonic() + wall
        while time.monotonic() < deadline and gc.get_commander_state() is S.BUSY and condition():
            gc.servo_update(twist)
            time.sleep(0.05)

    update_while(lambda: gc.pose_in_frame_as_xyzrpy()[2] < z_start + 0.002, WALL)   # until it moves
    t0, z0 = gc.core.robot_time(), gc.pose_in_frame_as_xyzrpy()[2]
    update_while(lambda: True, 0.5)          # 0.5 wall s: seconds of robot time
    t1, z1 = gc.core.robot_time(), gc.pose_in_frame_as_xyzrpy()[2]
    assert gc.get_commander_state() is S.BUSY, gc.get_latest_outcome()
    assert gc.abort_move(wait=True, timeout=WALL) is True
    gc.reset_state()
    # From its first motion on, up at 1 cm/s of robot time, at least half of it on average: the
    # commander's loop stalling for over 0.1 wall s (a loaded machine) lets the driver brake
    # between two of its commands; the 50 Hz stream test below holds the bound tighter.
    assert t1 > t0 and z1 - z0 > 0.5 * SPEED / 4 * (t1 - t0), (z1 - z0, t1 - t0)


def test_a_velocity_stream_at_50_hz_wall_holds_the_velocity_between_commands(commander):
    gc = commander
    joint, speed = 5, 0.1           # the last joint (wrist 3) at 0.1 rad/s
    controller_joints = rospy.get_param("joint_group_vel_controller/joints", None)
    name = (controller_joints or list(gc.core.joint_names()))[joint]
    samples = []                    # (stamp, position) of the joint

    def on_joint_state(msg):
        if name in msg.name:
            samples.append((msg.header.stamp.to_sec(), msg.position[list(msg.name).index(name)]))

    sub = rospy.Subscriber("joint_states", JointState, on_joint_state, queue_size=2000)
    pub = rospy.Publisher("joint_group_vel_controller/command", Float64MultiArray, queue_size=10, tcp_nodelay=True)
    command = [0.0] * len(controller_joints or gc.core.joint_names())
    command[joint] = speed
    assert gc.controller_select(ControllerState.SERVO)
    try:
        deadline = time.monotonic() + WALL
        while pub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        stamps = []
        for _ in range(30):         # 0.6 wall s: 10 s of robot time or more
            pub.publish(Float64MultiArray(data=command))
            stamps.append(gc.core.robot_time())
            time.sleep(0.02)
        t0, t1 = stamps[2], stamps[-1]      # past the ramp up (0.1 rad/s: within 2 commands)
    finally:
        pub.publish(Float64MultiArray(data=[0.0] * len(command)))
        time.sleep(0.2)
        assert gc.controller_select(ControllerState.TRAJECTORY)
        sub.unregister()
        pub.unregister()
    moved = [q for t, q in samples if t >= t1][0] - [q for t, q in samples if t >= t0][0]
    assert t1 > t0 and moved > 0.8 * speed * (t1 - t0), (moved, t1 - t0)


if __name__ == "__main__":
    from rostest_commander_runner import run_pytest_node

    sys.exit(run_pytest_node(__file__, "rostest_servo_fast", sys.argv[1:]))
