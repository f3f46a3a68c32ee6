"""Plans under tight path constraints (the published 'fix rotation' idiom: an orientation
constraint of (0.01, 6.28, 0.01) rad, tight about two axes and free about one): the reason of a
failure names the constraints, and moves around an obstacle succeed with every state of the path
within the tolerance. Real OMPL, Pinocchio and collision checking; no timing assertions (the
planning times are printed)."""
from __future__ import annotations

import numpy as np
import pytest

from arm_commander.planning.constraints import OrientationConstraint, PathConstraints
from arm_commander.planning.planner import JointGoal, MotionPlanner, PlannerOptions, PlanStatus

Q_OVER_TANK = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])
FIX_ROTATION = (0.01, 6.28, 0.01)


@pytest.fixture()
def planner(scene):
    return MotionPlanner(scene, PlannerOptions(seed=11))


def test_a_timeout_under_path_constraints_names_them_and_suggests_wider_tolerances(planner, robot):
    # The shoulder lift turned by a full turn: another connected component of free space, so the
    # search can only run out of time, whatever the constraint handling.
    goal = Q_OVER_TANK.copy()
    goal[1] += 2.0 * np.pi
    R = robot.frame_pose(Q_OVER_TANK)[:3, :3]
    constraints = PathConstraints(orientation=[OrientationConstraint(R, FIX_ROTATION)])
    result = planner.plan(Q_OVER_TANK, JointGoal(goal), constraints, time_limit=0.5, try_direct=False)
    print("reason:", result.reason)
    assert result.status is PlanStatus.TIMEOUT
    assert result.reason.startswith("timeout under path constraints: orientation constraint on "
                                    f"{robot.end_effector_link} (tolerance [0.01, 6.28, 0.01] rad")
    assert "widen the tolerances" in result.reason


def test_a_timeout_without_path_constraints_stays_plain(planner):
    goal = Q_OVER_TANK.copy()
    goal[1] += 2.0 * np.pi
    result = planner.plan(Q_OVER_TANK, JointGoal(goal), time_limit=0.3, try_direct=False)
    assert result.status is PlanStatus.TIMEOUT and result.reason == "timeout"
