#!/usr/bin/env python3
"""The example programs over the ROS core (run by examples_ros.test: arm.launch for the UR10 with
the examples' cell). Each run_all exits 0 only when every example did what it should; the wall
time of each example is printed (no assertion on it). Every arm_commander example (servo_and_reset
calls invoke_service on the controller manager here); of the task_trees examples the published
programs (priority branches, the e-stop guard): move_behaviours and our TaskManager version run
on the in-process core only (test_tt_examples.py)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

ARGS = ["--core", "ros", "--robot", "ur10", "--velocity-scaling", "0.5", "--ready-timeout", "120"]


def test_every_arm_commander_example_on_the_ros_core():
    import rospy

    from arm_commander_examples.run_all import main

    only = str(rospy.get_param("~only", "") or "").split()   # examples_ros.test's arg "only"
    assert main(ARGS + (["--only", *only] if only else [])) == 0


def test_every_task_trees_example_on_the_ros_core():
    from task_trees_examples.run_all import main
    assert main(ARGS + ["--only", "priority_manager_published", "guarded_manager"]) == 0


if __name__ == "__main__":
    from rostest_commander_runner import run_pytest_node

    sys.exit(run_pytest_node(__file__, "rostest_examples", sys.argv[1:]))
