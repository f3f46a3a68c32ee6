"""Branches of the CGRAS tree not covered by test_cgras_tasks.py, over the real in-process
commander core (planning library + PyBullet SimDriver in this process, real camera renders):

* the idle-timeout branch: with no task for `idle_timeout` s the tree brings the arm home by
  itself, without reporting a task, and a later task still works;
* a calibration that fails for a real reason inside the running tree (a plate the planner does
  not know hides the AprilTags from the camera at home): CalibrateTask FAILED with the reason,
  the abort signal on the blackboard, capture still refused;
* every condition unit of cgras.conditions, true in one real arm state and false in another.

One core serves the module; each test group has its own task manager (the idle-timeout one is
shut down before the next group starts, so two trees never drive the arm at once). After every
test the arm must not be in a protective stop.
"""
from __future__ import annotations

import time

import numpy as np
import py_trees
import pytest
from py_trees.common import Access

from arm_commander.geometry import transforms as tf
from arm_commander.sim.safety import SafetyMode
from cgras.cell import cell_description
from cgras.conditions import ABORT_SIGNAL_KEY, CGRASConditions, TaskContext
from cgras.inprocess import inprocess_sensors
from cgras.tasks import CalibrateTask, CaptureTask, MoveNamedPoseTask
from cgras.tree import build_cgras_manager
from task_trees.manager import blackboard_keys as keys
from task_trees.manager.task import TaskStates

TIMEOUT = 240.0
REAL_TIME_FACTOR = 2.0          # as test_cgras_tasks.py: the range check's reaction budget assumes 1-2
IDLE_TIMEOUT = 2.0              # s of wall time


# -- the rig -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def core():
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.inprocess.core import InProcessCore
    core = InProcessCore(cell=cell_description(), real_time_factor=REAL_TIME_FACTOR, planning_backend="local")
    commander = GeneralCommander(core)
    rig = type("Core", (), dict(core=core, commander=commander))
    yield rig
    core.shutdown()


def make_manager(core, name, out, **kwargs):
    camera, _ = inprocess_sensors(core.core, core.commander, f"/{name}")
    manager = build_cgras_manager(core.commander, camera, output_dir=out, name=name, **kwargs)
    manager.start()
    return type("Rig", (), dict(core=core.core, commander=core.commander, manager=manager, scene=manager.scene,
                                out=out, c=manager.cgras.c, name=name))


def shut(rig):
    rig.manager.shutdown()
    assert rig.core.wait_until_at_rest(30)
    assert rig.commander.wait_for_busy_end(30).name != "BUSY"
    rig.commander.reset_state()


@pytest.fixture(autouse=True)
def never_touches_anything(core):
    yield
    status = core.core.driver.status
    assert status.mode is SafetyMode.NORMAL, f"protective stop: {status.message}"


def run(rig, task, timeout=TIMEOUT):
    rig.manager.submit_task(task)
    assert task.wait_for_completion(timeout), f"{task} did not complete"
    return task


def joints(rig):
    return np.array(rig.commander.current_joint_positions_as_list())


def wait_until(predicate, timeout=TIMEOUT, period=0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return bool(predicate())


def wait_for_init(rig):
    assert wait_until(lambda: rig.manager.skeleton.init_branch.done), "init branch did not finish"


def put_arm(rig, tile, z_level, rotation):
    """Set up a start state directly with the commander (the manager is idle)."""
    pose = rig.scene.tile_pose_in_tank(*tile, z_level, rotation)
    world = tf.matrix_to_xyzrpy(rig.scene.tank_to_world(pose)).tolist()
    outcome = rig.commander.move_to_pose(world, wait=True)
    assert outcome.state.name == "SUCCEEDED", outcome
    rig.commander.reset_state()


# Simulated-only bodies: the same approach as test_cgras_tasks.py (the SimDriver has no public
# add_body yet): queued into the driver's step so PyBullet is only touched from the sim thread.
def add_sim_box(core, name, size, T_world):
    """A box in the SIMULATED world only (planning does not know it), via the driver's public API."""
    core.sim_driver.add_box(name, size, T_world).result(timeout=30)
    return name


def remove_sim_body(core, name):
    core.sim_driver.remove_body(name).result(timeout=30)


# -- 1. the idle-timeout branch ----------------------------------------------------------------
def test_idle_timeout_brings_the_arm_home_without_a_task_and_later_tasks_work(core, tmp_path):
    rig = make_manager(core, "cgras_idle", str(tmp_path), idle_timeout=IDLE_TIMEOUT)
    try:
        home = np.array(rig.scene.named_pose("home"))
        stow = np.array(rig.scene.named_pose("stow"))
        tol = rig.scene.tolerance("joint")
        check = rig.manager.skeleton.idle_timeout_check
        wait_for_init(rig)
        # Right after init (stow) nothing was ever submitted: the idle period started with the
        # manager, so the hook fires once and brings the arm home.
        assert wait_until(lambda: check.fire_count >= 1 and rig.c.at_a_named_pose("home")
                          and rig.core.wait_until_at_rest(1.0))
        assert rig.manager.current_task is None

        fired = check.fire_count
        at_completion = {}
        task = MoveNamedPoseTask("stow")
        # Joints at the moment the task completes (its listener runs in the tick thread, before
        # any later tick could start the idle move).
        task.add_listener(lambda t: at_completion.setdefault("q", joints(rig)) if t.is_complete() else None)
        run(rig, task)
        assert task.state is TaskStates.SUCCEEDED, task.result
        assert np.max(np.abs(at_completion["q"] - stow)) <= tol, at_completion["q"]
        assert np.max(np.abs(at_completion["q"] - home)) > 10 * tol          # away from home

        # No new task: the idle branch fires again and the arm goes home by itself, while the
        # manager reports no task working (the last task stays the completed stow task).
        seen = []

        def back_home():
            current = rig.manager.current_task
            seen.append((current, None if current is None else current.state))
            return check.fire_count > fired and np.max(np.abs(joints(rig) - home)) <= tol

        assert wait_until(back_home), f"not home: {joints(rig)}, idle fired {check.fire_count} times"
        assert rig.core.wait_until_at_rest(30)
        assert np.max(np.abs(joints(rig) - home)) <= tol
        assert all(t is task and s is TaskStates.SUCCEEDED for t, s in seen), seen[-3:]
        assert rig.manager.skeleton.root.current_child.name in ("idle_timeout", "idle")
        assert check.fire_count == fired + 1          # once per idle period, not on every tick

        # A task submitted later still works (and its idle period re-arms the hook).
        later = run(rig, MoveNamedPoseTask("stow"))
        assert later.state is TaskStates.SUCCEEDED, later.result
        assert wait_until(lambda: check.fire_count == fired + 2 and rig.c.at_a_named_pose("home")
                          and rig.core.wait_until_at_rest(1.0))
        assert wait_until(lambda: rig.commander.wait_for_busy_end(0.0).name != "BUSY", 30)
    finally:
        shut(rig)


# -- 2. calibration failure inside the running tree ---------------------------------------------
@pytest.fixture(scope="module")
def rig(core, tmp_path_factory):
    rig = make_manager(core, "cgras_branches", str(tmp_path_factory.mktemp("images")))
    wait_for_init(rig)
    yield rig
    shut(rig)


def test_calibration_with_the_tags_hidden_fails_broadcasts_the_abort_and_capture_stays_refused(rig):
    start = run(rig, MoveNamedPoseTask("home"))
    assert start.state is TaskStates.SUCCEEDED, start.result
    assert rig.c.at_a_named_pose("home") and not rig.scene.is_calibrated
    abort_key = keys.absolute(rig.manager.namespace, ABORT_SIGNAL_KEY)
    assert abort_key == f"/{rig.name}/{ABORT_SIGNAL_KEY}"
    assert not py_trees.blackboard.Blackboard.exists(abort_key) or py_trees.blackboard.Blackboard.get(abort_key) is None
    # An opaque plate the planner does not know, 0.40 below the lens at home (0.20 above the
    # tank's rim), wider than the camera's field there: the camera sees no tag.
    truth = rig.scene.cell.tank_true_pose()
    plate = add_sim_box(rig.core, "tag_cover", (0.8, 1.0, 0.01), truth @ tf.make_transform((0.0, 0.0, 0.60)))
    try:
        before = joints(rig)
        task = run(rig, CalibrateTask())
        assert task.state is TaskStates.FAILED, task.result
        assert "calibration failed" in task.result and "no AprilTags detected" in task.result, task.result
        assert "ABORT SIGNAL BROADCAST" in task.result, task.result
        signal = py_trees.blackboard.Blackboard.get(abort_key)
        assert signal and "ABORT SIGNAL BROADCAST" in signal and "no AprilTags detected" in signal, signal
        assert rig.manager.cgras.context.abort_signal() == signal
        result = rig.manager.cgras.context.calibration()
        assert result is not None and not result.success
        assert np.allclose(joints(rig), before, atol=1e-4)       # nothing moved
        assert not rig.scene.is_calibrated
        refused = run(rig, CaptureTask(1, 1))
        assert refused.state is TaskStates.INVALID
        assert "tank pose is not calibrated" in refused.result, refused.result
        assert np.allclose(joints(rig), before, atol=1e-4)
    finally:
        remove_sim_body(rig.core, plate)
    # The plate gone, the same task succeeds and clears the abort signal.
    again = run(rig, CalibrateTask())
    assert again.state is TaskStates.SUCCEEDED, again.result
    assert rig.scene.is_calibrated
    assert py_trees.blackboard.Blackboard.get(abort_key) is None


# -- 3. the condition units against the real commander ------------------------------------------
class Probe:
    """A real TaskContext over its own blackboard namespace, with a real Task written on it:
    condition units for any target tile, without running the task."""

    def __init__(self, rig, name="cgras_probe"):
        self.namespace = keys.namespace_for(name)
        self.writer = py_trees.blackboard.Client(name="probe_writer", namespace=self.namespace)
        self.writer.register_key(key=keys.TASK, access=Access.WRITE)
        self.context = TaskContext(self.namespace, rig.scene)
        self.c = CGRASConditions(rig.commander, rig.scene, self.context)

    def target(self, task):
        self.writer.set(keys.TASK, task)
        return self.c

    def close(self):
        self.writer.unset(keys.TASK)
        self.writer.unregister(clear=False)
        self.context.release()


@pytest.fixture
def probe(rig):
    p = Probe(rig)
    yield p
    p.close()


def state(c):
    return dict(in_work=c.in_a_region("work"), in_water=c.in_a_region("water"), hover=c.at_hover_level(),
                below=c.below_hover_level(), home=c.at_a_named_pose("home"), stow=c.at_a_named_pose("stow"),
                alpha=c.at_angle("alpha"), beta=c.at_angle("beta"), delta=c.at_angle("delta"))


def test_task_is_timeout(rig, probe):
    c = probe.target(None)
    assert not c.task_is_timeout(0.0)                 # no task: never timed out
    task = CaptureTask(1, 2)
    c = probe.target(task)
    assert not c.task_is_timeout(0.0)                 # not submitted yet
    task.mark_submitted()
    assert wait_until(lambda: c.task_is_timeout(0.0), 10)
    assert not c.task_is_timeout(3600.0)
    # The manager's own context over a real task: the last task submitted stays on the blackboard.
    done = run(rig, MoveNamedPoseTask("home"))
    assert done.state is TaskStates.SUCCEEDED, done.result
    assert rig.manager.cgras.context.task() is done
    assert rig.c.task_is_timeout(0.0) and not rig.c.task_is_timeout(3600.0)


def test_condition_units_at_home(rig, probe):
    assert rig.scene.is_calibrated
    task = run(rig, MoveNamedPoseTask("home"))
    assert task.state is TaskStates.SUCCEEDED, task.result
    s = state(probe.target(CaptureTask(1, 2)))
    # home: the tip 1.00 above the floor, yawed pi/2 (neither alpha nor beta), out of work/water.
    assert s == dict(in_work=False, in_water=False, hover=False, below=False, home=True, stow=False,
                     alpha=False, beta=False, delta=False), s
    c = probe.c
    assert c.wrong_xy_at_tank() and c.wrong_orientation()          # (1, 2): beta at (0, 0.0436)
    assert probe.target(CaptureTask(1, 0)).wrong_orientation()     # alpha: yaw 0 vs pi/2


def test_condition_units_hovering_over_a_tile(rig, probe):
    put_arm(rig, (1, 2), "hover", "beta")
    s = state(probe.target(CaptureTask(1, 2)))
    assert s == dict(in_work=True, in_water=False, hover=True, below=False, home=False, stow=False,
                     alpha=False, beta=True, delta=False), s
    c = probe.c
    assert not c.wrong_xy_at_tank() and not c.wrong_orientation()
    c = probe.target(CaptureTask(2, 0))          # another tile, alpha
    assert c.wrong_xy_at_tank() and c.wrong_orientation()
    c = probe.target(CaptureTask(2, 2))          # another tile, same rotation
    assert c.wrong_xy_at_tank() and not c.wrong_orientation()


def test_condition_units_submerged_and_tilted_over_a_tile(rig, probe):
    task = run(rig, CaptureTask(1, 2))           # from hovering over it: tilt, submerge, capture
    assert task.state is TaskStates.SUCCEEDED, task.result
    s = state(probe.target(CaptureTask(1, 2)))
    assert s == dict(in_work=True, in_water=True, hover=False, below=True, home=False, stow=False,
                     alpha=False, beta=False, delta=True), s
    c = probe.c
    assert not c.wrong_xy_at_tank() and not c.wrong_orientation()
    # The manager's own context agrees (its task is that CaptureTask).
    assert rig.c.in_a_region("water") and rig.c.below_hover_level() and not rig.c.wrong_xy_at_tank()
    back = run(rig, MoveNamedPoseTask("stow"))
    assert back.state is TaskStates.SUCCEEDED, back.result
    s = state(probe.c)
    # stow: out of the tank, high above it (the camera looks down, yawed like beta in the tank frame).
    assert {k: s[k] for k in ("in_work", "in_water", "hover", "below", "home", "stow", "delta")} == dict(
        in_work=False, in_water=False, hover=False, below=False, home=False, stow=True, delta=False), s
