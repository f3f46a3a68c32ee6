"""The commander's workspace bound: the axis-aligned box of the planning frame in which frames
and scene objects may be placed (a cell frame moved to x = 1e6 m is a typo or an attack, never a
calibration).

This is not the scene's *workspace walls* (``PlanningScene.set_workspace_bounds``, the
``set_workspace_walls`` service): walls are optional collision bodies that every moving link
must stay inside, set by clients at run time. The bound here is fixed for the commander's life,
never collides with anything, and only refuses placements: custom frames, cell-frame moves (and
the cell objects moving with them), scene object additions and moves.

Where it comes from, first match:

1. the robot config's ``workspace_bound: {minimum: [x, y, z], maximum: [x, y, z]}`` (metres, in
   the planning frame);
2. the default: a cube centred on the first planning joint (the shoulder of an arm), half edge
   :data:`DEFAULT_REACH_FACTOR` times the arm's reach (the sum of the joint-to-joint distances
   down to the end-effector, plus the prismatic joints' strokes), so every place the arm can
   touch and the cell around it is inside with room to spare.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Optional, Tuple, Type

import numpy as np

from arm_commander.planning.errors import InvalidInputError
from arm_commander.validation.checks import finite_vector

__all__ = ["WorkspaceBound", "DEFAULT_REACH_FACTOR", "reach_of", "default_bound"]

#: Half edge of the default bound in units of the arm's reach.
DEFAULT_REACH_FACTOR = 2.0


def _fmt(v: Any) -> str:
    return "[" + ", ".join(f"{float(x):.6g}" for x in v) + "]"


@dataclasses.dataclass(frozen=True)
class WorkspaceBound:
    """An axis-aligned box of the planning frame (see the module docstring); ``source`` says
    where it came from (for error texts)."""

    minimum: Tuple[float, float, float]
    maximum: Tuple[float, float, float]
    source: str = ""

    def __post_init__(self) -> None:
        lo = finite_vector(self.minimum, 3, "workspace bound minimum", error=InvalidInputError)
        hi = finite_vector(self.maximum, 3, "workspace bound maximum", error=InvalidInputError)
        if not np.all(lo < hi):
            raise InvalidInputError(f"workspace bound: minimum {_fmt(lo)} is not below maximum {_fmt(hi)} "
                                    "on every axis")
        object.__setattr__(self, "minimum", tuple(float(v) for v in lo))
        object.__setattr__(self, "maximum", tuple(float(v) for v in hi))

    def contains(self, point: Any) -> bool:
        p = np.asarray(point, dtype=float).reshape(3)
        return bool(np.all(np.isfinite(p)) and np.all(p >= self.minimum) and np.all(p <= self.maximum))

    def describe(self) -> str:
        where = f" ({self.source})" if self.source else ""
        return f"[{_fmt(self.minimum)}, {_fmt(self.maximum)}] m{where}"

    def check_position(self, point: Any, what: str, *, error: Type[Exception] = InvalidInputError) -> None:
        """``error`` naming ``what``, the position, the axes out of the box and the bound."""
        p = np.asarray(point, dtype=float).reshape(3)
        if self.contains(p):
            return
        out = [axis for axis, v, lo, hi in zip("xyz", p, self.minimum, self.maximum, strict=True)
               if not lo <= v <= hi]
        raise error(f"{what}: position {_fmt(p)} (planning frame) is outside the commander's workspace bound "
                    f"{self.describe()} on {', '.join(out) or 'x, y, z'}; nothing changed")

    def check_pose(self, pose: Any, what: str, *, error: Type[Exception] = InvalidInputError) -> None:
        """:meth:`check_position` of the translation of a 4x4 pose in the planning frame."""
        self.check_position(np.asarray(pose, dtype=float)[:3, 3], what, error=error)

    def as_dict(self) -> dict:
        return {"minimum": list(self.minimum), "maximum": list(self.maximum), "source": self.source}


def reach_of(robot: Any) -> Tuple[np.ndarray, float]:
    """(the first planning joint's origin in the planning frame, the arm's reach from it): the
    reach sphere of the end-effector link (:func:`~.state_checker.reach_sphere`, the one reach
    computation the planning bounds use too)."""
    from arm_commander.planning.state_checker import reach_sphere

    centre, radius, _ = reach_sphere(robot, robot.end_effector_link)
    return centre, radius


def default_bound(robot: Any, factor: float = DEFAULT_REACH_FACTOR, *, source: Optional[str] = None) -> WorkspaceBound:
    """The reach-based default bound of ``robot`` (see the module docstring); at least 1 m half
    edge (a tiny arm still gets room for its cell)."""
    centre, reach = reach_of(robot)
    half = max(1.0, factor * reach)
    return WorkspaceBound(tuple(centre - half), tuple(centre + half),
                          source or f"default: {factor:g} x the arm's reach of {reach:.3f} m around "
                                    f"{_fmt(centre)}")
