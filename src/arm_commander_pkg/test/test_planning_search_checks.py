"""The checks that make searched plans fast stay exact: the dense results a StateChecker
remembers follow the scene, the one-pass simplification falls back when its result fails the
dense re-check, and the searched CGRAS queries (submerged camera to a named configuration)
return densely valid paths."""
from __future__ import annotations

import math

import numpy as np
import pytest

from arm_commander.planning.constraints import ConstraintChecker, OrientationConstraint, PathConstraints
from arm_commander.planning.planner import JointGoal, MotionPlanner, PlannerOptions, PoseGoal, StateChecker
from test_planning_planner import DOWN, Q_OVER_TANK, _blocked_hover_pair, hover, plan_ok


def test_remembered_segment_results_follow_the_scene(scene, robot, cell):
    planner = MotionPlanner(scene, PlannerOptions(seed=3))
    qa = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, 0, 0))).goal_state
    qb = planner.plan(qa, PoseGoal(hover(cell, 2, 3))).goal_state
    checker = StateChecker(scene, ConstraintChecker(robot, None))
    assert checker.first_invalid_on_segment(qa, qb) is None
    checked = checker.checks
    assert checker.first_invalid_on_segment(qa, qb) is None
    assert checker.checks == checked  # the same segment again: remembered, not re-checked
    middle = 0.5 * (qa + qb)
    scene.add_sphere("ball", 0.07, robot.frame_pose(middle)[:3, 3])
    bad = checker.first_invalid_on_segment(qa, qb)  # the scene changed: checked anew
    assert bad is not None and not scene.is_state_valid(bad).valid
    assert checker.checks > checked
    scene.remove_object("ball")
    assert checker.first_invalid_on_segment(qa, qb) is None


def test_a_failing_one_pass_simplification_falls_back(scene, robot, cell):
    # The seeds of test_smoothing_never_returns_an_unchecked_waypoint: the B-spline smoothing
    # puts a state inside the ball, so the one-pass result fails its dense check and the
    # shortcut path or the step-by-step simplification is returned instead, densely valid.
    fallbacks = 0
    for seed in (5, 8):
        planner = MotionPlanner(scene, PlannerOptions(seed=seed))
        qa, qb = _blocked_hover_pair(planner, scene, robot, cell)
        constraints = PathConstraints(orientation=[OrientationConstraint(DOWN, (0.2, 0.2, 0.3))])
        plan_ok(planner, qa, JointGoal(qb), constraints, time_limit=10.0)
        fallbacks += planner.ompl.unsmoothed_simplifications + planner.ompl.stepwise_simplifications
        scene.remove_object("ball")
    assert fallbacks >= 1




@pytest.mark.parametrize("tile", [(0, 0), (1, 2), (2, 2)])
def test_searched_submerged_to_home_paths_are_densely_valid(scene, robot, cell, config, tile):
    planner = MotionPlanner(scene, PlannerOptions(seed=11 + tile[0] * 4 + tile[1]))
    over = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, *tile, 0.3)))
    assert over.success, over.reason
    under = planner.plan(over.goal_state, PoseGoal(hover(cell, *tile, 0.08)))
    assert under.success, under.reason
    home = config.named_pose("home")
    for _ in range(3):  # each run samples anew
        result = plan_ok(planner, under.goal_state, JointGoal(home))
        assert result.method == "planner"  # the straight joint path hits the tank
        np.testing.assert_allclose(result.path[-1], home, atol=1e-9)
        assert result.path_length() < 3.0 * math.dist(result.path[0], result.path[-1])


def test_coarse_to_fine_segment_check_agrees_with_the_sequential_one(scene, robot):
    rng = np.random.default_rng(4)
    free = [q for q in (robot.random_configuration(rng) for _ in range(200)) if scene.is_state_valid(q).valid]
    pairs = [(free[k], free[k] + 0.6 * rng.uniform(-1.0, 1.0, robot.nq) * (k % 3 + 1)) for k in range(60)]
    pairs = [(a, np.clip(b, robot.lower, robot.upper)) for a, b in pairs]
    coarse = StateChecker(scene, ConstraintChecker(robot, None))
    sequential = StateChecker(scene, ConstraintChecker(robot, None))  # its own remembered results
    answers = [coarse.segment_valid(a, b) for a, b in pairs]
    assert answers == [sequential.first_invalid_on_segment(a, b) is None for a, b in pairs]
    assert 0 < sum(answers) < len(answers)  # both kinds, long and short segments
    assert answers == [coarse.segment_valid(a, b) for a, b in pairs]  # remembered: the same
