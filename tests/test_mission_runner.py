"""The generic mission runner (task_trees.ros.mission_runner) and the pick-and-place summary's
per-object table, without a whole graph: node deaths fail a run, a graph that cannot start still
writes its summary naming why, the object table joins perception tracks and the tree's records."""
import json

import pytest

from pickplace.ros.mission import object_records
from task_trees.ros.mission_runner import MissionRunner, node_deaths, report_node_events


def test_node_deaths_fail_the_run_and_name_the_process():
    events = [{"process": "commander-3", "event": "died", "pid": 42, "exit_code": -9, "launch": "x"},
              {"process": "commander-3", "event": "restarted", "pid": None, "exit_code": None, "launch": "x"},
              {"process": "perception-5", "event": "exited", "pid": None, "exit_code": None, "launch": "x"}]
    assert [e["process"] for e in node_deaths(events)] == ["commander-3", "perception-5"]
    summary = {"errors": [], "succeeded": True}
    said = []
    report_node_events(summary, events, said.append, "demo mission")
    assert summary["succeeded"] is False and summary["node_events"] == events
    assert "commander-3" in summary["errors"][0] and "exit code -9" in summary["errors"][0]
    assert "restarted by roslaunch (1x)" in summary["errors"][0]
    assert "exited cleanly" in summary["errors"][1]
    assert said and said[0].startswith("demo mission: ")


@pytest.mark.ros
def test_a_graph_that_cannot_start_still_writes_its_summary(tmp_path):
    missing = tmp_path / "no_such.launch"
    said = []
    runner = MissionRunner(tmp_path / "run", missing, [("MoveNamedPoseTask", {"named_pose": "home"})],
                           settings={"speed": 1}, startup_timeout=10.0, log=said.append)
    summary = runner.run()
    assert summary["succeeded"] is False
    assert any("no_such.launch" in e and "does not exist" in e for e in summary["errors"]), summary["errors"]
    written = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert written["errors"] == summary["errors"] and written["speed"] == 1
    assert written["mission"] == [{"name": "MoveNamedPoseTask", "parameters": {"named_pose": "home"}}]
    assert written["bag"] is None and written["tree_picture"] == [] and written["tasks"] == []
    assert any(s.startswith("arm mission: ERROR") for s in said), said


def test_object_table_joins_tracks_and_the_trees_records():
    tracks = {3: {"first_seen": 1.5, "position": [0, 0, 0], "truth_id": 7},
              4: {"first_seen": 2.0, "position": [0, 0, 0], "truth_id": None}}
    report = {"objects": [
        {"id": 3, "picked": True, "placed": True, "missed": False, "reason": "", "grasp_attempts": 2,
         "tracking_error_at_grasp_mm": 1.25},
        {"id": 9, "picked": False, "placed": False, "missed": True, "reason": "out of reach", "grasp_attempts": 0,
         "tracking_error_at_grasp_mm": None}]}
    rows = {r["track_id"]: r for r in object_records(report, tracks)}
    assert sorted(rows) == [3, 4, 9]
    assert rows[3]["placed"] and rows[3]["truth_id"] == 7 and rows[3]["grasp_attempts"] == 2
    assert rows[3]["tracking_error_at_grasp_mm"] == 1.25
    assert rows[4]["detected"] and not rows[4]["picked"] and rows[4]["reason"] == "never handled by the tree"
    assert rows[9]["missed"] and rows[9]["reason"] == "out of reach" and rows[9]["truth_id"] is None
    assert object_records(None, {}) == []


def test_arm_roles_give_each_arm_its_applications_topics_and_refuse_unknown_arms(tmp_path):
    from cgras.ros.mission_roles import CGRASArmRole
    from mixed_cell.ros.mission import CGRAS_CELL, CGRAS_SCENE, mission_of
    from pickplace.ros.mission_roles import PickPlaceArmRole
    from task_trees.ros.arm_roles import ArmRole
    from task_trees.ros.multi_mission import MultiArmMissionRunner
    roles = {"arm1": CGRASArmRole(CGRAS_SCENE, CGRAS_CELL), "arm2": PickPlaceArmRole(4, 0.1)}
    runner = MultiArmMissionRunner(tmp_path, tmp_path / "x.launch", mission_of(4), roles=roles)
    topics = runner.bag_topics
    assert "/arm1/tank_calibration" in topics and "/arm1/sim/range_finder" in topics
    assert {"/arm2/objects", "/arm2/pick_report", "/arm2/ur_hardware_interface/io_states"} <= set(topics)
    assert topics.count("/conveyor/state") == 1 and "/sim/object_truth" in topics
    assert "/arm2/tank_calibration" not in topics
    assert topics.count("/tf") == 1
    assert runner.role("arm1") is roles["arm1"] and type(MultiArmMissionRunner(
        tmp_path, tmp_path / "x.launch", mission_of(4)).role("arm2")) is ArmRole
    # The CGRAS arm of the mixed cell images every tile (its scene names no share).
    assert len(roles["arm1"].scene.capture_order()) == 12
    with pytest.raises(ValueError, match=r"roles for \['arm3'\]"):
        MultiArmMissionRunner(tmp_path, tmp_path / "x.launch", mission_of(4), roles={"arm3": ArmRole()})
    with pytest.raises(ValueError, match="objects must be >= 1, got 0"):
        PickPlaceArmRole(0, 0.1)
    with pytest.raises(ValueError, match="belt_speed .* got nan"):
        PickPlaceArmRole(3, float("nan"))


def test_a_run_report_that_cannot_be_built_is_recorded_and_does_not_fail_the_mission(tmp_path):
    said = []
    run = tmp_path / "run"
    run.mkdir()
    (run / "mission.bag").write_text("not a bag")
    runner = MissionRunner(run, tmp_path / "x.launch", [("MoveNamedPoseTask", {"named_pose": "home"})],
                           log=said.append)
    runner.report_plugins = ("cgras.report:plugin",)
    runner.summary.update(succeeded=True)
    runner._build_report()
    [report] = runner.summary["report"]
    assert report["html"] == "report.html" and "not a readable bag" in report["error"], report
    assert runner.summary["succeeded"] is True and runner.summary["errors"] == []
    assert json.loads((run / "summary.json").read_text())["report"] == [report]
    assert any("run report report.html not written" in s for s in said), said


def test_a_multi_arm_run_reports_each_arm_from_its_namespace_with_its_roles_plugins(tmp_path):
    from cgras.ros.mission_roles import CGRASArmRole
    from mixed_cell.ros.mission import CGRAS_CELL, CGRAS_SCENE, mission_of
    from pickplace.ros.mission_roles import PickPlaceArmRole
    from task_trees.ros.multi_mission import MultiArmMissionRunner
    roles = {"arm1": CGRASArmRole(CGRAS_SCENE, CGRAS_CELL), "arm2": PickPlaceArmRole(4, 0.1)}
    runner = MultiArmMissionRunner(tmp_path, tmp_path / "x.launch", mission_of(4), roles=roles)
    parts = runner.report_parts()
    assert [(html.relative_to(tmp_path).as_posix(), ns, tuple(plugins)) for html, ns, plugins, _ in parts] == [
        ("arm1/report.html", "arm1", ("cgras.report:plugin",)),
        ("arm2/report.html", "arm2", ("pickplace.report:plugin",))]
    assert parts[0][3]["mission"] == runner.summary["mission"]["arm1"]
    assert MissionRunner(tmp_path, tmp_path / "x.launch", []).summary["report_plugins"] == []
