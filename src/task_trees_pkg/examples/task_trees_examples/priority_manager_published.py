#!/usr/bin/env python3
"""priority_manager.py written the published way: a TaskTreesManager subclass with
`_set_initialize_branch`, `_add_priority_branch`, `_add_task_branch(branch, TaskClass)` and
`_install_bt_and_spin`, tasks as BasicTask subclasses, behaviours with the published keywords
(named_pose='named_poses.stow', dxyz=[...], target_xyz=..., scene=...) and a priority branch that
is one conditional commander behaviour, as the published demos write it.

    python -m task_trees_examples.priority_manager_published [--core inprocess|ros] [--robot ur10|panda]

Checks as priority_manager.py.
"""
from __future__ import annotations

import sys
import time

from py_trees.composites import Sequence

from arm_commander_examples.common import ExampleFailed, Site, expect_at, max_joint_error
from task_trees.behaviours.move import DoMoveDisplaceXYZ, DoMoveNamedPose, DoMoveXYZ
from task_trees.task_trees_manager import BasicTask, TaskTreesManager
from task_trees_examples.common import TASK_TIMEOUT, expect_task, load_task_scene, logger, run_manager_example


class MoveRectTask(BasicTask):
    def __init__(self):
        super().__init__()


class MoveToTask(BasicTask):
    def __init__(self, xyz):
        super().__init__(list(xyz))   # the published BasicTask(param)


class PublishedPriorityManager(TaskTreesManager):
    def __init__(self, arm_commander, site: Site, spin_period_ms: int = 50):
        super().__init__(arm_commander)
        self.site = site
        self.the_scene = load_task_scene(site.robot)
        self.stow_requested = False
        self._set_initialize_branch(DoMoveXYZ("init_to_start", True, arm_commander=self.arm_commander,
                                              scene=self.the_scene, target_xyz="positions.start"))
        self._add_priority_branch(DoMoveNamedPose("to_stow", condition_fn=self._stow_wanted,
                                                  arm_commander=self.arm_commander, scene=self.the_scene,
                                                  named_pose="named_poses.stow"))
        self._add_task_branch(self.create_move_rect_branch(), MoveRectTask)
        self._add_task_branch(DoMoveXYZ("move_to", True, arm_commander=self.arm_commander,
                                        target_xyz=lambda: self.the_blackboard.task.param), MoveToTask)
        self._install_bt_and_spin(self.bt, spin_period_ms, startup_wait_sec=0.0)

    def _stow_wanted(self) -> bool:
        wanted, self.stow_requested = self.stow_requested, False
        return wanted

    def create_move_rect_branch(self):
        ac, span = self.arm_commander, self.site.span
        return Sequence("move_rect", memory=True, children=[
            DoMoveDisplaceXYZ("move_dy", True, arm_commander=ac, dxyz=[0, span, 0]),
            DoMoveDisplaceXYZ("move_dz", True, arm_commander=ac, dxyz=[0, 0, span]),
            DoMoveDisplaceXYZ("move_ndy", True, arm_commander=ac, dxyz=[0, -span, 0]),
            DoMoveDisplaceXYZ("move_ndz", True, arm_commander=ac, dxyz=lambda: [0, 0, -span]),
        ])


def published_priority_example(arm_commander, site: Site) -> None:
    manager = PublishedPriorityManager(arm_commander, site)
    try:
        if not manager.submit_task(the_task := MoveRectTask()):
            raise ExampleFailed("the manager refused MoveRectTask")
        expect_task(the_task, "MoveRectTask (published API) with an idle priority branch")
        expect_at(arm_commander, site.offset(), what="after MoveRectTask")
        manager.stow_requested = True
        want = manager.the_scene.named_pose("stow")
        deadline = time.monotonic() + TASK_TIMEOUT
        while time.monotonic() < deadline:
            got = arm_commander.current_joint_positions_as_list()
            if max_joint_error(got, want) < 0.01 and arm_commander.get_commander_state().name != "BUSY":
                break
            time.sleep(0.1)
        else:
            raise ExampleFailed("the priority branch did not bring the arm to stow")
        logger.info("the priority branch moved the arm to stow")
        target = site.offset(1, 0, 0)
        if not manager.submit_task(the_task := MoveToTask(target)):
            raise ExampleFailed("the manager refused MoveToTask")
        expect_task(the_task, "MoveToTask (published API)")
        expect_at(arm_commander, target, what="after MoveToTask")
    finally:
        manager.shutdown()


def main(argv=None) -> int:
    return run_manager_example(published_priority_example, argv, __doc__.strip().splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
