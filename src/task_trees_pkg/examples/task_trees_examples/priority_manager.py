#!/usr/bin/env python3
"""A subclassed task manager with a priority branch and two task branches (our TaskManager API).

    python -m task_trees_examples.priority_manager [--core inprocess|ros] [--robot ur10|panda]

The tree: an initialisation branch (to the start pose), a priority branch "return_to_stow"
that runs only while its flag is raised (it preempts any task), and two task branches:
MoveRectTask (a rectangle of displacements) and MoveToTask (to a position given as the task's
parameter). The example checks:
    1. a task submitted while the priority branch exists but is idle runs to SUCCEEDED;
    2. raising the flag makes the priority branch move the arm to 'stow' (and lower the flag);
    3. a task with a parameter afterwards runs to SUCCEEDED and ends where it was sent.

This one is written against our composed TaskManager (set_init_branch, add_priority_branch,
register_task, start; Task(parameters=...)); priority_manager_published.py is the same program
as a published program reads: a TaskTreesManager subclass (`_set_initialize_branch`,
`_add_priority_branch`, `_add_task_branch`, `_install_bt_and_spin`), BasicTask(param) tasks and
the published behaviour keywords; guarded_manager.py adds the e-stop guard.
"""
from __future__ import annotations

import sys
import threading
import time

import py_trees
from py_trees.composites import Sequence

from arm_commander_examples.common import ExampleFailed, Site, expect_at, max_joint_error
from task_trees.behaviours.flow import ConditionCheck
from task_trees.behaviours.move import DoMoveDisplaceXYZ, DoMoveNamedPose, DoMovePose, DoMoveXYZ
from task_trees.manager.task import Task
from task_trees.manager.task_manager import TaskManager
from task_trees_examples.common import TASK_TIMEOUT, expect_task, load_task_scene, logger, run_manager_example


class MoveRectTask(Task):
    """Move the end-effector round a rectangle in the y-z plane."""


class MoveToTask(Task):
    """Move to the position in the parameter {'xyz': [x, y, z]}."""

    def __init__(self, xyz) -> None:
        super().__init__(parameters={"xyz": list(xyz)})


class PriorityTaskManager(TaskManager):
    """Init branch, one priority branch guarded by a flag, two task branches."""

    def __init__(self, arm_commander, site: Site, tick_rate_hz: float = 20.0) -> None:
        self.site = site
        self.the_scene = load_task_scene(site.robot)
        self.stow_requested = threading.Event()
        super().__init__("priority_example", tick_rate_hz=tick_rate_hz, arm_commander=arm_commander,
                         scene=self.the_scene)
        self.set_init_branch(self.create_init_branch)
        self.add_priority_branch("return_to_stow", self.create_stow_branch)
        self.register_task("MoveRectTask", self.create_move_rect_branch)
        self.register_task("MoveToTask", self.create_move_to_branch)
        self.start()

    def request_stow(self) -> None:
        """Raise the flag of the priority branch (e.g. an operator's button)."""
        self.stow_requested.set()

    def create_init_branch(self) -> py_trees.behaviour.Behaviour:
        return DoMovePose("init_to_start", True, arm_commander=self.arm_commander, pose=self.site.pose())

    def create_stow_branch(self) -> py_trees.behaviour.Behaviour:
        # Inactive: the condition check fails, so the root selector goes on to the tasks.
        return Sequence("return_to_stow", memory=True, children=[
            ConditionCheck("stow_requested", self.stow_requested.is_set),
            DoMoveNamedPose("to_stow", True, arm_commander=self.arm_commander, named_pose="stow"),
            _Call("lower_flag", self.stow_requested.clear),
        ])

    def create_move_rect_branch(self) -> py_trees.behaviour.Behaviour:
        ac, span = self.arm_commander, self.site.span
        return Sequence("move_rect", memory=True, children=[
            DoMoveDisplaceXYZ("move_dy", True, arm_commander=ac, dy=span),
            DoMoveDisplaceXYZ("move_dz", True, arm_commander=ac, dz=span),
            DoMoveDisplaceXYZ("move_ndy", True, arm_commander=ac, dy=-span),
            DoMoveDisplaceXYZ("move_ndz", True, arm_commander=ac, dz=-span),
        ])

    def create_move_to_branch(self) -> py_trees.behaviour.Behaviour:
        return DoMoveXYZ("move_to", True, arm_commander=self.arm_commander, position=self._task_xyz)

    def _task_xyz(self) -> list:
        """The target of the current MoveToTask (bound at tick time)."""
        task = self.current_task
        if task is None:
            raise LookupError("no current task")
        return task.parameters["xyz"]


class _Call(py_trees.behaviour.Behaviour):
    """Call a function once and succeed."""

    def __init__(self, name: str, fn) -> None:
        super().__init__(name)
        self.fn = fn

    def update(self) -> py_trees.common.Status:
        self.fn()
        return py_trees.common.Status.SUCCESS


def priority_manager_example(arm_commander, site: Site) -> None:
    manager = PriorityTaskManager(arm_commander, site)
    try:
        # 1. a task while the priority branch is idle
        expect_task(manager.submit_task(MoveRectTask()), "MoveRectTask with an idle priority branch")
        expect_at(arm_commander, site.offset(), what="after MoveRectTask")
        # 2. the priority branch
        manager.request_stow()
        deadline = time.monotonic() + TASK_TIMEOUT
        while manager.stow_requested.is_set() and time.monotonic() < deadline:
            time.sleep(0.05)
        if manager.stow_requested.is_set():
            raise ExampleFailed(f"the priority branch did not run within {TASK_TIMEOUT:g} s")
        want = manager.the_scene.named_pose("stow")
        got = arm_commander.current_joint_positions_as_list()
        if max_joint_error(got, want) > 0.01:
            raise ExampleFailed(f"the priority branch left the arm at {got}, expected stow {want}")
        logger.info("the priority branch moved the arm to stow")
        # 3. a task with a parameter after it
        target = site.offset(1, 0, 0)
        expect_task(manager.submit_task(MoveToTask(target)), "MoveToTask after the priority branch")
        expect_at(arm_commander, target, what="after MoveToTask")
    finally:
        manager.shutdown()


def main(argv=None) -> int:
    return run_manager_example(priority_manager_example, argv, __doc__.strip().splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
