"""The full CGRAS tree over the real in-process commander core (planning library + PyBullet
SimDriver in this process, tank at its true pose in the simulation): every task from every start
state, the calibration trap, bad parameters, cancel, range-finder collision detection.

One core and one task manager serve the module (tests run in file order and leave the arm where
the next test's start state expects it or set it up themselves). After every test the arm must
not be in a protective stop: the end-effector never touched the tank.
"""
from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.sim.safety import SafetyMode
from cgras.calibration import pose_error
from cgras.cell import cell_description
from cgras.inprocess import inprocess_sensors
from cgras.tasks import CalibrateTask, CaptureAllTask, CaptureTask, MoveNamedPoseTask
from cgras.tree import build_cgras_manager
from task_trees.manager.progress import NO_PROGRESS, TaskProgress
from task_trees.manager.task import Task, TaskStates

TIMEOUT = 240.0
# Paced simulation: the range-finder check runs on ticks (wall clock), so its reaction in robot
# time scales with the real-time factor; the scene's reaction_time budget assumes about 1-2.
REAL_TIME_FACTOR = 2.0


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.inprocess.core import InProcessCore
    core = InProcessCore(cell=cell_description(), real_time_factor=REAL_TIME_FACTOR, planning_backend="local")
    commander = GeneralCommander(core)
    out = str(tmp_path_factory.mktemp("images"))
    camera, _ = inprocess_sensors(core, commander, "/cgras_test")
    manager = build_cgras_manager(commander, camera, output_dir=out, name="cgras_test")
    manager.start()
    rig = type("Rig", (), dict(core=core, commander=commander, manager=manager, scene=manager.scene, out=out,
                               c=manager.cgras.c))
    yield rig
    manager.shutdown()
    core.shutdown()


@pytest.fixture(autouse=True)
def never_touches_the_tank(rig):
    yield
    status = rig.core.driver.status
    assert status.mode is SafetyMode.NORMAL, f"protective stop: {status.message}"


def run(rig, task, timeout=TIMEOUT):
    rig.manager.submit_task(task)
    assert task.wait_for_completion(timeout), f"{task} did not complete"
    return task


def joints(rig):
    return np.array(rig.commander.current_joint_positions_as_list())


def put_arm(rig, tile, z_level, rotation):
    """Set up a start state directly with the commander (the manager is idle)."""
    pose = rig.scene.tile_pose_in_tank(*tile, z_level, rotation)
    world = tf.matrix_to_xyzrpy(rig.scene.tank_to_world(pose)).tolist()
    outcome = rig.commander.move_to_pose(world, wait=True)
    assert outcome.state.name == "SUCCEEDED", outcome
    rig.commander.reset_state()


def test_the_scene_sets_the_arm_speed(rig):
    # Commanders start at the robot config's conservative 0.1; CGRAS sets its own speed
    # (config/cgras_scene.yaml arm_speed).
    assert rig.core.default_scaling() == (0.1, 0.1)
    assert rig.commander.get_scaling() == rig.scene.arm_speed == (1.0, 1.0)


def test_init_branch_brings_the_arm_to_stow(rig):
    assert rig.manager.wait_for_ticks(5, 30)
    import time

    from task_trees.manager.tree_skeleton import Skeleton  # noqa: F401
    deadline = time.monotonic() + TIMEOUT
    while not rig.manager.skeleton.init_branch.done and time.monotonic() < deadline:
        rig.manager.wait_for_ticks(5, 10)
    assert rig.c.at_a_named_pose("stow")


def test_capture_before_calibration_is_refused_and_nothing_moves(rig):
    before = joints(rig)
    for task in (CaptureTask(1, 1), CaptureAllTask()):
        run(rig, task)
        assert task.state is TaskStates.INVALID
        assert "tank pose is not calibrated" in task.result and "run CalibrateTask first" in task.result
    assert np.allclose(joints(rig), before, atol=1e-4)


@pytest.mark.parametrize("parameters", [{"tile_x": 3, "tile_y": 0}, {"tile_x": 0}, {"tile": [1, 2, 3]},
                                        {"tile_x": "1", "tile_y": 0}, {"tile_x": 1, "tile_y": 1, "speed": 2}])
def test_bad_capture_parameters_are_invalid(rig, parameters):
    before = joints(rig)
    task = run(rig, Task("CaptureTask", parameters))
    assert task.state is TaskStates.INVALID and "invalid parameters for CaptureTask" in task.result
    assert np.allclose(joints(rig), before, atol=1e-4)


@pytest.mark.parametrize("task", [Task("MoveNamedPoseTask", {"named_pose": "zero"}),
                                  Task("MoveNamedPoseTask", {}), Task("CalibrateTask", {"fast": True}),
                                  Task("NoSuchTask", {})])
def test_bad_task_parameters_and_names_are_invalid(rig, task):
    before = joints(rig)
    run(rig, task)
    assert task.state is TaskStates.INVALID, task.result
    assert np.allclose(joints(rig), before, atol=1e-4)


def _nominal_object(name, rig):
    from arm_commander.cell.planning_scene import cell_objects
    return next(pose for n, _, pose in cell_objects(cell_description(rig.scene.cell)) if n == name)


def test_calibrate_from_stow_finds_the_true_tank_pose(rig):
    task = run(rig, CalibrateTask())
    assert task.state is TaskStates.SUCCEEDED, task.result
    dp, dr = pose_error(rig.scene.tank_pose(), rig.scene.cell.tank_true_pose())
    assert rig.scene.is_calibrated and dp < 0.005 and math.degrees(dr) < 0.5
    assert rig.c.at_a_named_pose("home")
    frame = rig.commander.core.frame_pose(rig.scene.tank_frame)
    assert np.allclose(frame, rig.scene.tank_pose(), atol=1e-9)   # /tf follows
    cell_tank = rig.commander.core.frame_pose("tank")           # the commander's cell frame and
    assert np.allclose(cell_tank, rig.scene.tank_pose(), atol=1e-9)   # its tank objects follow
    nominal = rig.scene.cell.tank_nominal_pose()
    floor = rig.commander.core.get_object("tank_floor").pose
    assert np.allclose(np.linalg.inv(cell_tank) @ floor, np.linalg.inv(nominal) @ _nominal_object("tank_floor", rig),
                       atol=1e-9)
    # What the calibration topic says (cgras.calibration_report): the result with its detections
    # and the calibration image saved beside the task's captures.
    from cgras.calibration_report import calibration_record
    result = rig.manager.cgras.context.calibration()
    record = calibration_record(rig.scene, result)
    assert record.calibrated and record.has_result and record.success and record.reason == ""
    assert np.allclose(record.tank_pose, rig.scene.tank_pose()) and record.source.startswith("calibration")
    assert len(record.tag_ids) >= 3 and 0.0 <= record.reprojection_error_px < 2.0
    assert sorted(d.id for d in record.detections) == sorted(record.detected_ids)
    assert {d.id for d in record.detections if d.used} == set(record.tag_ids)
    assert all(len(d.corners_px) == 8 for d in record.detections)
    assert record.image_path == os.path.join(rig.out, task.id, "calibration.png") and os.path.isfile(record.image_path)
    import cv2
    assert cv2.imread(record.image_path) is not None


def test_capture_from_home(rig):
    task = run(rig, CaptureTask(0, 0))
    assert task.state is TaskStates.SUCCEEDED, task.result
    with open(os.path.join(rig.out, task.id, "tile_0_0.json"), encoding="utf-8") as f:
        meta = json.load(f)
    assert meta["tile"] == {"tile_x": 0, "tile_y": 0} and meta["task_id"] == task.id
    assert os.path.getsize(os.path.join(rig.out, task.id, "tile_0_0.png")) > 1000
    x, y, z = meta["ee_pose_in_tank_xyzrpy"][:3]
    origin = rig.scene.tile(0, 0).origin_position
    assert abs(x - origin[0]) < 0.01 and abs(y - origin[1]) < 0.01 and abs(z - 0.10) < 0.01
    assert rig.c.at_angle("delta") and rig.c.in_a_region("water")


def test_capture_from_submerged_at_another_tile_with_another_rotation(rig):
    task = run(rig, CaptureTask(2, 3))       # from (0, 0) alpha, submerged, to beta
    assert task.state is TaskStates.SUCCEEDED, task.result
    assert not rig.c.wrong_orientation() and not rig.c.wrong_xy_at_tank()


def test_capture_from_hovering_over_another_tile_with_another_rotation(rig):
    put_arm(rig, (1, 3), "hover", "beta")
    assert rig.c.at_hover_level() and not rig.c.below_hover_level()
    task = run(rig, CaptureTask(1, 0))       # alpha
    assert task.state is TaskStates.SUCCEEDED, task.result


def test_reset_to_stow_from_under_water_then_capture_from_stow(rig):
    assert rig.c.below_hover_level()
    task = run(rig, MoveNamedPoseTask("stow"))
    assert task.state is TaskStates.SUCCEEDED, task.result
    assert rig.c.at_a_named_pose("stow") and not rig.c.in_a_region("work")
    task = run(rig, CaptureTask(1, 2))
    assert task.state is TaskStates.SUCCEEDED, task.result


def test_reset_to_home_from_under_water(rig):
    task = run(rig, MoveNamedPoseTask("home"))
    assert task.state is TaskStates.SUCCEEDED, task.result
    assert rig.c.at_a_named_pose("home")


def test_cancel_in_the_middle_stops_the_arm_and_the_next_task_succeeds(rig):
    import time
    task = CaptureAllTask()
    rig.manager.submit_task(task)
    deadline = time.monotonic() + TIMEOUT
    # One tile captured and the next under way is the middle of the task (waiting for a second
    # capture cost another converge-and-capture cycle and asserted nothing more).
    seen = []     # the task's progress as it changes (set by the tree's ReportProgress leaves)
    while rig.manager.cgras.context.cursor() < 1 and time.monotonic() < deadline and not task.is_complete():
        if not seen or seen[-1] != task.progress:
            seen.append(task.progress)
        time.sleep(0.05)
    assert task.state is TaskStates.WORKING and rig.manager.cgras.context.cursor() >= 1
    assert wait_until_progress(task, 1)
    tiles = len(rig.scene.capture_order())
    assert seen[0] in (NO_PROGRESS, TaskProgress(0, tiles, "tile")), seen
    assert TaskProgress(0, tiles, "tile") in seen and task.progress.text == f"tile 1/{tiles}", (seen, task.progress)
    task.cancel()
    assert task.wait_for_completion(60) and task.state is TaskStates.CANCELLED
    assert rig.core.wait_until_at_rest(30)
    # The abort is asynchronous: a command cancelled while planning (the arm at rest) ends when
    # the planner notices, possibly after the task was already CANCELLED.
    assert rig.commander.wait_for_busy_end(30).name != "BUSY"
    nxt = run(rig, CaptureTask(2, 2))
    assert nxt.state is TaskStates.SUCCEEDED, nxt.result


def wait_until_progress(task, done, timeout=10.0):
    """The task's progress reaches `done` (the report comes a tick after the cursor advanced)."""
    import time
    deadline = time.monotonic() + timeout
    while task.progress.done < done and time.monotonic() < deadline:
        time.sleep(0.01)
    return task.progress.done >= done


def add_sim_box(core, name, size, T_world):
    """A box in the SIMULATED world only (planning does not know it), through the driver's
    public thread-safe API (built on the simulation thread)."""
    core.sim_driver.add_box(name, size, T_world).result(timeout=30)
    return name


def remove_sim_body(core, name):
    core.sim_driver.remove_body(name).result(timeout=30)


def test_raised_object_on_the_tank_floor_trips_the_range_finder_abort(rig):
    """An object on tile (0, 1) the planning scene does not know, 0.09 high, under the whole
    housing: at the submerged level the housing's lowest edge (0.083, on the +y side of the
    tip) would touch it. From the hover level the tilted beam passes beyond it (the beam meets
    z = 0.09 at 0.095 towards -y from the tip; the object reaches 0.076), so the range finder
    sees it only once the descent is under way: the abort must stop the arm mid-move, well above
    the object and with the lens still at least min_distance from it. Without the detection the
    descent ends in contact (protective stop)."""
    truth = rig.scene.cell.tank_true_pose()
    origin = rig.scene.tile(0, 1).origin_position            # the tip's x, y; the camera looks to -y
    height = 0.09
    y_min, y_max = origin[1] - 0.0764, origin[1] + 0.0636
    box = truth @ tf.make_transform((origin[0], (y_min + y_max) / 2, height / 2))
    hover, submerged = (rig.scene.lookup_z_level_pose(n) for n in ("hover", "submerged"))
    # Start from home, whatever the earlier tests left: the object must not appear on the arm.
    start = run(rig, MoveNamedPoseTask("home"))
    assert start.state is TaskStates.SUCCEEDED, start.result
    body = add_sim_box(rig.core, "raised_object", (0.12, y_max - y_min, height), box)
    try:
        task = run(rig, CaptureTask(0, 1))
        assert task.state is TaskStates.FAILED, task.result
        assert "RANGE-FINDER COLLISION DETECTION" in task.result and "distance" in task.result, task.result
        assert "cap_submerge" in task.result, task.result
        assert not os.path.exists(os.path.join(rig.out, task.id, "tile_0_1.png"))
        assert rig.core.wait_until_at_rest(30)
        z = rig.c.ee_xyzrpy_in_tank()[2]
        # Stopped during the descent (it had started: the beam only sees the object below
        # z = 0.30), far above the level where the housing would touch the object ...
        assert submerged + 0.05 < z < hover - 0.02, z
        # ... and the lens is still at least min_distance from it (no contact: the fixture).
        reading = rig.manager.cgras.context.range_reading()
        assert reading is not None and reading >= rig.scene.range_min_distance, reading
    finally:
        remove_sim_body(rig.core, body)
    task = run(rig, MoveNamedPoseTask("home"))
    assert task.state is TaskStates.SUCCEEDED, task.result


def test_the_predictive_range_check_uses_the_pose_at_the_readings_time(rig):
    """A reading is compared with where the arm was when it was taken: a stalled graph may deliver
    readings ahead of the joint states, and a new reading against an old (higher) pose would see the
    surface closer by the distance moved in between."""
    from cgras.tank_moves import DoMoveUpDown
    assert run(rig, MoveNamedPoseTask("home")).state is TaskStates.SUCCEEDED   # the manager idle after it
    put_arm(rig, (1, 1), "hover", "alpha")
    move = DoMoveUpDown("probe", arm_commander=rig.commander, conditions=rig.c, z_level_pose="submerged")
    move._descending, move._target_z = True, rig.scene.lookup_z_level_pose("submerged")
    then = rig.core.robot_time()
    at_hover = move.predicted_end_distance(0.3)
    assert at_hover is not None and move.predicted_end_distance(0.3, then) == pytest.approx(at_hover, abs=1e-6)
    # a reading stamped after the newest joint state: not judged until a joint state of its time is in
    assert move.predicted_end_distance(0.3, then + 1.0) is None
    # after 4 cm down, a reading stamped 'then' is still judged from the pose at 'then'
    outcome = rig.commander.move_displacement(0.0, 0.0, -0.04, wait=True)
    assert outcome.state.name == "SUCCEEDED", outcome
    rig.commander.reset_state()
    assert move.predicted_end_distance(0.3, then) == pytest.approx(at_hover, abs=2e-3)
    assert move.predicted_end_distance(0.3) > at_hover + 0.03       # the latest pose: 4 cm less to go
    put_arm(rig, (1, 1), "hover", "alpha")
    assert run(rig, MoveNamedPoseTask("home")).state is TaskStates.SUCCEEDED
