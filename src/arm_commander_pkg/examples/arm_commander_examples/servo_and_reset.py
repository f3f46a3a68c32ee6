#!/usr/bin/env python3
"""Servo the end-effector with twists, stop it, and reset the robot.

    python -m arm_commander_examples.servo_and_reset [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - servo_robot(twist, time=...) for a fixed time (blocking), checked by how far it went
    - servo_robot(..., wait=False) kept alive with servo_update (the deadman) and stopped by
      abort_move(wait=True)
    - reset_robot(): leave a protective stop (here: the robot is fine, so it just says so)
"""
from __future__ import annotations

import sys
import time

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from arm_commander_examples.common import ExampleFailed, Site, expect, expect_true, fmt, logger, run_example

S = GeneralCommanderStates
SPEED = 0.04    # m/s


class ServoAndResetExample:
    """Servo moves and a robot reset."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def run(self) -> None:
        arm_commander = self.arm_commander
        start = arm_commander.pose_in_frame_as_xyzrpy()
        # down for 1 s of robot time at 4 cm/s
        expect(arm_commander.servo_robot([0, 0, -SPEED, 0, 0, 0], time=1.0, wait=True), "servo down for 1 s")
        arm_commander.reset_state()
        here = arm_commander.pose_in_frame_as_xyzrpy()
        dz = here[2] - start[2]
        if not -2.0 * SPEED < dz < -0.25 * SPEED or abs(here[0] - start[0]) > 0.01 or abs(here[1] - start[1]) > 0.01:
            raise ExampleFailed(f"servo down: from {fmt(start)} to {fmt(here)} (expected about {-SPEED} m in z)")
        # up again, kept alive by servo_update until we stop it
        arm_commander.servo_robot([0, 0, SPEED, 0, 0, 0], wait=False, deadman_timeout=0.5)
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline and arm_commander.get_commander_state() is S.BUSY:
            arm_commander.servo_update([0, 0, SPEED, 0, 0, 0])
            time.sleep(0.1)
        expect_true(arm_commander.get_commander_state() is S.BUSY, "the servo runs while updated")
        expect_true(arm_commander.abort_move(wait=True, timeout=10.0), "abort_move(wait=True) stops the servo")
        logger.info("servo stopped: %s", arm_commander.get_latest_outcome())
        arm_commander.reset_state()
        up = arm_commander.pose_in_frame_as_xyzrpy()
        expect_true(up[2] > here[2] + 0.005, f"the servo went up: {fmt(here)} -> {fmt(up)}")
        ok, message = arm_commander.reset_robot()
        expect_true(ok, f"reset_robot(): {message}")
        logger.info("reset_robot: %s", message)
        expect(arm_commander.move_to_pose(self.site.start, wait=True), "a move after the reset")
        arm_commander.reset_state()


def main(argv=None) -> int:
    return run_example(ServoAndResetExample, argv)


if __name__ == "__main__":
    sys.exit(main())
