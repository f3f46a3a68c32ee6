"""The size bounds of a resolved planning problem, checked before any planning starts.

A target is refused when it lies beyond the arm's reach (the sphere of
:func:`~arm_commander.planning.state_checker.reach_sphere`: no configuration brings the link
there), and a cartesian path when it is longer than MAX_PATH_LENGTH_REACHES reaches or needs more
than MAX_CARTESIAN_STEPS interpolation steps (``validation/planning_limits.py``). So a waypoint or
a displacement of 1e6 m, or a step of 1e-9 m over a long path, ends in milliseconds with an error
naming the value and the bound, and the planning worker never sees it.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode
from arm_commander.moves.resolve import MoveError, PlanningProblem
from arm_commander.planning.cartesian import check_step_count
from arm_commander.planning.state_checker import reach_sphere
from arm_commander.validation.checks import short_repr
from arm_commander.validation.planning_limits import MAX_PATH_LENGTH_REACHES, REACH_TOLERANCE

__all__ = ["check_problem_bounds", "path_length"]

C = CommanderErrorCode


def path_length(start: np.ndarray, targets: Sequence[np.ndarray]) -> float:
    """Length of the straight segments from the position of ``start`` through the targets' (4x4) [m]."""
    points = np.array([np.asarray(start)[:3, 3]] + [np.asarray(T)[:3, 3] for T in targets], dtype=float)
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def check_problem_bounds(robot, problem: PlanningProblem, request: MoveRequest) -> None:
    """MoveError (UNREACHABLE beyond the reach, INVALID_INPUT for a too long path or too many
    steps) naming the value and the bound; nothing is computed for a problem that fails."""
    targets = list(problem.waypoints)
    if not targets and problem.target is not None and problem.check_position:
        targets = [problem.target]
    if not targets:
        return
    centre, radius, joint = reach_sphere(robot, problem.link)
    for i, T in enumerate(targets):
        p = np.asarray(T, dtype=float)[:3, 3]
        distance = float(np.linalg.norm(p - centre))
        if distance > radius + REACH_TOLERANCE:
            what = f"waypoint {i}" if len(problem.waypoints) > 1 else "target"
            raise MoveError(C.UNREACHABLE, f"{what} position {short_repr(np.round(p, 4).tolist())} of {problem.link} "
                            f"is unreachable: {distance:.4g} m from {joint}, beyond the arm's reach of "
                            f"{radius:.3f} m")
    if not problem.cartesian:
        return
    start = robot.frame_pose(problem.start, problem.link)
    length, limit = path_length(start, targets), MAX_PATH_LENGTH_REACHES * max(radius, REACH_TOLERANCE)
    if length > limit:
        raise MoveError(C.INVALID_INPUT, f"cartesian path: {length:.4g} m long, more than the maximum of "
                        f"{MAX_PATH_LENGTH_REACHES:g} x the arm's reach ({limit:.3f} m)")
    check_step_count(start, targets, float(request.cartesian_step),
                     error=lambda text: MoveError(C.INVALID_INPUT, text))
