#!/usr/bin/env python3
"""Servo the end-effector with twists, stop it, and reset the robot.

    python -m arm_commander_examples.servo_and_reset [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - servo_robot(twist, time=...) for a fixed time (blocking), checked by how far it went
    - servo_robot(..., wait=False) kept alive with servo_update (the deadman) and stopped by
      abort_move(wait=True)
    - reset_robot(): leave a protective stop (here: the robot is fine, so it just says so)
    - controller_select(ControllerState.SERVO / TRAJECTORY): the driver's running controller,
      seen through invoke_service(<controller manager>/list_controllers) on the ROS core (the
      in-process core has no ROS services: invoke_service says so)
"""
from __future__ import annotations

import sys
import time

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.published_names import ControllerState
from arm_commander.api.states import GeneralCommanderStates
from arm_commander_examples.common import (
    ExampleFailed,
    Site,
    expect,
    expect_raises,
    expect_true,
    fmt,
    logger,
    run_example,
)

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
        self.controllers()

    def controllers(self) -> None:
        """controller_select switches the driver's running controller; on the ROS core the
        controller manager's list (invoke_service) shows it."""
        arm_commander = self.arm_commander
        expect_true(arm_commander.controller_select(ControllerState.SERVO), "controller_select(SERVO)")
        servo_running = self._running_controllers()
        expect_true(arm_commander.controller_select(ControllerState.TRAJECTORY), "controller_select(TRAJECTORY)")
        trajectory_running = self._running_controllers()
        if servo_running is not None and (servo_running == trajectory_running or not trajectory_running):
            raise ExampleFailed(f"controller_select: running {sorted(servo_running)} after SERVO, "
                                f"{sorted(trajectory_running or [])} after TRAJECTORY")
        logger.info("controllers running after SERVO: %s, after TRAJECTORY: %s", servo_running, trajectory_running)
        expect(arm_commander.move_displacement(dz=self.site.span / 2, wait=True), "a move after controller_select")
        arm_commander.reset_state()

    def _running_controllers(self):
        """The names of the running controllers (ROS core), None on the in-process core."""
        from controller_manager_msgs.srv import ListControllers

        service = f"{self.site.controller_manager}/list_controllers"
        if type(self.arm_commander.core).__name__ == "InProcessCore":
            expect_raises(RuntimeError, lambda: self.arm_commander.invoke_service(service, ListControllers),
                          "invoke_service on the in-process core")
            return None
        response = self.arm_commander.invoke_service(service, ListControllers)
        return {c.name for c in response.controller if c.state == "running"}


def main(argv=None) -> int:
    return run_example(ServoAndResetExample, argv)


if __name__ == "__main__":
    sys.exit(main())
