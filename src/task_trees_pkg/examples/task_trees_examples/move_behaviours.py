#!/usr/bin/env python3
"""Every move behaviour of task_trees in one task of a subclassed task manager, with targets
from the task scene (published YAML format), constants and functions.

    python -m task_trees_examples.move_behaviours [--core inprocess|ros] [--robot ur10|panda]

The task MoveAllTask runs DoMoveNamedPose, DoMoveXYZRPY, DoMoveXYZ, DoRotate, DoMovePose,
DoMoveDisplaceXYZ, DoMoveMultiXYZ, DoMoveMultiPose, DoMoveXYZ in a scene object's frame,
DoServo and DoMoveJointPose; the example checks the task SUCCEEDED and the arm ended at the
scene's 'stow' pose.

Keywords are ours; the published ones are given in `# published:` comments (the tt-behaviours
part accepts them too).
"""
from __future__ import annotations

import sys

import py_trees
from py_trees.composites import Sequence

from arm_commander_examples.common import ExampleFailed, Site, max_joint_error
from task_trees.behaviours.move import (
    DoMoveDisplaceXYZ,
    DoMoveJointPose,
    DoMoveMultiPose,
    DoMoveMultiXYZ,
    DoMoveNamedPose,
    DoMovePose,
    DoMoveXYZ,
    DoMoveXYZRPY,
    DoRotate,
    DoServo,
)
from task_trees.manager.task import Task
from task_trees.manager.task_manager import TaskManager
from task_trees_examples.common import expect_task, load_task_scene, logger, run_manager_example


class MoveAllTask(Task):
    """The task that runs every move behaviour (its name is the class name)."""


# published: class MoveBehavioursManager(TaskTreesManager) (the tt-manager part's base class)
class MoveBehavioursManager(TaskManager):
    """A task manager subclass with one task branch using every move behaviour."""

    def __init__(self, arm_commander, site: Site, tick_rate_hz: float = 20.0) -> None:
        self.site = site
        self.the_scene = load_task_scene(site.robot)
        super().__init__("move_behaviours", tick_rate_hz=tick_rate_hz, arm_commander=arm_commander,
                         scene=self.the_scene)
        self.the_scene.apply_to_commander(arm_commander)   # published: self._define_links(self.the_scene)
        self.register_task("MoveAllTask", self.create_move_all_branch)   # published: self._add_task_branch(...)
        self.start()                                       # published: self._install_bt_and_spin(self.bt, ...)

    def create_move_all_branch(self) -> py_trees.behaviour.Behaviour:
        ac, site = self.arm_commander, self.site
        area_z = self.the_scene.objects["area_1"].xyz[2]
        above_area = [0.0, 0.0, site.start[2] - area_z]     # the start, in the frame of area_1
        return Sequence("move_all_branch", memory=True, children=[
            # published: named_pose='named_poses.ready'
            DoMoveNamedPose("to_ready", True, arm_commander=ac, named_pose="ready"),
            # published: target_xyz='positions.start', target_rpy='rotations.down'
            DoMoveXYZRPY("to_start", True, arm_commander=ac, position="start", rotation="down"),
            # published: target_xyz='positions.left', scene=... (None: the current values; the published
            # DoMoveXYZ is cartesian by default, ours planned: cartesian=True gives the published path)
            DoMoveXYZ("to_left", True, arm_commander=ac, position="left"),
            DoRotate("turn", True, arm_commander=ac, rotation="turned"),   # published: target_rpy=
            DoMovePose("back_to_start", True, arm_commander=ac, pose=site.pose()),   # published: target_pose=
            # published: dxyz=[0, 0, span / 2] and dxyz=lambda: [...]
            DoMoveDisplaceXYZ("up", True, arm_commander=ac, dz=site.span / 2),
            DoMoveDisplaceXYZ("down", True, arm_commander=ac, dz=lambda: -site.span / 2),
            # published: target_xyz_list=[...]
            DoMoveMultiXYZ("multi_xyz", True, arm_commander=ac, positions=["left", site.offset()]),
            # published: target_poses=[...]
            DoMoveMultiPose("multi_pose", True, arm_commander=ac, poses=[site.pose(1, 0, 0), site.pose()]),
            DoMoveXYZ("above_area", True, arm_commander=ac, position=above_area, reference_frame="area_1"),
            DoServo("servo_down", True, arm_commander=ac, twist=[0, 0, -0.03, 0, 0, 0], duration=0.5),
            # published: target_joint_pose=[...] (or a function); ours also takes a scene pose name
            DoMoveJointPose("to_stow", True, arm_commander=ac, joint_pose="stow"),
        ])


def move_behaviours_example(arm_commander, site: Site) -> None:
    """Build the manager, run MoveAllTask, check where the arm ended."""
    manager = MoveBehavioursManager(arm_commander, site)
    try:
        # published: task_manager.submit_task(the_task := MoveAllTask()); the_task.wait_for_completion()
        the_task = manager.submit_task(MoveAllTask())
        expect_task(the_task, "MoveAllTask")
        want = manager.the_scene.named_pose("stow")
        got = arm_commander.current_joint_positions_as_list()
        if max_joint_error(got, want) > 0.01:
            raise ExampleFailed(f"after MoveAllTask the arm is at {got}, expected stow {want}")
        logger.info("MoveAllTask ended at stow")
    finally:
        manager.shutdown()
        arm_commander.reset_world()


def main(argv=None) -> int:
    return run_manager_example(move_behaviours_example, argv, __doc__.strip().splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
