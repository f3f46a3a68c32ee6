"""The pick-and-place tree over the real in-process commander core on the UR10 and the Panda: the
simulated conveyor carries objects past the overhead camera, the perception loop (OpenCV on the
rendered images) and the target book feed the commander's moving frames, the tree picks with the
suction gripper through the robot's digital I/O.

Scenarios (each on both robots): in one run, an object out of reach is skipped and recorded and
the next one's failed grasp retries and succeeds; the belt stopped, then sped up, while the arm
follows an object; a cancel while following stops the arm and switches nothing; bad goals
(unknown object id, a belt faster than the arm can follow) are refused with a reason and nothing
moves.

One rig per robot serves the module (objects are spawned close to the camera's downstream edge,
so each pick takes seconds of sim time). After every test no protective stop is latched and
nothing fell outside the belt and the bin.
"""
from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import pytest

from pickplace.inprocess import PickPlaceRig
from pickplace.scene import DEFAULT_SCENE_PATH, PickPlaceScene
from pickplace.tasks import PickAllTask, PickObjectTask
from task_trees.manager.progress import TaskProgress
from task_trees.manager.task import TaskStates

REAL_TIME_FACTOR = 3.0
# On a loaded machine (CI runs this beside the ROS tests) the servo loop can miss its time slice
# for a multiple of its period in sim time at this factor, so the tracking lagged the object and the
# hunt or the descent missed its (sim-time) budget: the sim waits for a lagging servo loop instead.
LOCKSTEP_WAIT = 0.5             # s wall, at most, per velocity command
TIMEOUT = 120.0                 # s wall per task
SPAWN_X = 0.85                  # m from the belt's upstream end (x = -0.85): just inside the camera's view
TRACKING = ("hunt", "follow_sense", "follow_hold")
ROBOTS = ["ur10_suction", "panda_suction"]
MAX_TARGET_SPEED = 0.2          # the test scene's: the refusal test runs the belt faster
# The belt restarts faster than its 0.1 m/s; the Panda's pick region is shorter and it follows slower.
RESTART_SPEED = {"ur10_suction": 0.15, "panda_suction": 0.12}


def make_scene(robot: str) -> PickPlaceScene:
    """The default scene for the robot with the pick region narrowed across the belt (so an
    object near the belt's edge is out of reach) and a lower tracking limit."""
    data = PickPlaceScene.read_file(DEFAULT_SCENE_PATH)
    scene = PickPlaceScene(data, DEFAULT_SCENE_PATH, robot=robot)
    xmin, xmax, ymin, ymax = scene.settings.pick_region
    middle = (ymin + ymax) / 2
    overrides = data.setdefault("robots", {}).setdefault(robot, {}) or {}
    data["robots"][robot] = overrides
    overrides["pick_region"] = [xmin, xmax, middle - 0.06, middle + 0.06]
    overrides["tracking"] = {"max_target_speed": MAX_TARGET_SPEED}
    return PickPlaceScene(data, DEFAULT_SCENE_PATH, robot=robot)


@pytest.fixture(scope="module", params=ROBOTS)
def rig(request):
    robot = request.param

    def setup(conveyor):
        conveyor.set_spawn_interval(0.0)        # objects only when a test spawns them
        conveyor.set_speed(0.1)
    rig = PickPlaceRig.start(robot, scene=make_scene(robot), real_time_factor=REAL_TIME_FACTOR,
                             name=f"pickplace_test_{robot}", conveyor_setup=setup, perception_rate=5.0,
                             lockstep_wait=LOCKSTEP_WAIT)
    assert rig.wait_for(lambda: rig.manager.skeleton.init_branch.done, TIMEOUT), "init branch did not finish"
    yield rig
    lockstep = rig.driver.lockstep      # a figure for the record (pytest -s): how much the sim waited
    print(f"\n{robot}: the sim waited {lockstep.waits} times for the servo loop, {lockstep.waited:.2f} s wall in all")
    rig.close()


@pytest.fixture(autouse=True)
def nothing_dropped(rig):
    yield
    status = rig.core.driver.status
    assert status.mode.name == "NORMAL", f"protective stop: {status.message}"
    assert rig.conveyor.state().dropped == 0, rig.conveyor.state()


def spawn(rig, lateral=0.0, kind=0):
    """Spawn an object; wait until perception tracks it; its id."""
    known = set(rig.book.known_ids())
    rig.conveyor.spawn(kind=kind, x=SPAWN_X, lateral=lateral, yaw=0.3).result(timeout=10)
    truth = [(t.id, t.where, t.top_pose[:3, 3]) for t in rig.conveyor.true_objects()]
    assert rig.wait_for(lambda: set(rig.book.known_ids()) - known, 30), (
        f"perception never reported the object: {rig.perception.frames} frames, {rig.perception.errors} errors, "
        f"latest {rig.perception.latest()}, truth {truth}")
    (new,) = set(rig.book.known_ids()) - known
    return new


def clear_belt(rig):
    """Run the belt fast until no object is left on it (they fall into the reject area)."""
    rig.conveyor.set_speed(0.3)
    try:
        assert rig.wait_for(lambda: rig.conveyor.state().on_belt == 0 and not rig.book.open_targets(), 60), \
            rig.conveyor.state()
    finally:
        rig.conveyor.set_speed(0.1)


def run(rig, task, timeout=TIMEOUT):
    rig.manager.submit_task(task)
    assert task.wait_for_completion(timeout), f"{task} did not complete: {task.running_behaviour}"
    return task


def when_tracking(rig, task, action, timeout=60.0):
    """Run `action()` once the task's running behaviour is one of the tracking phase."""
    fired = threading.Event()

    def watch():
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not task.is_complete():
            if task.running_behaviour in TRACKING:
                action()
                fired.set()
                return
            time.sleep(0.005)
    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return fired, thread


def joints(rig):
    return np.array(rig.commander.current_joint_positions_as_list())


def test_bad_goals_are_refused_and_nothing_moves(rig):
    before = joints(rig)
    task = run(rig, PickObjectTask(999))
    assert task.state is TaskStates.INVALID and "no object 999 is tracked" in task.result, task.result
    task = run(rig, PickAllTask())
    assert task.state is TaskStates.INVALID and "give count" in task.result
    object_id = spawn(rig)
    assert rig.conveyor.set_speed(0.25)[0]
    try:
        task = run(rig, PickAllTask(count=1))
        assert task.state is TaskStates.INVALID and "faster than the arm can follow" in task.result, task.result
        assert rig.wait_for(lambda: rig.book.get(object_id).speed > MAX_TARGET_SPEED, 10)
        task = run(rig, PickObjectTask(object_id))
        assert task.state is TaskStates.INVALID and "faster than the arm can follow" in task.result, task.result
    finally:
        rig.conveyor.set_speed(0.1)
    assert np.allclose(joints(rig), before, atol=1e-4)


def test_failed_grasp_retries_and_out_of_reach_is_skipped(rig):
    """A run of two objects: one beside the pick region (skipped, recorded), one whose first grasp
    misses (the sim's suction fails the next switching-on): back to hunting, the second succeeds."""
    clear_belt(rig)                          # the run counts every object handled meanwhile
    suction = rig.suction
    config = suction.config
    attempts = suction.attempts
    suction.config = dataclasses.replace(config, failure_probability=1.0)

    def restore():
        deadline = time.monotonic() + TIMEOUT
        while suction.attempts == attempts and time.monotonic() < deadline:
            time.sleep(0.002)
        suction.config = config
    threading.Thread(target=restore, daemon=True).start()
    far = spawn(rig, lateral=0.12)           # beside the (test scene's) pick region
    near = spawn(rig)
    in_bin = rig.conveyor.state().in_bin
    try:
        task = run(rig, PickAllTask(count=2, time_limit=120.0))
    finally:
        suction.config = config
    far_record, near_record = rig.book.get(far).record, rig.book.get(near).record
    assert task.state is TaskStates.SUCCEEDED, (task.result, far_record, near_record)
    assert not far_record.placed and "out of reach" in far_record.missed and far_record.grasp_attempts == 0, \
        far_record
    assert near_record.placed and near_record.grasp_attempts == 2, near_record
    # Its progress, reported after each pick: both objects handled of the two asked for.
    assert task.progress == TaskProgress(2, 2, "object") and task.progress.text == "object 2/2", task.progress
    assert rig.wait_for(lambda: rig.conveyor.state().in_bin == in_bin + 1, 10), rig.conveyor.state()


def test_belt_stopped_then_sped_up_mid_follow(rig):
    """The belt stops while the arm follows the object, then restarts faster than before: the
    tracking follows the object's frame (driven by the belt speed) and the pick succeeds."""
    object_id = spawn(rig)
    task = PickObjectTask(object_id)
    changes = []

    def stop_then_speed_up():
        rig.conveyor.set_speed(0.0)
        changes.append(("stopped", rig.driver.time, task.running_behaviour))
        t = rig.driver.time
        rig.wait_for(lambda: rig.driver.time > t + 0.5 or task.is_complete(), 30, poll=0.002)
        if task.running_behaviour in TRACKING + ("descend",):
            rig.conveyor.set_speed(RESTART_SPEED[rig.robot])
            changes.append(("sped up", rig.driver.time, task.running_behaviour))
    fired, thread = when_tracking(rig, task, stop_then_speed_up)
    try:
        run(rig, task)
    finally:
        thread.join(5)
        rig.conveyor.set_speed(0.1)
    record = rig.book.get(object_id).record
    assert [c[0] for c in changes] == ["stopped", "sped up"], changes
    assert task.state is TaskStates.SUCCEEDED, (task.result, record, changes)
    assert record.placed and record.tracking_error_at_grasp is not None, record


def test_cancel_mid_follow_stops_the_arm(rig):
    object_id = spawn(rig)
    task = PickObjectTask(object_id)
    fired, _ = when_tracking(rig, task, lambda: task.cancel())
    rig.manager.submit_task(task)
    assert task.wait_for_completion(TIMEOUT)
    assert fired.is_set() and task.state is TaskStates.CANCELLED, (task.state, task.result)
    # The arm stops at once: within a second of sim time it is at rest and stays there.
    t0 = rig.driver.time
    assert rig.wait_for(lambda: rig.driver.time > t0 + 1.0, 10)
    q1 = joints(rig)
    t1 = rig.driver.time
    assert rig.wait_for(lambda: rig.driver.time > t1 + 0.5, 10)
    assert np.allclose(joints(rig), q1, atol=1e-3)
    assert not rig.context.holding() and not rig.context.suction_on()   # nothing switched
    assert rig.commander.get_commander_state().name != "BUSY"
