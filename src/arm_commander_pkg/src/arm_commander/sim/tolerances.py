"""Path and goal tolerances with control_msgs/JointTolerance semantics.

A goal's per-joint value > 0 is the tolerance, 0 means the driver's default, < 0 means "not
checked". A default of 0 also means "not checked". Internally "not checked" is +inf, so a
check is a plain comparison. Accelerations are not measured by the simulator, so acceleration
tolerances are accepted but not checked.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Sequence

import numpy as np

from arm_commander.sim.trajectory import ErrorCode, InvalidGoal, JointTolerance, TrajectoryRejected
from arm_commander.validation.checks import finite_float, short_repr


@dataclass(frozen=True)
class Tolerances:
    """Per-joint position (rad) and velocity (rad/s) tolerances; inf where unchecked."""

    position: np.ndarray
    velocity: np.ndarray

    @staticmethod
    def uniform(n: int, position: float, velocity: float) -> "Tolerances":
        """The same tolerance on every joint (0: unchecked)."""
        return Tolerances(np.full(n, _effective(position)), np.full(n, _effective(velocity)))


def _effective(value: float) -> float:
    return math.inf if value <= 0 else float(value)


def resolve_tolerances(entries: Sequence[JointTolerance], joint_names: Sequence[str],
                       default_position: float, default_velocity: float, what: str) -> Tolerances:
    """Per-joint tolerances from a goal's JointTolerance entries over the defaults.

    `what` ("path_tolerance" / "goal_tolerance") appears in errors. Raises
    TrajectoryRejected(INVALID_JOINTS) for an entry naming an unknown joint or naming a joint
    twice, INVALID_GOAL for a non-finite value.
    """
    names = list(joint_names)
    position = np.full(len(names), _effective(default_position))
    velocity = np.full(len(names), _effective(default_velocity))
    seen = set()
    for k, entry in enumerate(entries):
        if entry.name not in names:
            raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                     f"{what}[{k}] names unknown joint {short_repr(entry.name)} (known: {names})")
        if entry.name in seen:
            raise TrajectoryRejected(ErrorCode.INVALID_JOINTS,
                                     f"{what}[{k}] names joint {short_repr(entry.name)} a second time")
        seen.add(entry.name)
        j = names.index(entry.name)
        for field, table in (("position", position), ("velocity", velocity), ("acceleration", None)):
            value = finite_float(getattr(entry, field), f"{what}[{k}] ({entry.name}): {field} tolerance",
                                 error=InvalidGoal)
            if table is None or value == 0:
                continue
            table[j] = math.inf if value < 0 else value
    return Tolerances(position, velocity)


def violations(tolerances: Tolerances, joint_names: Sequence[str], position_error: np.ndarray,
               velocity_error: np.ndarray) -> List[str]:
    """Human-readable list of the joints whose |error| exceeds the tolerance (empty when none)."""
    found = []
    for j, name in enumerate(joint_names):
        if abs(position_error[j]) > tolerances.position[j]:
            found.append(f"{name} position error {position_error[j]:+.4g} rad "
                         f"(tolerance {tolerances.position[j]:.4g})")
        if abs(velocity_error[j]) > tolerances.velocity[j]:
            found.append(f"{name} velocity error {velocity_error[j]:+.4g} rad/s "
                         f"(tolerance {tolerances.velocity[j]:.4g})")
    return found
