"""The commander node's ``~frame_prefix`` on a real roscore: two commanders (arm1, arm2, the
prefixed UR10s of config/robots/multi) loading the same cell put ``arm1_<frame>`` and
``arm2_<frame>`` on /tf, never the bare ``<frame>``, and register the prefixed names; the ROS
client core's FrameView (with the prefix the node reports, as RosCore) reads them back in the
commander's own names and looks the frames up through tf2. No driver is needed: the node
broadcasts its frames from the start. The client is frame_prefix_probe.py in its own process.
"""
from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import time

import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]
PROBE = HERE / "frame_prefix_probe.py"

pytestmark = pytest.mark.ros

CELL = """root: world
frames:
  - {name: fixture, pose: [0.75, 1.2, 0.4, 0, 0, 0]}
  - {name: plate, parent: fixture, pose: [0, 0, 0.1, 0, 0, 0]}
objects:
  - {name: table, frame: fixture, box: [0.4, 0.4, 0.02]}
  - {name: ball, sphere: {radius: 0.05}, pose: [0.75, -1.2, 0.05, 0, 0, 0]}
"""
OWN = {"fixture", "plate", "table", "ball"}


@pytest.fixture(scope="module")
def two_commanders(tmp_path_factory):
    from arm_commander.ros.session import RosSession

    tmp = tmp_path_factory.mktemp("frame_prefix")
    cell = tmp / "cell.yaml"
    cell.write_text(CELL)
    t0 = time.monotonic()
    with RosSession(log_dir=tmp / "session", startup_timeout=120.0) as ros:
        for arm in ("arm1", "arm2"):
            ros.launch(REPO / "launch" / "commander.launch", name=f"{arm}_commander", namespace=arm,
                       robot_config=str(REPO / "config" / "robots" / "multi" / f"{arm}_ur10_camera.yaml"),
                       scene_config=str(cell), frame_prefix=f"{arm}_", use_sim_time="false",
                       respawn="false", named_poses_dirs=str(tmp / "poses"))
        spec = [["/arm1/commander", "plate"], ["/arm2/commander", "plate"]]
        proc = subprocess.run([sys.executable, str(PROBE), json.dumps(spec)], capture_output=True, text=True,
                              timeout=240)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        print(f"two commanders up and probed in {time.monotonic() - t0:.1f} s")
        yield json.loads(proc.stdout.strip().splitlines()[-1])


def test_tf_carries_each_commanders_frames_prefixed_and_never_bare(two_commanders):
    tf = two_commanders["tf"]
    for arm in ("arm1", "arm2"):
        assert {f"{arm}_{n}" for n in OWN} <= set(tf), sorted(tf)
        assert tf[f"{arm}_plate"] == [f"{arm}_fixture"]      # a frame on a frame: both prefixed
        assert tf[f"{arm}_fixture"] == ["world"] and tf[f"{arm}_ball"] == ["world"]
    assert not OWN & set(tf), f"bare frames on /tf: {sorted(OWN & set(tf))}"
    assert all(len(parents) == 1 for parents in tf.values()), tf   # no frame with two parents


def test_client_reads_the_registry_in_own_names_and_finds_the_frames(two_commanders):
    for arm in ("arm1", "arm2"):
        seen = two_commanders["commanders"][f"/{arm}/commander"]
        assert seen["prefix"] == f"{arm}_"
        assert OWN <= set(seen["registry"]), seen["registry"]
        assert seen["registry"]["plate"] == "fixture" and seen["registry"]["table"] == "world"
        assert seen["transform"] is not None, f"{arm}: tf2 lookup of 'plate' through its prefixed name failed"
        assert np.allclose(np.asarray(seen["transform"])[:3, 3], [0.75, 1.2, 0.5])
