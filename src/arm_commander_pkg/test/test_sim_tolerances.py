"""JointTolerance semantics: > 0 the value, 0 the default, < 0 unchecked; bad entries refused."""
import math

import numpy as np
import pytest

from arm_commander.sim.tolerances import Tolerances, resolve_tolerances, violations
from arm_commander.sim.trajectory import ErrorCode, JointTolerance, TrajectoryRejected

NAMES = ("a", "b", "c")


def test_positive_zero_and_negative_entries():
    tol = resolve_tolerances([JointTolerance("a", 0.2, 0.0), JointTolerance("b", -1.0, 0.3)], NAMES,
                             default_position=0.05, default_velocity=0.0, what="path_tolerance")
    assert tol.position.tolist() == [0.2, math.inf, 0.05]
    assert tol.velocity.tolist() == [math.inf, 0.3, math.inf]  # default velocity 0 = unchecked


def test_violations_name_the_joint_and_values():
    tol = Tolerances.uniform(3, 0.1, 0.0)
    found = violations(tol, NAMES, np.array([0.0, -0.25, 0.05]), np.array([5.0, 0.0, 0.0]))
    assert found == ["b position error -0.25 rad (tolerance 0.1)"]


@pytest.mark.parametrize("entries, code, fragment", [
    ([JointTolerance("z", 0.1)], ErrorCode.INVALID_JOINTS, "goal_tolerance[0] names unknown joint 'z'"),
    ([JointTolerance("a", 0.1), JointTolerance("a", 0.2)], ErrorCode.INVALID_JOINTS, "a second time"),
    ([JointTolerance("c", math.nan)], ErrorCode.INVALID_GOAL,
     "goal_tolerance[0] (c): position tolerance: expected a finite number, got nan"),
])
def test_bad_entries(entries, code, fragment):
    with pytest.raises(TrajectoryRejected) as err:
        resolve_tolerances(entries, NAMES, 0.1, 0.1, "goal_tolerance")
    assert err.value.code is code and fragment in err.value.message
