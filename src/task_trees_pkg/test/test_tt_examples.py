"""The task_trees example programs (src/task_trees_pkg/examples/task_trees_examples) on the
in-process core, on the UR10 and on the Panda: one core per robot; every move behaviour in a
subclassed task manager, and a subclassed task manager with a priority branch (a task submitted
while the priority branch is idle runs to SUCCEEDED; the raised branch preempts and moves; a
task afterwards runs to SUCCEEDED). The ROS core: src/arm_commander_pkg/test/examples_ros.test.
"""
from __future__ import annotations

import ast
import importlib
import subprocess
import sys
import time
from pathlib import Path

import pytest

import task_trees.behaviours.move as move_library
from arm_commander_examples import common
from task_trees.scene.model import TaskSceneModel
from task_trees_examples.common import load_task_scene, run_manager_with, task_scene_path
from task_trees_examples.run_all import DEFAULT, EXAMPLES

VELOCITY_SCALING = 0.5


@pytest.fixture(scope="module", params=common.ROBOTS)
def robot_commander(request):
    site = common.load_site(request.param)
    args = common.parser("test").parse_args(["--robot", request.param, "--real-time-factor", "5"])
    commander = common.make_commander(args, site)
    yield request.param, commander, site
    commander.abort_move(wait=True)
    commander.core.shutdown()


@pytest.mark.parametrize("name", DEFAULT)
def test_task_trees_example_runs_and_checks_its_tasks(robot_commander, name):
    robot, commander, site = robot_commander
    t0 = time.monotonic()
    status = run_manager_with(EXAMPLES[name], commander, site, VELOCITY_SCALING)
    print(f"{robot} {name}: {time.monotonic() - t0:.1f} s wall")
    assert status == 0, f"example {name} on the {robot} failed (see the log above)"


def test_the_published_api_version_runs_once_the_base_class_exists(robot_commander):
    published = importlib.import_module("task_trees_examples.priority_manager_published")
    if published.MISSING:
        pytest.skip(published.MISSING + " (tt-manager part of issue 11)")
    robot, commander, site = robot_commander
    assert run_manager_with(EXAMPLES["priority_manager_published"], commander, site, VELOCITY_SCALING) == 0


def test_the_published_api_version_exits_2_naming_what_is_missing():
    published = importlib.import_module("task_trees_examples.priority_manager_published")
    if not published.MISSING:
        pytest.skip("the published base class exists")
    proc = subprocess.run([sys.executable, "-m", "task_trees_examples.priority_manager_published"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "TaskTreesManager" in proc.stderr, proc.stderr[-2000:]


@pytest.mark.parametrize("robot", common.ROBOTS)
def test_the_task_scene_files_are_read_from_the_published_format(robot):
    scene = load_task_scene(robot)
    site = common.load_site(robot)
    assert "stow" in scene.named_poses and "area_1" in scene.objects
    assert list(scene.position("start")) == pytest.approx(site.start[:3])
    # the file itself is in the published format: everything under scenes.root / scenes.<sub>.link
    raw = TaskSceneModel.read_file(str(task_scene_path(robot)))
    assert set(raw) == {"scenes"} and raw["scenes"]["area_1"]["link"]["type"] == "box"


def test_the_example_uses_every_move_behaviour():
    behaviours = {n for n in dir(move_library) if n.startswith("Do") and isinstance(getattr(move_library, n), type)}
    source = (Path(EXAMPLES["move_behaviours"].__code__.co_filename)).read_text()
    used = {n.func.id for n in ast.walk(ast.parse(source)) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    assert behaviours <= used, f"move_behaviours.py does not use {sorted(behaviours - used)}"
