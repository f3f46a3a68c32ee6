#!/usr/bin/env python3
"""Every move behaviour of task_trees in one task of a TaskTreesManager subclass, written as the
published task_trees demos are: targets from the task scene (published YAML format, queried as
'named_poses.ready', 'positions.start', ...), constants, functions and compositional targets.

    python -m task_trees_examples.move_behaviours [--core inprocess|ros] [--robot ur10|panda]

The task MoveAllTask runs SimAttachObject, DoMoveNamedPose, DoMoveXYZRPY, DoMoveXYZ (a scene
position, and one merged from the scene and a function), DoRotate, DoMovePose,
DoMoveDisplaceXYZ (dxyz constant and function), DoMoveMultiXYZ, DoMoveMultiPose, DoMoveXYZ in a
scene object's frame, DoServo, DoMoveJointPose, SimDetachObject, with Print and PrintPose
tracing; the example checks the task SUCCEEDED, the arm ended at the scene's 'stow' pose and
the tool it carried was removed.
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
from task_trees.behaviours.utility import Print, PrintPose, SimAttachObject, SimDetachObject
from task_trees.task_trees_manager import BasicTask, TaskTreesManager
from task_trees_examples.common import expect_task, load_task_scene, logger, run_manager_example

TOOL = "the_tool"   # a small box at the end-effector, attached for the task, removed at its end


class MoveAllTask(BasicTask):
    """The task that runs every move behaviour."""


class MoveBehavioursManager(TaskTreesManager):
    """A task manager subclass with one task branch using every move behaviour."""

    def __init__(self, arm_commander, site: Site, spin_period_ms: int = 50) -> None:
        super().__init__(arm_commander)
        self.site = site
        self.the_scene = load_task_scene(site.robot)
        self._define_named_poses(self.the_scene)
        self._define_links(self.the_scene)
        here = arm_commander.pose_in_frame_as_xyzrpy()
        arm_commander.add_box_to_scene(TOOL, [0.03, 0.03, 0.03], here[:3], here[3:], rgba=[0.9, 0.6, 0.1, 1.0])
        self._add_task_branch(self.create_move_all_branch(), MoveAllTask)
        self._install_bt_and_spin(self.bt, spin_period_ms, startup_wait_sec=0.0)

    def create_move_all_branch(self) -> py_trees.behaviour.Behaviour:
        ac, site, scene = self.arm_commander, self.site, self.the_scene
        area_z = scene.query_config("area_1.link.xyz")[2]
        above_area = [0.0, 0.0, site.start[2] - area_z]     # the start, in the frame of area_1
        start_xy = lambda: [site.offset()[0], site.offset()[1], None]   # noqa: E731 - the published style
        return Sequence("move_all_branch", memory=True, children=[
            SimAttachObject("attach_tool", True, arm_commander=ac, object_name=TOOL),
            DoMoveNamedPose("to_ready", True, arm_commander=ac, scene=scene, named_pose="named_poses.ready"),
            DoMoveXYZRPY("to_start", True, arm_commander=ac, scene=scene, target_xyz="positions.start",
                         target_rpy="rotations.down"),
            PrintPose(ac, name="at_start"),
            DoMoveXYZ("to_left", True, arm_commander=ac, scene=scene, target_xyz="positions.left"),
            # merged: z from the scene, x and y from a function (the first item giving a value wins)
            DoMoveXYZ("to_high", True, arm_commander=ac, scene=scene, target_xyz=["positions.high", start_xy]),
            DoRotate("turn", True, arm_commander=ac, scene=scene, target_rpy="rotations.turned"),
            DoMovePose("back_to_start", True, arm_commander=ac, target_pose=site.pose()),
            DoMoveDisplaceXYZ("up", True, arm_commander=ac, dxyz=[0, 0, site.span / 2]),
            DoMoveDisplaceXYZ("down", True, arm_commander=ac, dxyz=lambda: [0, 0, -site.span / 2]),
            DoMoveMultiXYZ("multi_xyz", True, arm_commander=ac, scene=scene,
                           target_xyz_list=["positions.left", site.offset()]),
            DoMoveMultiPose("multi_pose", True, arm_commander=ac, target_poses=[site.pose(1, 0, 0), site.pose()]),
            DoMoveXYZ("above_area", True, arm_commander=ac, target_xyz=above_area, reference_frame="area_1"),
            DoServo("servo_down", True, arm_commander=ac, twist=[0, 0, -0.03, 0, 0, 0], duration=0.5),
            DoMoveJointPose("to_stow", True, arm_commander=ac,
                            target_joint_pose=scene.query_config("named_poses.stow")),
            SimDetachObject("detach_tool", True, arm_commander=ac, object_name=TOOL, to_remove=True),
            Print("every move behaviour ran", name="done"),
        ])


def move_behaviours_example(arm_commander, site: Site) -> None:
    """Build the manager, run MoveAllTask, check where the arm ended."""
    manager = MoveBehavioursManager(arm_commander, site)
    try:
        if not manager.submit_task(the_task := MoveAllTask()):
            raise ExampleFailed("the manager refused MoveAllTask")
        expect_task(the_task, "MoveAllTask")
        want = manager.the_scene.named_pose("stow")
        got = arm_commander.current_joint_positions_as_list()
        if max_joint_error(got, want) > 0.01:
            raise ExampleFailed(f"after MoveAllTask the arm is at {got}, expected stow {want}")
        if TOOL in arm_commander.list_object_names():
            raise ExampleFailed(f"SimDetachObject(to_remove=True) left {TOOL!r} in the scene")
        logger.info("MoveAllTask ended at stow")
    finally:
        manager.shutdown()
        arm_commander.reset_world()


def main(argv=None) -> int:
    return run_manager_example(move_behaviours_example, argv, __doc__.strip().splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
