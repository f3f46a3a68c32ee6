#!/usr/bin/env python3
"""Multi moves: one straight-line path through several waypoints.

    python -m arm_commander_examples.multi_moves [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - move_to_multi_positions with a list of xyz waypoints, and with None components (a None
      keeps the value; here every waypoint keeps the start's x, so the published meaning, the
      start value, and ours before issue 11, the previous waypoint's, give the same path)
    - move_to_multi_poses with xyzrpy and xyzq waypoints (None is not accepted in poses)
    - checking the outcome with get_commander_state() and get_error_code()
"""
from __future__ import annotations

import sys

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.geometry import transforms as tf
from arm_commander_examples.common import ExampleFailed, Site, expect_at, logger, run_example

S = GeneralCommanderStates


class MultiMovesExample:
    """Waypoint paths of positions and of poses."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def _check(self, what: str) -> None:
        the_state = self.arm_commander.get_commander_state()
        if the_state is S.SUCCEEDED:
            logger.info("%s was successful", what)
        else:
            raise ExampleFailed(f"{what}: {the_state.name}, error {self.arm_commander.get_error_code()}: "
                                f"{self.arm_commander.get_latest_outcome()}")
        self.arm_commander.reset_state()

    def run(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        # a square in the y-z plane through the start
        xyz_list = [site.offset(0, 1, 0), site.offset(0, 1, 1), site.offset(0, 0, 1), site.offset(0, 0, 0)]
        arm_commander.move_to_multi_positions(xyz_list=xyz_list, wait=True)
        self._check("the first multi move")
        expect_at(arm_commander, xyz_list[-1], site.start[3:], "after the first multi move")
        # the same square with x left out: None keeps the start's x
        xyz_list = [[None, y, z] for _, y, z in xyz_list]
        arm_commander.move_to_multi_positions(xyz_list=xyz_list, wait=True)
        self._check("the second multi move (None components)")
        expect_at(arm_commander, site.start[:3], what="after the second multi move")
        # poses: xyzrpy and xyzq waypoints, the orientation turning on the way
        roll, pitch, yaw = site.start[3:]
        waypoints = [site.offset(1, 0, 0) + [roll, pitch, yaw + 0.3],
                     site.offset(1, 1, 0) + list(tf.rpy_to_quaternion([roll, pitch, yaw + 0.6])),
                     site.offset(0, 0, 0) + [roll, pitch, yaw]]
        arm_commander.move_to_multi_poses(waypoints_list=waypoints, wait=True)
        self._check("the multi pose move")
        expect_at(arm_commander, site.start[:3], site.start[3:], "after the multi pose move")


def main(argv=None) -> int:
    return run_example(MultiMovesExample, argv)


if __name__ == "__main__":
    sys.exit(main())
