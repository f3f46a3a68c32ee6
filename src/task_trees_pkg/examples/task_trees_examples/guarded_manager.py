#!/usr/bin/env python3
"""A GuardedTaskTreesManager with an e-stop guard, written as the published guarded demos are.

    python -m task_trees_examples.guarded_manager [--core inprocess|ros] [--robot ur10|panda]

The global guard condition is ``lambda: not self.estop_pressed`` (published polarity: True while
all is well, False activates the guard). The example checks:
    1. a task runs to SUCCEEDED while the e-stop is released;
    2. pressing the e-stop while a (slow) task works ends it GUARD_ABORTED, the arm stops (the
       commander is no longer BUSY) and a task submitted meanwhile is refused (False);
    3. reset_guard() is refused while the e-stop is still pressed, works once it is released,
       and a task afterwards runs to SUCCEEDED.
"""
from __future__ import annotations

import sys
import time

from py_trees.composites import Sequence

from arm_commander_examples.common import ExampleFailed, Site, expect_at, expect_true
from task_trees.behaviours.move import DoMoveDisplaceXYZ, DoMoveXYZ
from task_trees.task_trees_manager import BasicTask, GuardedTaskTreesManager, TaskStates
from task_trees_examples.common import TASK_TIMEOUT, expect_task, load_task_scene, logger, run_manager_example


class MoveUpDownTask(BasicTask):
    """Up by the span and down again (its parameter: how many times)."""


class GuardedManager(GuardedTaskTreesManager):
    def __init__(self, arm_commander, site: Site, spin_period_ms: int = 50):
        super().__init__(arm_commander)
        self.site = site
        self.estop_pressed = False
        self.the_scene = load_task_scene(site.robot)
        self.set_global_guard_condition_fn(lambda: not self.estop_pressed)
        self._set_initialize_branch(DoMoveXYZ("init_to_start", True, arm_commander=arm_commander,
                                              scene=self.the_scene, target_xyz="positions.start"))
        span = site.span
        self._add_task_branch(Sequence("up_down", memory=True, children=[
            DoMoveDisplaceXYZ("up", True, arm_commander=arm_commander, dxyz=[0, 0, span]),
            DoMoveDisplaceXYZ("down", True, arm_commander=arm_commander, dxyz=[0, 0, -span]),
        ]), MoveUpDownTask)
        self._install_bt_and_spin(self.bt, spin_period_ms, startup_wait_sec=0.0)


def _wait_until(predicate, what: str, timeout: float = TASK_TIMEOUT) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise ExampleFailed(f"{what}: not within {timeout:g} s")
        time.sleep(0.02)


def guarded_manager_example(arm_commander, site: Site) -> None:
    manager = GuardedManager(arm_commander, site)
    try:
        if not manager.submit_task(the_task := MoveUpDownTask()):
            raise ExampleFailed("the manager refused a task with the e-stop released")
        expect_task(the_task, "MoveUpDownTask, e-stop released")
        expect_at(arm_commander, site.offset(), what="after MoveUpDownTask")
        # the e-stop while a slow task moves
        velocity, acceleration = arm_commander.get_scaling()
        arm_commander.set_scaling(velocity=0.05, acceleration=0.05)
        try:
            start = arm_commander.pose_in_frame_as_xyzrpy()
            if not manager.submit_task(slow := MoveUpDownTask()):
                raise ExampleFailed("the manager refused the slow task")
            _wait_until(lambda: abs(arm_commander.pose_in_frame_as_xyzrpy()[2] - start[2]) > 0.01
                        or slow.state.is_complete, "the slow task moves")
            manager.estop_pressed = True
            state = slow.wait_for_completion(timeout=TASK_TIMEOUT)
            expect_true(state is TaskStates.GUARD_ABORTED, f"the e-stop ends the task GUARD_ABORTED, got {state}")
            expect_true(manager.is_global_guard_activated(), "the global guard is activated")
            _wait_until(lambda: arm_commander.get_commander_state().name != "BUSY", "the arm stops")
            refused = MoveUpDownTask()
            expect_true(manager.submit_task(refused) is False, "a task is refused while the guard is activated")
            expect_true(manager.reset_guard() is False, "reset_guard() is refused while the e-stop is pressed")
            manager.estop_pressed = False
            expect_true(manager.reset_guard() is True, "reset_guard() once the e-stop is released")
            logger.info("e-stop: task %s, guard reset", state.name)
        finally:
            arm_commander.set_scaling(velocity=velocity, acceleration=acceleration)
        arm_commander.reset_state()
        if not manager.submit_task(after := MoveUpDownTask()):
            raise ExampleFailed("the manager refused a task after the guard reset")
        expect_task(after, "MoveUpDownTask after the guard reset")
    finally:
        manager.shutdown()


def main(argv=None) -> int:
    return run_manager_example(guarded_manager_example, argv, __doc__.strip().splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
