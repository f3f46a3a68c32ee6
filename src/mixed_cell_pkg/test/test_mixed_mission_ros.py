"""The mixed cell over ROS, end to end but short: launch/cell_mixed.launch on a private master
(one sim driver hosting both arms, the workspace arbiter, both commanders, task servers, the
perception), arm1 calibrating the tank while arm2 picks two objects off the belt, both at once
(`mixed_cell.ros.mission` with a shorter mission). Every wait is the runner's, bounded; no
assertion is about how long something took."""
from __future__ import annotations

import json

import pytest

from mixed_cell.ros.mission import run_mixed_mission


@pytest.mark.ros
def test_both_applications_run_at_once_in_one_world(tmp_path):
    missions = {"arm1": (("CalibrateTask", {}),), "arm2": (("PickAllTask", {"count": 2}),)}
    said = []
    summary = run_mixed_mission(tmp_path / "run", objects=2, spawn_interval=6.0, real_time_factor=1.0,
                                missions=missions, task_timeout=400.0, log=said.append)
    assert summary["succeeded"], (summary["errors"], said[-20:])
    arm1, arm2 = summary["arms"]["arm1"], summary["arms"]["arm2"]
    assert arm1["calibration"]["within_tolerance"] and arm1["tasks"][0]["state"] == "SUCCEEDED"
    assert arm2["totals"]["placed"] == 2 and arm2["conveyor"]["in_bin"] == 2 and arm2["conveyor"]["rejected"] == 0
    # Both at once: arm2's task began before arm1's ended.
    assert arm2["mission_sim_start"] < arm1["mission_sim_start"] + arm1["mission_sim_duration"]
    assert summary["protective_stops"] == [] and summary["arm_distance"]["min_distance_m"] > 0.5
    written = json.loads((tmp_path / "run" / "arm2" / "summary.json").read_text())
    assert written["arm"] == "arm2" and written["totals"]["placed"] == 2
    assert arm2["tree_picture"] and arm1["tree_picture"]
    # The progress each arm's runner saw as feedback, in the summary: [sim s, text] per change.
    progress = arm2["tasks"][0]["progress"]
    assert progress[-1][1] == "object 2/2" and [t for t, _ in progress] == sorted(t for t, _ in progress), progress
    assert written["tasks"][0]["progress"] == progress
    assert arm1["calibration_images"] == [f for f in arm1["calibration_images"] if f.endswith("calibration.png")]
    assert len(arm1["calibration_images"]) == 1 and not arm1["images"]      # no tile captured by this mission
    # The bag: each arm's typed topics with their types.
    import rosbag
    with rosbag.Bag(str(tmp_path / "run" / "mission.bag")) as bag:
        types = {t: i.msg_type for t, i in bag.get_type_and_topic_info().topics.items()}
        reports = [m for _, m, _ in bag.read_messages(topics=["/arm2/pick_report"])]
        calibrations = [m for _, m, _ in bag.read_messages(topics=["/arm1/tank_calibration"])]
    assert types["/arm1/task_status"] == types["/arm2/task_status"] == "task_trees_pkg/TaskStatus"
    assert types["/arm1/tank_calibration"] == "cgras_pkg/TankCalibration"
    assert types["/arm2/pick_report"] == "pickplace_pkg/PickReport"
    assert types["/arm2/objects"] == "pickplace_pkg/DetectedObjects"
    assert reports[-1].placed == 2 and calibrations[-1].success and calibrations[-1].detections
    # Each arm's run report draws its joint limits and end-effector path: the summary names each
    # arm's robot config (its commander's ~robot_config; the prefixed joints match no plain config).
    for arm in ("arm1", "arm2"):
        tool = "camera" if arm == "arm1" else "suction"
        assert summary["arms"][arm]["robot_config"].endswith(f"{arm}_ur10_{tool}.yaml"), summary["arms"][arm]
        record = json.loads((tmp_path / "run" / arm / "report.json").read_text())
        sections = {s["title"]: s for s in record["sections"]}
        assert not sections["End-effector path"]["empty"], (arm, record["notes"], record["errors"])
        assert any("summary.json robot_config" in n for n in record["notes"]), record["notes"]
