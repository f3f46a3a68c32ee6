#!/usr/bin/env python3
"""Follow a moving frame, descend in it, and switch the end-effector.

    python -m arm_commander_examples.moving_target [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - add_custom_transform(..., velocity=...): a frame that moves at a constant velocity (as an
      object on a belt would, re-stamped by each detection)
    - track_pose(pose, frame, wait=True): servo onto a pose in the moving frame until converged;
      get_tracking_feedback() (converged, errors, target speed)
    - track_update(pose): a new relative target while tracking (2 cm lower, as a descent onto
      the object), wait_for_tracking_converged(timeout), stop_tracking() (SUCCEEDED once converged)
    - list_end_effector_commands(), set_end_effector(command, state), get_end_effector_state(),
      get_end_effector_result(): the robot config's named end-effector commands (a suction cup
      switched by a digital output); a robot without them refuses the call, naming what it has
"""
from __future__ import annotations

import sys

from arm_commander.api.general_commander import GeneralCommander
from arm_commander_examples.common import Site, expect, expect_raises, expect_true, fmt, logger, run_example

FRAME = "moving_target"
SPEED = 0.03          # m/s along x of the planning frame
LEAD = 0.05           # m: the frame starts this far behind the start pose
DESCENT = 0.02        # m


class MovingTargetExample:
    """Tracking a moving frame and the end-effector commands."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def run(self) -> None:
        self.follow()
        self.end_effector()

    def follow(self) -> None:
        arm_commander = self.arm_commander
        x, y, z = self.site.start[:3]
        arm_commander.add_custom_transform(FRAME, [x - LEAD, y, z], [0.0, 0.0, 0.0],
                                           velocity=[SPEED, 0.0, 0.0, 0.0, 0.0, 0.0])
        try:
            target = [0.0, 0.0, 0.0] + list(self.site.start[3:])   # the start orientation, on the frame
            outcome = arm_commander.track_pose(target, FRAME, position_tolerance=0.005, stale_after=30.0,
                                               timeout=30.0, wait=True)
            feedback = arm_commander.get_tracking_feedback()
            expect_true(feedback is not None and feedback.ever_converged,
                        f"track_pose converged on the moving frame: {outcome}, {feedback}")
            logger.info("converged: %.1f mm off, target at %.3f m/s", feedback.position_error * 1000,
                        feedback.target_speed)
            arm_commander.track_update([0.0, 0.0, -DESCENT] + list(self.site.start[3:]))
            expect_true(arm_commander.wait_for_tracking_converged(30.0), "converged again 2 cm lower")
            frame = arm_commander.pose_in_frame_as_xyzrpy(reference_frame=FRAME)
            expect_true(abs(frame[2] + DESCENT) < 0.01, f"2 cm below the frame's origin: {fmt(frame)}")
            expect_true(arm_commander.stop_tracking(wait=True), "stop_tracking() ends the tracking move")
            expect(arm_commander.get_latest_outcome(), "the tracking move, stopped after convergence")
            arm_commander.reset_state()
        finally:
            arm_commander.abort_move(wait=True)
            arm_commander.remove_custom_transform(FRAME)

    def end_effector(self) -> None:
        arm_commander = self.arm_commander
        commands = arm_commander.list_end_effector_commands()
        logger.info("end-effector commands: %s", commands or "none in this robot config")
        if "suction" not in commands:
            expect_raises(ValueError, lambda: arm_commander.set_end_effector("suction", "on"),
                          "a robot without a suction command refuses it")
            expect_raises(ValueError, lambda: arm_commander.get_end_effector_state("suction"),
                          "and has no state to read")
            expect_true(arm_commander.get_end_effector_result()[0], "nothing was switched")
            return
        expect_true(arm_commander.set_end_effector("suction", "on"), "suction on")
        state = arm_commander.get_end_effector_state("suction")
        expect_true(state.state == "on", f"the I/O shows suction on: {state}")
        expect_true(arm_commander.set_end_effector("suction", "off"), "suction off")
        logger.info("suction off: %s", arm_commander.get_end_effector_result())


def main(argv=None) -> int:
    return run_example(MovingTargetExample, argv)


if __name__ == "__main__":
    sys.exit(main())
