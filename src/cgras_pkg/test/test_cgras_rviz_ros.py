"""RViz against a running CGRAS graph (issue 15 item 4), for real: Xvfb on a free display, the
CGRAS graph (sim driver faster than real time, state publisher, commander, task server) from
launch/cgras.launch with rviz:=true and config/rviz/cgras.rviz, the viewer being rviz_check (the
RViz main window of librviz, initialised with the configuration as `rviz -d` is, reporting each
display's status list: RViz's own "Status: Ok / Warn / Error").

The test gives every display something to show (a capture for the camera image, a named-pose
task for the planned path and the task status), then lets rviz_check settle and report: every
display Ok, the screenshot (saved in the test's run folder) not blank.
"""
from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]
CONFIG = REPO / "config" / "rviz" / "cgras.rviz"
DISPLAYS = {"Grid", "RobotModel", "TF", "Scene objects", "Planned path", "Task status", "Range finder",
            "Camera image"}

pytestmark = [pytest.mark.ros, pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("rviz")),
                                                  reason="needs Debian's rviz and xvfb (scripts/setup.sh)")]

#: a ROS client in its own process: the planned-path and task-status markers as JSON
MARKERS_PROBE = r'''
import json, time, rospy
from visualization_msgs.msg import Marker
rospy.init_node("rviz_test_probe", anonymous=True)
path = rospy.wait_for_message("/commander/planned_path_marker", Marker, timeout=30)
texts = []
sub = rospy.Subscriber("/task_status_marker", Marker, lambda m: texts.append(m.text))
deadline = time.monotonic() + 30   # the status after the task's result (republished every second)
while not any("SUCCEEDED" in t for t in texts) and time.monotonic() < deadline:
    time.sleep(0.1)
print(json.dumps({"path_points": len(path.points), "path_frame": path.header.frame_id,
                  "status_text": texts[-1] if texts else ""}))
'''


@pytest.fixture()
def xvfb():
    """Xvfb on a display it picks itself (-displayfd: no race for a free number)."""
    read, write = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    os.close(write)
    try:
        with os.fdopen(read) as f:
            number = f.readline().strip()
        assert number.isdigit(), f"Xvfb gave no display number (exit code {proc.poll()})"
        yield f":{number}"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _run(cmd, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def _wait_for_file(path: pathlib.Path, timeout: float, session) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f"no {path.name} within {timeout} s"
        session._check_alive()
        time.sleep(0.5)


def test_rviz_shows_every_display_of_the_cgras_config(tmp_path, monkeypatch, xvfb):
    from arm_commander.ros.session import RosSession

    run = tmp_path / "run"
    run.mkdir()
    go = run / "scene_ready"
    monkeypatch.setenv("DISPLAY", xvfb)
    monkeypatch.setenv("ROS_LOG_DIR", str(tmp_path / "log"))
    with RosSession(log_dir=run / "logs", startup_timeout=60.0) as ros:
        ros.launch(REPO / "launch" / "cgras.launch", rviz="true", rviz_viewer="rviz_check",
                   rviz_config=str(CONFIG), real_time_factor="4.0", output_dir=str(run / "cgras"),
                   rviz_args=f"--report-dir {run} --after {go} --settle 2 --timeout 75")
        ros.wait_for_service("/sim/camera/capture", 60.0)
        capture = _run(["rosservice", "call", "/sim/camera/capture"], 30.0)
        assert capture.returncode == 0 and "success: True" in capture.stdout, capture.stdout + capture.stderr
        move = _run(["rosrun", "task_trees_pkg", "task_client", "MoveNamedPoseTask", '{"named_pose": "home"}',
                     "--timeout", "60", "--connect-timeout", "60", "--quiet"], 90.0)
        assert move.returncode == 0, move.stdout[-2000:] + move.stderr[-2000:]
        markers = _run([sys.executable, "-c", MARKERS_PROBE], 60.0)
        assert markers.returncode == 0, markers.stdout[-2000:] + markers.stderr[-2000:]
        go.touch()   # the scene is set: rviz_check may settle and report
        _wait_for_file(run / "report.json", 90.0, ros)
        report = json.loads((run / "report.json").read_text())

    shown = json.loads(markers.stdout.strip().splitlines()[-1])
    assert shown["path_points"] >= 2 and shown["path_frame"] == "world", shown
    assert "MoveNamedPoseTask" in shown["status_text"] and "SUCCEEDED" in shown["status_text"], shown
    levels = {d["name"]: d["level"] for d in report["displays"]}
    assert set(levels) == DISPLAYS, levels
    bad = [d for d in report["displays"] if d["level"] != "Ok"]
    assert report["all_ok"] and not bad, json.dumps(bad, indent=1)
    by_name = {d["name"]: d for d in report["displays"]}
    assert by_name["RobotModel"]["entries"].get("URDF") == "URDF parsed OK", by_name["RobotModel"]
    assert "messages received" in by_name["Range finder"]["entries"]["Topic"], by_name["Range finder"]
    assert "images received" in by_name["Camera image"]["entries"]["Image"], by_name["Camera image"]

    import cv2
    shot = cv2.imread(report["screenshot"])
    assert shot is not None and shot.shape[:2] == (800, 1280), report["screenshot"]
    assert float(shot.std()) > 10.0, f"screenshot nearly uniform (std {shot.std():.1f})"
    assert len(np.unique(shot.reshape(-1, 3), axis=0)) > 200, "screenshot has hardly any colours"
    assert pathlib.Path(report["screenshot"]).parent == run
