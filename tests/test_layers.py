"""Architecture rule 1: ROS lives at the edges only.

Imports every module of the ROS-free layers (planning library, simulation core, commander
state machine and in-process core, task_trees core, scene models, CGRAS logic) in a fresh
interpreter in which `rospy` and the generated message packages cannot be imported. A module
that pulls ROS in fails with the import chain in the message.
"""
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC_DIRS = {
    "arm_commander": ROOT / "src/arm_commander_pkg/src/arm_commander",
    "task_trees": ROOT / "src/task_trees_pkg/src/task_trees",
    "cgras": ROOT / "src/cgras_pkg/src/cgras",
}
# Modules allowed to talk ROS: thin node modules and the ROS core of the commander.
ROS_EDGE_PARTS = ("ros", "node", "nodes")


def _ros_free_modules():
    modules = []
    for path in SRC_DIRS.values():
        for py in sorted(path.rglob("*.py")):
            rel = py.relative_to(path.parent).with_suffix("")
            parts = rel.parts
            if any(p.startswith("ros") or p.endswith("_ros") or p in ROS_EDGE_PARTS for p in parts[1:]):
                continue
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules.append(".".join(parts))
    return modules


MODULES = _ros_free_modules()

BLOCKER = r'''
import importlib, importlib.abc, sys, traceback
BLOCKED = ("rospy", "roslib", "rosgraph", "actionlib", "tf2_ros", "rosbag",
           "std_msgs", "sensor_msgs", "geometry_msgs", "trajectory_msgs", "visualization_msgs",
           "arm_commander_pkg", "task_trees_pkg")
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"ROS module {name!r} imported by a ROS-free layer")
        return None
sys.meta_path.insert(0, Block())
failed = []
for mod in sys.argv[1:]:
    try:
        importlib.import_module(mod)
    except Exception:
        failed.append(mod + ":\n" + traceback.format_exc(limit=8))
if failed:
    print("\n".join(failed))
    sys.exit(1)
'''


def test_there_are_ros_free_modules_to_check():
    assert "arm_commander" in MODULES and "task_trees" in MODULES and "cgras" in MODULES


@pytest.mark.parametrize("package", sorted(SRC_DIRS))
def test_ros_free_layers_import_without_ros(package):
    mods = [m for m in MODULES if m.split(".")[0] == package]
    proc = subprocess.run([sys.executable, "-c", BLOCKER, *mods], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
