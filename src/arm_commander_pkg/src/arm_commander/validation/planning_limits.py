"""The documented bounds of every planning request, in one place for every layer.

A request outside them is refused before any computation starts (no IK, no search, no list of
interpolated poses is built), with an error naming the bad value and the bound. The API
(``api/requests.py``), the ROS goal conversion (``ros/move_convert.py``), the move pipeline
(``moves/bounds.py``: reach and path length) and the planning library (``planning/plan_types.py``
``PlannerOptions``, ``planning/cartesian.py``) all check against these numbers; README.md and the
Move action's comments quote them.

Why these values: a plan that needs more than a minute is a stuck plan on this arm; a cartesian
step costs ~3 ms of IK and collision checks, so 5,000 steps bound a path to ~15 s of computation
and its timing (TOPP-RA over that many knots) to ~1-2 s; 20 reaches of path length is more than
any sensible straight-line sequence and much less than a careless 1e6 m.
"""
from __future__ import annotations

__all__ = ["MAX_PLANNING_TIME", "MIN_CARTESIAN_STEP", "MAX_CARTESIAN_STEPS", "MAX_WAYPOINTS", "DEFAULT_SCALING",
           "MAX_PATH_LENGTH_REACHES", "REACH_TOLERANCE"]

#: Longest planning time budget of a request [s] (``planning_time``, ``PlannerOptions.time_limit``).
MAX_PLANNING_TIME = 60.0
#: Smallest end-effector step of a cartesian path [m] (``cartesian_step``, ``eef_step``).
MIN_CARTESIAN_STEP = 1e-4
#: Most interpolation steps of one cartesian path (translation and rotation steps of all its
#: segments); counted from the waypoints before any step is made.
MAX_CARTESIAN_STEPS = 5000
#: Most waypoints (targets) of one request.
MAX_WAYPOINTS = 1000
#: The velocity and acceleration scaling a commander starts with when its robot config names none
#: (``default_velocity_scaling``, ``default_acceleration_scaling``): MoveIt's conservative default.
DEFAULT_SCALING = 0.1
#: A cartesian path (from the current pose through every waypoint) is at most this many times
#: the arm's reach long.
MAX_PATH_LENGTH_REACHES = 20.0
#: Slack of the reach check [m]: a target at most this much beyond the reach is left to IK.
REACH_TOLERANCE = 1e-3
