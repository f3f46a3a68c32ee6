"""The typed topics of the task servers (issue 15 item 3), without a master: the ROS-free
content of each (task status, tank calibration, pick report) to its message and back, NaN for
what is unknown, and every typed topic among the mission bags' topics."""
import math

import numpy as np
import pytest

from arm_commander.geometry import transforms as tf
from task_trees.manager.progress import TaskProgress
from task_trees.manager.task_service import TaskStatus


def test_task_status_to_message_and_back():
    from task_trees.ros.status_msg import progress_of, status_fields, status_message
    status = TaskStatus(task_id="CaptureAllTask-3", name="CaptureAllTask", state="WORKING", result="",
                        message="wrote tile_1_2.png", running_behaviour="all_capture", stamp=41.25,
                        progress=TaskProgress(5, 12, "tile"))
    msg = status_message(status, "goal-7")
    assert msg._type == "task_trees_pkg/TaskStatus" and msg.header.stamp.to_sec() == 41.25
    assert (msg.progress.done, msg.progress.total, msg.progress.unit, msg.progress.text) == (5, 12, "tile", "tile 5/12")
    assert status_fields(msg) == {**status.as_dict(), "goal_id": "goal-7"}
    rejected = status_message({"name": "Nope", "state": "INVALID", "result": "unknown task", "stamp": 2.0}, "g")
    assert rejected.task_id == "" and rejected.goal_id == "g" and rejected.progress.text == ""
    bad = msg.progress
    bad.done = 13                       # a publisher's bad count: nothing, rather than an exception
    assert progress_of(bad) == TaskProgress()


def _result():
    from cgras.calibration import CalibrationResult, TagDetection
    corners = np.array([[10.0, 20.0], [30.0, 20.0], [30.0, 40.0], [10.0, 40.0]])
    return CalibrationResult(True, "", np.eye(4), np.eye(4), (1, 2, 3), (1, 2, 3, 9), 0.42,
                             detections=tuple(TagDetection(i, corners + i) for i in (1, 2, 3, 9)),
                             image_path="/run/images/CalibrateTask-1/calibration.png")


def test_calibration_record_to_message_and_back():
    from cgras.calibration_report import calibration_record
    from cgras.ros.calibration_msg import calibration_message, calibration_of_message
    from cgras.scene import CGRASSceneModel
    scene = CGRASSceneModel.load()
    before = calibration_record(scene)
    assert not before.has_result and math.isnan(before.reprojection_error_px) and before.source
    msg = calibration_message(before, stamp=1.0)
    assert msg._type == "cgras_pkg/TankCalibration" and math.isnan(msg.reprojection_error_px)
    assert calibration_of_message(msg)["reprojection_error_px"] is None
    T = tf.xyzrpy_to_matrix([1.0, 0.2, 0.3, 0.01, -0.02, 1.2])
    scene.set_tank_pose(T, source="calibration: test")
    record = calibration_record(scene, _result())
    assert record.calibrated and record.success and record.tag_ids == (1, 2, 3)
    assert [(d.id, d.used) for d in record.detections] == [(1, True), (2, True), (3, True), (9, False)]
    assert record.detections[0].corners_px == (11.0, 21.0, 31.0, 21.0, 31.0, 41.0, 11.0, 41.0)
    back = calibration_of_message(calibration_message(record, stamp=2.0))
    assert np.allclose(back["tank_pose_matrix"], T, atol=1e-12) and back["source"] == "calibration: test"
    assert back["tag_ids"] == [1, 2, 3] and back["detected_ids"] == [1, 2, 3, 9]
    assert back["reprojection_error_px"] == pytest.approx(0.42) and back["image_path"].endswith("calibration.png")
    assert [d["used"] for d in back["detections"]] == [True, True, True, False] and back["frame"]
    failed = calibration_record(scene, type(_result())(False, "no AprilTags detected in the image"))
    assert failed.has_result and not failed.success and math.isnan(failed.reprojection_error_px)
    with pytest.raises(ValueError, match="4 \\(u, v\\) pairs, got 6"):
        from cgras.calibration_report import _corners
        _corners([1, 2, 3, 4, 5, 6])


def test_pick_report_to_message_and_back():
    from pickplace.pick_report import pick_report
    from pickplace.ros.report_msg import report_message, report_of_message
    from pickplace.targets import ObjectRecord
    records = [ObjectRecord(3, 1.5, "box", (0.06, 0.04, 0.03), picked=True, placed=True, grasp_attempts=2,
                            tracking_error_at_grasp=0.00125, ended=9.0),
               ObjectRecord(4, 2.0, "cylinder", (0.05, 0.05, 0.05), missed="out of reach", ended=3.0),
               ObjectRecord(5, 4.0)]
    report = pick_report(records)
    assert (report["detected"], report["picked"], report["placed"], report["missed"], report["grasp_attempts"]) == \
        (3, 1, 1, 1, 2)
    msg = report_message(report, stamp=10.0)
    assert msg._type == "pickplace_pkg/PickReport" and msg.placed == 1 and msg.objects[1].reason == "out of reach"
    assert math.isnan(msg.objects[1].tracking_error_at_grasp_mm) and math.isnan(msg.objects[2].ended)
    back = report_of_message(msg)
    assert back["objects"][0]["tracking_error_at_grasp_mm"] == pytest.approx(1.25)
    assert back["objects"][1]["tracking_error_at_grasp_mm"] is None and back["objects"][2]["ended"] is None
    assert {k: back[k] for k in ("detected", "picked", "placed", "missed", "grasp_attempts")} == \
        {k: report[k] for k in ("detected", "picked", "placed", "missed", "grasp_attempts")}
    assert back["objects"][0]["size"] == pytest.approx([0.06, 0.04, 0.03])


def test_every_typed_topic_is_in_the_mission_bags():
    from cgras.ros.mission import BAG_TOPICS as CGRAS_TOPICS
    from cgras.ros.mission_roles import BAG_TOPICS as CGRAS_ARM_TOPICS
    from pickplace.ros.mission import BAG_TOPICS as PICKPLACE_TOPICS
    from pickplace.ros.mission_roles import PickPlaceArmRole
    from task_trees.ros.mission_runner import ARM_BAG_TOPICS
    assert "task_status" in ARM_BAG_TOPICS
    assert {"task_status", "tank_calibration"} <= set(CGRAS_TOPICS) & set(CGRAS_ARM_TOPICS)
    assert {"task_status", "pick_report", "objects"} <= set(PICKPLACE_TOPICS) & set(PickPlaceArmRole(2, 0.1).bag_topics)
