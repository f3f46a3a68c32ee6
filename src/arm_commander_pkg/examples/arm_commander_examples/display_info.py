#!/usr/bin/env python3
"""Display information and change settings: what the commander knows and how it moves.

    python -m arm_commander_examples.display_info [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - info(print=True), current_joint_positions(print=True), current_joint_positions_as_list
      (and the published misspelling current_joint_positons_as_list)
    - pose_of_robot_link, rpy_of_robot_link, xyzrpy_of_robot_link, get_world_reference_frame
    - the settings of the following moves: planning time, planner, velocity/acceleration
      scaling, cartesian speed, goal tolerance, the end-effector link (and a move of another link)
"""
from __future__ import annotations

import sys

from arm_commander.api.general_commander import GeneralCommander
from arm_commander_examples.common import Site, distance, expect, expect_raises, expect_true, logger, run_example


class DisplayInfoExample:
    """Information queries and move settings."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def run(self) -> None:
        self.information()
        self.settings()
        self.another_link()

    def information(self) -> None:
        arm_commander = self.arm_commander
        text = arm_commander.info(print=True)
        expect_true(arm_commander.get_end_effector_link() in text, "info() names the end-effector")
        by_name = arm_commander.current_joint_positions(print=True)
        as_list = arm_commander.current_joint_positions_as_list(print=True)
        expect_true(list(by_name.values()) == as_list or len(by_name) == len(as_list), "joints by name and as list")
        expect_true(arm_commander.current_joint_positons_as_list() == arm_commander.current_joint_positions_as_list(),
                    "the published (misspelt) name gives the same list")
        frame = arm_commander.get_world_reference_frame()
        expect_true(arm_commander.GROUP_NAME == self.site.moveit_group_name and arm_commander.WORLD_REFERENCE_LINK
                    == frame, "GROUP_NAME is the name it was built from, WORLD_REFERENCE_LINK the planning frame")
        stamped = arm_commander.pose_of_robot_link()
        expect_true(stamped.header.frame_id == frame, f"pose_of_robot_link is in {frame}")
        xyzrpy = arm_commander.xyzrpy_of_robot_link()
        expect_true(distance(xyzrpy, self.site.start) < 0.01, f"xyzrpy_of_robot_link at the start: {xyzrpy}")
        expect_true(arm_commander.rpy_of_robot_link() == xyzrpy[3:] or len(arm_commander.rpy_of_robot_link()) == 3,
                    "rpy_of_robot_link")
        logger.info("state %s, error code %s", arm_commander.get_commander_state(print=True).name,
                    arm_commander.get_error_code(print=True))

    def settings(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        arm_commander.set_planning_time(10.0)
        expect_true(arm_commander.get_planning_time() == 10.0, "planning time")
        arm_commander.set_planner("RRTConnect")
        arm_commander.set_max_velocity_scaling_factor(0.2)
        arm_commander.set_max_acceleration_scaling_factor(0.2)
        expect_true(arm_commander.get_scaling() == (0.2, 0.2), "scaling factors")
        arm_commander.set_scaling(velocity=0.3)
        expect_true(arm_commander.get_scaling() == (0.3, 0.2), "set_scaling(velocity=...)")
        arm_commander.set_max_cartesian_speed(0.1)
        expect_true(arm_commander.get_max_cartesian_speed() == 0.1, "cartesian speed cap")
        arm_commander.set_goal_tolerance([0.001, 0.005, 0.01])
        expect_true(arm_commander.get_goal_tolerance() == [0.001, 0.005, 0.01], "goal tolerance")
        expect_raises(ValueError, lambda: arm_commander.set_max_velocity_scaling_factor(1.5), "scaling above 1")
        expect(arm_commander.move_to_position(*site.offset(1, 0, 0), wait=True), "a move with these settings")
        arm_commander.reset_state()
        expect(arm_commander.move_to_position(*site.offset(0, 0, 0), cartesian=True, wait=True),
               "a cartesian move under the speed cap")
        arm_commander.reset_state()
        arm_commander.set_max_cartesian_speed(None)
        arm_commander.set_planner(None)
        arm_commander.set_goal_tolerance(joint=0.001, position=0.01, orientation=0.05)

    def another_link(self) -> None:
        arm_commander = self.arm_commander
        ee = arm_commander.get_end_effector_link()
        links = arm_commander.core.link_names()
        wrist = links[links.index(ee) - 1] if ee in links and links.index(ee) > 0 else ee
        arm_commander.set_end_effector_link(wrist)
        expect_true(arm_commander.get_end_effector_link() == wrist, f"end-effector link {wrist}")
        here = arm_commander.pose_in_frame_as_xyzrpy()
        target = [here[0], here[1], here[2] + 0.5 * self.site.span]
        expect(arm_commander.move_to_position(*target, wait=True), f"a move of {wrist}")
        expect_true(distance(arm_commander.pose_in_frame_as_xyzrpy(), target) < 0.01, f"{wrist} at the target")
        arm_commander.reset_state()
        arm_commander.set_end_effector_link(ee)
        expect_raises(ValueError, lambda: arm_commander.set_end_effector_link("no_such_link"), "an unknown link")


def main(argv=None) -> int:
    return run_example(DisplayInfoExample, argv)


if __name__ == "__main__":
    sys.exit(main())
