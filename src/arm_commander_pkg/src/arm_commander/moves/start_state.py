"""The measured state a move plans from, brought into the joint limits where it is a hair outside.

An arm that came to rest on a joint limit (a goal on the limit, gravity holding it there) is
measured up to a few micro-radians past it: the simulator's joint-limit constraint and a real
arm's encoders both allow that. The planner, the cartesian path and the timing reject any state
outside the limits, so such an arm could never be moved again. Like MoveIt's
``start_state_max_bounds_error``, a joint past its limit by at most
:data:`START_BOUNDS_TOLERANCE` is planned from the limit itself; the trajectory's first point then
differs from the measurement by no more than the driver's start-position check allows (0.01 rad
in ``config/sim_driver.yaml``). A joint further outside is left as it is, and the planner's error
names it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["START_BOUNDS_TOLERANCE", "start_within_limits"]

#: [rad or m] how far past a limit a measured start may be and still be planned from (the
#: controller's goal-position tolerance: an arm that reached a goal on the limit is within it).
START_BOUNDS_TOLERANCE = 0.005


def start_within_limits(robot, q, tolerance: float = START_BOUNDS_TOLERANCE) -> np.ndarray:
    """``q`` (a new array) with every joint that is at most ``tolerance`` outside ``robot``'s
    limits moved onto the limit; joints further outside are unchanged."""
    q = np.array(q, dtype=float)
    lower, upper = np.asarray(robot.lower, dtype=float), np.asarray(robot.upper, dtype=float)
    below = (q < lower) & (q >= lower - tolerance)
    above = (q > upper) & (q <= upper + tolerance)
    q[below] = lower[below]
    q[above] = upper[above]
    return q
