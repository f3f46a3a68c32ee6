"""The task_trees example programs (src/task_trees_pkg/examples/task_trees_examples) on the
in-process core: one core per robot. On the UR10 every example: every move behaviour in a
TaskTreesManager subclass, a subclassed task manager with a priority branch (ours and the
published API: a task submitted while the priority branch is idle runs to SUCCEEDED; the raised
branch preempts and moves; a task afterwards runs to SUCCEEDED) and the guarded manager's
e-stop; on the Panda the published priority-branch program. The ROS core:
src/arm_commander_pkg/test/examples_ros.test.
"""
from __future__ import annotations

import ast
import time
from pathlib import Path

import pytest

import task_trees.behaviours.move as move_library
from arm_commander_examples import common
from task_trees.scene.model import TaskSceneModel
from task_trees_examples.common import load_task_scene, run_manager_with, task_scene_path
from task_trees_examples.run_all import EXAMPLES

VELOCITY_SCALING = 0.5
#: What runs on each robot (move_behaviours, the longest, on one robot only).
CASES = [("ur10", name) for name in EXAMPLES] + [("panda", "priority_manager_published")]


@pytest.fixture(scope="module", params=common.ROBOTS)
def robot_commander(request):
    site = common.load_site(request.param)
    args = common.parser("test").parse_args(["--robot", request.param, "--real-time-factor", "5"])
    commander = common.make_commander(args, site)
    yield request.param, commander, site
    commander.abort_move(wait=True)
    commander.core.shutdown()


@pytest.mark.parametrize("robot_commander, name", CASES, indirect=["robot_commander"])
def test_task_trees_example_runs_and_checks_its_tasks(robot_commander, name):
    robot, commander, site = robot_commander
    t0 = time.monotonic()
    status = run_manager_with(EXAMPLES[name], commander, site, VELOCITY_SCALING)
    print(f"{robot} {name}: {time.monotonic() - t0:.1f} s wall")
    assert status == 0, f"example {name} on the {robot} failed (see the log above)"


@pytest.mark.parametrize("robot_commander", ["ur10"], indirect=True)
def test_a_scene_cylinder_reaches_the_commander_with_its_radius_and_length(robot_commander):
    # apply_to_commander passed (height, radius) where add_cylinder_to_scene takes (radius, length)
    _, commander, site = robot_commander
    scene = TaskSceneModel({"objects": {"the_post": {"type": "cylinder", "radius": 0.02, "height": 0.3,
                                                     "xyz": site.offset(-2, -2, -2)}}})
    try:
        assert scene.apply_to_commander(commander) == ["the_post"]
        info = commander.core.get_object("the_post")
        assert info.shape == "cylinder" and info.dimensions == pytest.approx((0.02, 0.3))
    finally:
        commander.reset_world()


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
