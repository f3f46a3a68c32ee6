"""The compiled batch check of the coal backend (collision/edge_batch.py, csrc/edge_batch.cpp)
gives the same answers as the Python check (coal's broad phase per state) on states and motions
near obstacles: world boxes, cylinders and spheres, workspace bounds, an attached box; and the
backend falls back to the Python check when the geometry does not qualify (a mesh)."""
from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from arm_commander.planning.collision.edge_batch import EdgeBatch, library_path
from arm_commander.planning.constraints import ConstraintChecker
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.planner import JointGoal, MotionPlanner, PlannerOptions, StateChecker
from test_planning_planner import Q_OVER_TANK


@contextlib.contextmanager
def python_check(backend):
    """The backend's Python check (its broad phase per state) while inside."""
    batch = backend.edge_batch
    backend.edge_batch = None
    try:
        yield
    finally:
        backend.edge_batch = batch


def cluttered(scene, robot):
    """The cell plus a cylinder, a sphere, workspace bounds and a box held by the camera, all
    within reach of the arm around the configuration over the tank."""
    tip = robot.frame_pose(Q_OVER_TANK)[:3, 3]
    scene.add_cylinder("post", 0.04, 0.6, [tip[0] + 0.25, tip[1], tip[2], 0.5, 0.3, 0.0])  # tilted
    scene.add_sphere("ball", 0.08, [tip[0], tip[1] + 0.3, tip[2] + 0.1, 0.0, 0.0, 0.0])
    scene.set_workspace_bounds((-1.2, -1.2, -0.1), (1.2, 1.2, 1.6))
    scene.add_attached_object("probe", _box(0.03, 0.03, 0.2), pose=np.eye(4))
    return scene


def _box(*size):
    from arm_commander.planning.collision.shapes import Box

    return Box(tuple(size))


def near_states(robot, rng, count, spread=0.6):
    """Random states around the configuration over the tank (near the cell's obstacles)."""
    return np.array([Q_OVER_TANK + rng.uniform(-spread, spread, robot.nq) for _ in range(count)])


def test_the_library_is_built_and_used_on_the_cell(scene):
    assert library_path() is not None, "scripts/setup.sh builds devel/lib/libarm_commander_edge_batch.so"
    assert scene.backend.edge_batch is not None


def test_batch_states_agree_with_the_python_check(scene, robot):
    backend = cluttered(scene, robot).backend
    assert backend.edge_batch is not None  # rebuilt with the new bodies, still qualifying
    states = near_states(robot, np.random.default_rng(3), 3000)
    batch = [backend.in_collision(q) for q in states]
    with python_check(backend):
        python = [backend.in_collision(q) for q in states]
    assert batch == python
    assert 0.2 < np.mean(python) < 0.8  # near obstacles: both answers are common
    pairs = {pair for q in states[np.array(python)][:300] for pair in scene.is_state_valid(q).colliding_pairs}
    names = {name for pair in pairs for name in pair}
    assert {"post", "ball", "probe"} & names and any(n.startswith("workspace_bounds") for n in names)


def test_batch_motions_agree_with_the_python_check(scene, robot):
    backend = cluttered(scene, robot).backend
    rng = np.random.default_rng(5)
    starts = near_states(robot, rng, 400)
    ends = starts + rng.normal(0.0, 0.4, starts.shape)
    colliding = 0
    for a, b in zip(starts, ends, strict=True):
        n = int(rng.integers(1, 60))
        states = a + (np.arange(1, n + 1) / n)[:, None] * (b - a)
        batch = (backend.first_collision(states), backend.first_collision_on_segment(a, b, n))
        with python_check(backend):
            python = (backend.first_collision(states), backend.first_collision_on_segment(a, b, n))
        assert batch == python == (python[0], python[0]), (a, b, n)
        colliding += python[0] >= 0
    assert 100 < colliding < 350


def test_a_state_checker_gives_the_same_bad_states(scene, robot):
    cluttered(scene, robot)
    rng = np.random.default_rng(9)
    starts = near_states(robot, rng, 150, spread=0.4)
    ends = starts + rng.normal(0.0, 0.5, starts.shape)
    constraints = ConstraintChecker(robot, None)
    batch_checker = StateChecker(scene, constraints)
    batch = [batch_checker.first_invalid_on_segment(a, b) for a, b in zip(starts, ends, strict=True)]
    motions = [batch_checker.motion_free(a, b) for a, b in zip(starts, ends, strict=True)]
    with python_check(scene.backend):
        checker = StateChecker(scene, constraints)
        python = [checker.first_invalid(checker.segment_states(a, b)) for a, b in zip(starts, ends, strict=True)]
        expected = [None if k < 0 else checker.segment_states(a, b)[k] for k, a, b in zip(python, starts, ends,
                                                                                           strict=True)]
    for got, want in zip(batch, expected, strict=True):
        assert (got is None) == (want is None)
        if want is not None:
            assert np.array_equal(got, want)  # the very state of the dense interpolation
    assert motions == [k < 0 for k in python]
    assert sum(k >= 0 for k in python) >= 30


def test_planned_paths_with_the_batch_check_are_valid(scene, robot):
    cluttered(scene, robot)
    planner = MotionPlanner(scene, PlannerOptions(seed=4))
    rng = np.random.default_rng(2)
    planned = 0
    for goal in near_states(robot, rng, 12, spread=0.8):
        if not scene.is_state_valid(goal).valid:
            continue
        result = planner.plan(Q_OVER_TANK, JointGoal(goal), time_limit=0.5)
        if not result.success:  # some goals are boxed in by the bounds and the probe
            continue
        planned += 1
        with python_check(scene.backend):
            checker = StateChecker(scene, ConstraintChecker(robot, None))
            assert checker.check_path(result.path)[0] == -1
    assert planned >= 3


def test_a_mesh_in_the_world_falls_back_to_the_python_check(scene, robot):
    mesh = Path(pybullet_data.getDataPath()) / "cube.obj"
    scene.add_mesh("crate", str(mesh), np.eye(4), scale=(0.1, 0.1, 0.1))
    assert scene.backend.edge_batch is None
    q = Q_OVER_TANK
    assert scene.first_collision(q[None]) == (0 if scene.in_collision(q) else -1)
    scene.remove_object("crate")
    assert scene.backend.edge_batch is not None


def test_bad_batch_input_names_the_shapes(scene):
    batch = scene.backend.edge_batch
    with pytest.raises(InvalidInputError, match="6"):
        batch.first_collision(np.zeros(5))
    with pytest.raises(InvalidInputError, match="states"):
        batch.first_collision_on_segment(np.zeros(6), np.zeros(6), 0)
    assert isinstance(batch, EdgeBatch)
