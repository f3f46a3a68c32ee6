"""Architecture rules, keyed on the folders.

1. ROS lives at the edges only: every module outside a ``ros/`` folder (planning library,
   simulation core, geometry/validation kernel, commander API and moves, in-process core,
   task_trees core, scene models, CGRAS logic) imports in a fresh interpreter in which
   `rospy` and the generated message packages cannot be imported. A module that pulls ROS in
   fails with the import chain in the message.
2. The folders are the layers: each folder of `arm_commander` imports only the folders below it
   (static imports, so a lazy import inside a function counts too); the ROS client core never
   imports the node's modules; the generic packages never import an application; task_trees'
   core sees the commander only through its API.
3. The old ``ros_*`` file-name prefix is gone: a ROS edge is a module under a ``ros/`` folder.
"""
import ast
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC_DIRS = {
    "arm_commander": ROOT / "src/arm_commander_pkg/src/arm_commander",
    "task_trees": ROOT / "src/task_trees_pkg/src/task_trees",
    "cgras": ROOT / "src/cgras_pkg/src/cgras",
    "pickplace": ROOT / "src/pickplace_pkg/src/pickplace",
    "mixed_cell": ROOT / "src/mixed_cell_pkg/src/mixed_cell",
}
# The folder that holds every ROS edge of a package (arm_commander/ros/, sim/ros/, task_trees/ros/, ...).
ROS_FOLDER = "ros"


def _ros_free_modules():
    modules = []
    for path in SRC_DIRS.values():
        for py in sorted(path.rglob("*.py")):
            rel = py.relative_to(path.parent).with_suffix("")
            parts = rel.parts
            if ROS_FOLDER in parts[1:-1]:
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
           "moveit_msgs", "object_recognition_msgs", "shape_msgs", "arm_commander_pkg", "task_trees_pkg",
           "pickplace_pkg")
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
    assert {"arm_commander", "task_trees", "cgras", "pickplace"} <= {m.split(".")[0] for m in MODULES}


@pytest.mark.parametrize("package", sorted(SRC_DIRS))
def test_ros_free_layers_import_without_ros(package):
    mods = [m for m in MODULES if m.split(".")[0] == package]
    proc = subprocess.run([sys.executable, "-c", BLOCKER, *mods], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr


# ------------------------------------------------------------------ rule 2: folders are layers
# Which arm_commander folders each (ROS-free) arm_commander folder may import.
ALLOWED = {
    "validation": set(),
    "geometry": {"validation"},
    "planning": {"geometry", "validation"},
    "cell": {"geometry", "validation", "planning"},
    "api": {"geometry", "validation"},
    # The published helper modules (arm_commander.tools.*): over the API's pose types.
    "tools": {"api", "geometry", "validation"},
    "sim": {"cell", "geometry", "validation"},
    "moves": {"api", "cell", "geometry", "planning", "validation"},
    "inprocess": {"api", "cell", "geometry", "moves", "planning", "sim", "validation"},
    # The commander node and the ROS client core: everything but the in-process core.
    "ros": {"api", "cell", "geometry", "moves", "planning", "validation"},
}
TOP_LEVEL_MODULES = {"__init__", "workspace_venv"}


def _imports(path: pathlib.Path):
    """Every module name imported by a source file (absolute imports; the workspace uses no others)."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
            for alias in node.names:
                yield f"{node.module}.{alias.name}"
        elif isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)


def _sources(package: str):
    base = SRC_DIRS[package]
    return [(py, py.relative_to(base).parts) for py in sorted(base.rglob("*.py"))]


def test_every_arm_commander_module_is_in_a_layer_folder():
    stray = [str(py) for py, parts in _sources("arm_commander")
             if len(parts) == 1 and py.stem not in TOP_LEVEL_MODULES]
    assert not stray, f"modules outside the layer folders: {stray}"
    folders = {parts[0] for _, parts in _sources("arm_commander") if len(parts) > 1}
    assert folders == set(ALLOWED), f"folders without a layer rule: {folders ^ set(ALLOWED)}"


def test_arm_commander_folders_import_only_the_layers_below():
    bad = []
    for py, parts in _sources("arm_commander"):
        if len(parts) == 1:
            continue
        layer = parts[0]
        allowed = ALLOWED[layer] | {layer}
        if layer == "sim" and ROS_FOLDER in parts[1:-1]:
            allowed = allowed | {"sim"}
        for mod in _imports(py):
            p = mod.split(".")
            if p[0] == "arm_commander" and len(p) > 1 and p[1] in ALLOWED and p[1] not in allowed:
                bad.append(f"{py.relative_to(ROOT)} ({layer}) imports {mod}")
    assert not bad, "imports against the layer order:\n" + "\n".join(sorted(set(bad)))


def test_the_ros_client_core_does_not_import_the_node():
    client = [py for py, parts in _sources("arm_commander")
              if parts[0] == ROS_FOLDER and (py.stem.startswith("client") or py.stem in
                                             ("convert", "move_convert", "scene_convert", "names", "errors"))]
    assert any(py.stem == "client_core" for py in client)
    bad = [f"{py.name} imports {mod}" for py in client for mod in _imports(py)
           if mod.startswith(("arm_commander.ros.node", "arm_commander.ros.trajectory_client"))]
    assert not bad, bad


def test_generic_packages_import_no_application_and_task_trees_sees_only_the_commander_api():
    bad = []
    for package in ("arm_commander", "task_trees"):
        for py, parts in _sources(package):
            for mod in _imports(py):
                top = mod.split(".")[0]
                if top in SRC_DIRS and top not in ("arm_commander", "task_trees"):
                    bad.append(f"{py.relative_to(ROOT)} imports the application module {mod}")
                if (package == "task_trees" and ROS_FOLDER not in parts[:-1] and top == "arm_commander"
                        and mod.split(".")[1] not in ("api", "geometry", "validation")):
                    bad.append(f"{py.relative_to(ROOT)} imports {mod} (task_trees' core sees only the API)")
    assert not bad, "\n".join(sorted(set(bad)))


#: Cells of several applications: they may use the applications they combine (and nothing else
#: may use them).
CELLS = ("mixed_cell",)


def test_applications_import_no_other_application():
    """pickplace is built on the public platform APIs alone: it never reaches into cgras (nor back);
    a cell of applications (mixed_cell) uses them, none of them uses it."""
    apps = [p for p in SRC_DIRS if p not in ("arm_commander", "task_trees") + CELLS]
    bad = [f"{py.relative_to(ROOT)} imports {mod}" for app in apps for py, _ in _sources(app)
           for mod in _imports(py) if mod.split(".")[0] in (*apps, *CELLS) and mod.split(".")[0] != app]
    assert not bad, "\n".join(sorted(set(bad)))


# ------------------------------------------------------------------ rule 3: no file-name layers
def test_no_ros_prefixed_modules_outside_ros_folders():
    bad = [str(py.relative_to(ROOT)) for package in SRC_DIRS for py, parts in _sources(package)
           if py.stem.startswith("ros_") and ROS_FOLDER not in parts[:-1]]
    assert not bad, f"ROS edges belong under a ros/ folder: {bad}"
