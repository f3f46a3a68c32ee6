"""OMPL motion planning in the CGRAS cell: goal kinds, constraint kinds, obstacles, failures,
cancellation, and the dense re-check of every returned path (done here independently of the
planner, at a finer step than the planner's own)."""
from __future__ import annotations

import os
import random
import threading
import time

import numpy as np
import pytest

from arm_commander.geometry.transforms import make_transform
from arm_commander.planning.collision import Box
from arm_commander.planning.constraints import (
    ConstraintChecker,
    JointConstraint,
    OrientationConstraint,
    PathConstraints,
    PositionConstraint,
)
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.planner import (
    JointGoal,
    MotionPlanner,
    OrientationGoal,
    PlannerOptions,
    PlanStatus,
    PoseGoal,
    PositionGoal,
    StateChecker,
    available_planners,
)

DOWN = np.diag([1.0, -1.0, -1.0])  # camera looking down, image x along world x
Q_OVER_TANK = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])


@pytest.fixture()
def planner(scene):
    """A planner whose OMPL searches are seeded: a random seed per test (printed, so a failure
    shows it) or ``PLANNING_TEST_SEED`` to replay one."""
    seed = int(os.environ.get("PLANNING_TEST_SEED", "0")) or random.randrange(1, 2 ** 31)
    print(f"OMPL seed {seed} (replay: PLANNING_TEST_SEED={seed})")
    return MotionPlanner(scene, PlannerOptions(seed=seed))


def hover(cell, tx, ty, height=0.3):
    """Camera pose looking down at tile (tx, ty) from ``height`` above it."""
    T = cell.tile_centre_in_world(tx, ty).copy()
    T[:3, :3] = DOWN
    T[2, 3] += height
    return T


def assert_dense_valid(scene, path, constraints=None, step=0.004):
    """Every state of ``path`` and of its joint-space interpolation at ``step`` rad is valid."""
    checker = ConstraintChecker(scene.robot, constraints)
    assert len(path) >= 2
    for a, b in zip(path[:-1], path[1:], strict=False):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        for t in np.linspace(0.0, 1.0, n + 1):
            q = a + t * (b - a)
            validity = scene.is_state_valid(q)
            assert validity.valid, validity.describe()
            assert not checker.violations(q), checker.violations(q)


def plan_ok(motion_planner, start, goal, constraints=None, **kw):
    result = motion_planner.plan(start, goal, constraints, **kw)
    assert result.success, result.reason
    assert result.status is PlanStatus.SUCCESS and result.reason == ""
    np.testing.assert_allclose(result.path[0], start, atol=1e-12)
    assert_dense_valid(motion_planner.scene, result.path, constraints)
    return result


# ----------------------------------------------------------------------------------------------
# goals

def test_available_planners_and_unknown_name(planner):
    names = available_planners()
    assert "RRTConnect" in names and len(names) > 3
    assert "PRM" not in names  # its solver thread deadlocks on the GIL with Python callbacks
    with pytest.raises(UnknownNameError, match="RRTConect"):
        planner.plan(Q_OVER_TANK, JointGoal(Q_OVER_TANK), planner="RRTConect")


def test_joint_goal(planner, robot, cell):
    q_goal = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 2, 3))).goal_state
    result = plan_ok(planner, Q_OVER_TANK, JointGoal(q_goal))
    np.testing.assert_allclose(result.path[-1], q_goal, atol=1e-12)
    named = plan_ok(planner, Q_OVER_TANK, JointGoal(dict(zip(robot.joint_names, q_goal, strict=False))))
    np.testing.assert_allclose(named.path[-1], q_goal, atol=1e-12)


def test_pose_goal(planner, robot, cell):
    target = hover(cell, 1, 2)
    result = plan_ok(planner, Q_OVER_TANK, PoseGoal(target))
    np.testing.assert_allclose(robot.frame_pose(result.path[-1]), target, atol=1e-6)
    assert result.goal_candidates >= 2  # several IK branches were offered to the planner


def test_position_goal(planner, robot, cell):
    target = hover(cell, 0, 1)[:3, 3]
    result = plan_ok(planner, Q_OVER_TANK, PositionGoal(target))
    np.testing.assert_allclose(robot.frame_pose(result.path[-1])[:3, 3], target, atol=1e-6)


def test_orientation_goal(planner, robot):
    from scipy.spatial.transform import Rotation
    target = Rotation.from_euler("xyz", [0.3, 0.0, 0.5]).as_matrix() @ DOWN
    result = plan_ok(planner, Q_OVER_TANK, OrientationGoal(target))
    np.testing.assert_allclose(robot.frame_pose(result.path[-1])[:3, :3], target, atol=1e-6)


def test_pose_goal_on_another_link(planner, robot, cell):
    tool0 = robot.frame_pose(Q_OVER_TANK, "tool0") @ make_transform((0.05, 0.0, -0.05))
    result = plan_ok(planner, Q_OVER_TANK, PoseGoal(tool0, link="tool0"))
    np.testing.assert_allclose(robot.frame_pose(result.path[-1], "tool0"), tool0, atol=1e-6)


# ----------------------------------------------------------------------------------------------
# obstacles

def test_sphere_between_start_and_goal_changes_the_path(planner, scene, robot, cell):
    goal = JointGoal(planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 2, 0))).goal_state)
    free = plan_ok(planner, Q_OVER_TANK, goal)
    assert free.method == "direct" and len(free.path) == 2
    middle = 0.5 * (free.path[0] + free.path[1])
    scene.add_sphere("ball", 0.08, robot.frame_pose(middle)[:3, 3])
    assert not scene.is_state_valid(middle).valid
    blocked = plan_ok(planner, Q_OVER_TANK, goal)
    assert blocked.method == "planner" and len(blocked.path) > 2
    np.testing.assert_allclose(blocked.path[-1], free.path[-1], atol=1e-12)
    assert blocked.path_length() > free.path_length()
    unsimplified = plan_ok(planner, Q_OVER_TANK, goal, simplify=False)
    assert len(unsimplified.path) > 2


def test_goal_inside_an_object_fails_naming_it(planner, robot, cell):
    wall = cell.tank_pose(False) @ make_transform(((cell.tank.inner_size[0] + cell.tank.wall_thickness) / 2, 0.0, 0.2))
    target = make_transform(wall[:3, 3], DOWN)
    result = planner.plan(Q_OVER_TANK, PoseGoal(target))
    assert not result.success and result.status is PlanStatus.INVALID_GOAL
    assert "goal in collision with object tank_wall_x_pos" in result.reason
    assert len(result.path) == 0
    from arm_commander.planning.kinematics import solve_ik
    q_in_wall = solve_ik(robot, target, seed=Q_OVER_TANK).q
    joint = planner.plan(Q_OVER_TANK, JointGoal(q_in_wall))
    assert joint.status is PlanStatus.INVALID_GOAL and "tank_wall_x_pos" in joint.reason


def test_start_in_collision_is_named(planner, scene, robot):
    scene.add_sphere("intruder", 0.05, robot.frame_pose(Q_OVER_TANK)[:3, 3])
    result = planner.plan(Q_OVER_TANK, JointGoal(Q_OVER_TANK + 0.1))
    assert result.status is PlanStatus.INVALID_START
    assert "start state in collision with object intruder" in result.reason


def test_attached_object_makes_a_goal_invalid(planner, scene, robot, cell):
    goal = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 1, 1))).goal_state
    ee = robot.frame_pose(goal)
    scene.add_box("post", (0.06, 0.06, 0.06), ee @ make_transform((0, 0, 0.25)))
    plan_ok(planner, Q_OVER_TANK, JointGoal(goal))  # the bare robot reaches it
    scene.add_attached_object("probe", Box((0.02, 0.02, 0.3)), None, make_transform((0, 0, 0.15)))
    result = planner.plan(Q_OVER_TANK, JointGoal(goal))
    assert result.status is PlanStatus.INVALID_GOAL
    assert "probe with post" in result.reason


# ----------------------------------------------------------------------------------------------
# path constraints

def _blocked_hover_pair(planner, scene, robot, cell):
    """Start over tile (0, 0) and goal over tile (2, 3), camera down, with a ball in between
    that the straight joint-space path hits."""
    qa = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 0, 0))).goal_state
    qb = planner.plan(qa, PoseGoal(hover(cell, 2, 3))).goal_state
    middle = 0.5 * (qa + qb)
    scene.add_sphere("ball", 0.07, robot.frame_pose(middle)[:3, 3])
    assert not scene.is_state_valid(middle).valid
    return qa, qb


def test_orientation_constraint_holds_on_every_state(planner, scene, robot, cell):
    qa, qb = _blocked_hover_pair(planner, scene, robot, cell)
    constraints = PathConstraints(orientation=[OrientationConstraint(DOWN, (0.2, 0.2, 0.3))])
    result = plan_ok(planner, qa, JointGoal(qb), constraints, time_limit=10.0)
    assert result.method == "planner"


@pytest.mark.parametrize("seed", [5, 8])
def test_smoothing_never_returns_an_unchecked_waypoint(planner, scene, robot, cell, seed):
    # With these seeds (ompl 2.0.1) the B-spline smoothing's subdivide() midpoint of a segment
    # that the coarse search validated lay inside the ball; the step must be undone.
    qa, qb = _blocked_hover_pair(planner, scene, robot, cell)
    constraints = PathConstraints(orientation=[OrientationConstraint(DOWN, (0.2, 0.2, 0.3))])
    plan_ok(planner, qa, JointGoal(qb), constraints, time_limit=10.0, seed=seed)


def test_dense_recheck_bridges_an_invalid_waypoint(planner, scene, robot, cell):
    qa, qb = _blocked_hover_pair(planner, scene, robot, cell)
    middle = 0.5 * (qa + qb)  # inside the ball
    checker = ConstraintChecker(robot, None)
    state_checker = StateChecker(scene, checker)
    counters = {"attempts": 0, "repaired": 0, "goals": 1}
    path = planner._dense_validate(np.array([qa, middle, qb]), checker, state_checker, planner.options,
                                   time.perf_counter() + 5.0, lambda: False, counters)
    assert counters["repaired"] == 1
    np.testing.assert_allclose(path[0], qa)
    np.testing.assert_allclose(path[-1], qb)
    assert_dense_valid(scene, path)


def test_seed_and_dense_retries_options_are_validated(planner):
    for bad in ({"seed": 0}, {"seed": 1.5}, {"seed": True}, {"dense_retries": -1}, {"dense_retries": 1.0},
                {"optimize_iterations": 0}, {"optimize_iterations": 2.5}):
        with pytest.raises(InvalidInputError, match=next(iter(bad))):
            planner.plan(Q_OVER_TANK, JointGoal(Q_OVER_TANK), **bad)


def test_position_constraint_holds_on_every_state(planner, scene, robot, cell):
    qa, qb = _blocked_hover_pair(planner, scene, robot, cell)
    # The end-effector stays in a box over the tank (no swinging out over the floor).
    tank = cell.tank_pose(False)[:3, 3]
    box = PositionConstraint(tank + [-0.4, -0.5, 0.1], tank + [0.4, 0.5, 0.8])
    result = plan_ok(planner, qa, PoseGoal(robot.frame_pose(qb)), PathConstraints(position=[box]), time_limit=10.0)
    for q in result.path:
        p = robot.frame_pose(q)[:3, 3]
        assert np.all(p >= box.minimum) and np.all(p <= box.maximum)


def test_joint_constraint_is_min_max_not_min_plus_max(planner, robot, cell):
    # [-0.3, 0.6]: a goal at 0.5 is inside (it would be outside [min, min + max] = [-0.3, 0.3]).
    constraints = PathConstraints(joints=[JointConstraint("shoulder_pan_joint", -0.3, 0.6)])
    goal = Q_OVER_TANK.copy()
    goal[0] = 0.5
    result = plan_ok(planner, Q_OVER_TANK, JointGoal(goal), constraints)
    assert np.all(result.path[:, 0] >= -0.3) and np.all(result.path[:, 0] <= 0.6)
    goal[0] = 0.65
    outside = planner.plan(Q_OVER_TANK, JointGoal(goal), constraints)
    assert outside.status is PlanStatus.INVALID_GOAL
    assert "goal violates path constraint: joint constraint shoulder_pan_joint" in outside.reason


def test_start_violating_a_constraint_is_reported(planner, cell):
    constraints = PathConstraints(joints=[JointConstraint("elbow_joint", 0.0, 1.0)])
    result = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 1, 1)), constraints)
    assert result.status is PlanStatus.INVALID_START
    assert result.reason.startswith("start state violates path constraint: joint constraint elbow_joint")


def test_unsatisfiable_orientation_goal_is_reported(planner, cell):
    start = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 1, 1))).goal_state
    constraints = PathConstraints(orientation=[OrientationConstraint(DOWN, 0.1)])
    up = np.diag([1.0, 1.0, 1.0])  # camera looking up: violates "down within 0.1 rad"
    result = planner.plan(start, OrientationGoal(up), constraints)
    assert not result.success and result.status is PlanStatus.INVALID_GOAL
    assert "orientation constraint" in result.reason


# ----------------------------------------------------------------------------------------------
# termination

def _disconnected_goal():
    # The shoulder lift turned by a full turn: the upper arm cannot swing down past the pedestal,
    # so this configuration (valid in itself) is in another connected component of free space.
    q = Q_OVER_TANK.copy()
    q[1] += 2 * np.pi
    return q


def test_cancel_returns_cancelled(planner, scene):
    goal = _disconnected_goal()
    assert scene.is_state_valid(goal).valid
    event = threading.Event()
    timer = threading.Timer(0.2, event.set)
    timer.start()
    result = planner.plan(Q_OVER_TANK, JointGoal(goal), cancel=event, time_limit=60.0)
    timer.cancel()
    assert result.status is PlanStatus.CANCELLED and result.reason == "cancelled"
    assert result.planning_time < 120.0


def test_cancel_callable_before_start(planner):
    result = planner.plan(Q_OVER_TANK, JointGoal(_disconnected_goal()), cancel=lambda: True)
    assert result.status is PlanStatus.CANCELLED


def test_timeout(planner):
    result = planner.plan(Q_OVER_TANK, JointGoal(_disconnected_goal()), time_limit=0.3, attempts=2)
    assert result.status is PlanStatus.TIMEOUT and result.reason == "timeout"
    assert result.attempts == 2


@pytest.mark.parametrize("name", ["KPIECE1", "BKPIECE1"])
def test_other_planners(planner, scene, robot, cell, name):
    qa, qb = _blocked_hover_pair(planner, scene, robot, cell)
    result = plan_ok(planner, qa, JointGoal(qb), planner=name, time_limit=5.0)
    assert result.planner == name and result.method == "planner"


def test_optimizing_planner(planner, cell):
    # RRT* keeps improving until its budget is spent; without the direct shortcut it has to search.
    # Its budget is counted in iterations after the first exact solution and the seed is fixed,
    # so the outcome does not depend on the machine's load; the time limit only bounds a run
    # that goes wrong. (Some seeds never reach the single goal state exactly: a random seed per
    # run, with a 0.5 s wall-clock budget, made this test flaky.)
    seed = 7
    goal = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 2, 0))).goal_state
    kw = dict(planner="RRTstar", time_limit=60.0, optimize_iterations=300, try_direct=False, seed=seed)
    result = plan_ok(planner, Q_OVER_TANK, JointGoal(goal), **kw)
    assert result.planner == "RRTstar" and result.method == "planner"
    np.testing.assert_allclose(result.path[-1], goal, atol=1e-9)  # an exact solution, not an approximate one
    # The same seed replays the same search: the budget is not the clock.
    again = plan_ok(planner, Q_OVER_TANK, JointGoal(goal), **kw)
    np.testing.assert_array_equal(again.path, result.path)


# ----------------------------------------------------------------------------------------------
# bad input

@pytest.mark.parametrize("call, error, text", [
    (lambda p: p.plan([0.0] * 5, JointGoal(Q_OVER_TANK)), InvalidInputError, "expected 6"),
    (lambda p: p.plan([float("nan")] * 6, JointGoal(Q_OVER_TANK)), InvalidInputError, "nan"),
    (lambda p: p.plan(Q_OVER_TANK, JointGoal([0.0] * 7)), InvalidInputError, "joint goal"),
    (lambda p: p.plan(Q_OVER_TANK, JointGoal({"elbow": 1.0})), UnknownNameError, "elbow"),
    (lambda p: p.plan(Q_OVER_TANK, PoseGoal(np.eye(4), link="gripper")), UnknownNameError, "gripper"),
    (lambda p: p.plan(Q_OVER_TANK, PoseGoal([0, 0, 1])), InvalidInputError, "pose goal"),
    (lambda p: p.plan(Q_OVER_TANK, PositionGoal([0, float("inf"), 1])), InvalidInputError, "inf"),
    (lambda p: p.plan(Q_OVER_TANK, OrientationGoal([[1, 0, 0], [0, 1, 0], [0, 0, 2]])), InvalidInputError, "rotation"),
    (lambda p: p.plan(Q_OVER_TANK, "home"), InvalidInputError, "'home'"),
    (lambda p: p.plan(Q_OVER_TANK, JointGoal(Q_OVER_TANK), time_limit=-1.0), InvalidInputError, "-1.0"),
    (lambda p: p.plan(Q_OVER_TANK, JointGoal(Q_OVER_TANK), attempts=0), InvalidInputError, "attempts"),
    (lambda p: p.plan(Q_OVER_TANK, JointGoal(Q_OVER_TANK),
                      PathConstraints(joints=[JointConstraint("wrist_4_joint", 0, 1)])),
     UnknownNameError, "wrist_4_joint"),
    (lambda p: JointConstraint("elbow_joint", 1.0, 0.5), InvalidInputError, "minimum 1.0 exceeds maximum 0.5"),
    (lambda p: PositionConstraint((0, 0, 1), (1, 1, 0)), InvalidInputError, "axis z"),
    (lambda p: OrientationConstraint(DOWN, (0.1, -0.1, 0.1)), InvalidInputError, "tolerance"),
])
def test_bad_input_raises_naming_the_value(planner, call, error, text):
    with pytest.raises(error) as info:
        call(planner)
    assert text.lower() in str(info.value).lower()
