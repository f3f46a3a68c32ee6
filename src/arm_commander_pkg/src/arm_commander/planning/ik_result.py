"""Results of the IK front-end (kinematics.solve_ik): :class:`IkResult` with its
:class:`IkStatus`, and the bookkeeping a query keeps to fill it (candidates, rejections, what
validity_fn reported)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any, Callable

import numpy as np

from arm_commander.planning.errors import CollisionError, JointLimitError, UnreachableError
from arm_commander.planning.ik_numeric import IkMode

ValidityFn = Callable[[np.ndarray], Any]


class IkStatus(str, Enum):
    """Outcome of an IK query (a str, so ``result.reason == "unreachable"`` works)."""

    SUCCESS = "success"
    UNREACHABLE = "unreachable"
    JOINT_LIMITS = "joint limits"
    COLLISION = "collision"


@dataclass(frozen=True)
class IkResult:
    """Result of an IK query.

    Attributes:
        success: True when ``q`` is a valid solution.
        q: the solution (within limits, accepted by validity_fn), or None.
        reason: an :class:`IkStatus` (str): success / unreachable / joint limits / collision.
        message: human-readable detail (which limits, what collides, the errors reached).
        frame: the IK frame.
        mode: the goal kind (pose / position / orientation).
        solver: "ur_analytic" or "numeric".
        candidates: solutions found before the limit and validity filters (closed form: up to
            8 analytic branches; numeric: converged attempts).
        rejected_by_limits: candidates without an equivalent inside the limits.
        rejected_by_validity: candidates within limits that validity_fn rejected.
        attempts: numerical attempts made (0 for a pure closed-form answer).
        contacts: what validity_fn reported for the rejected candidates (names, de-duplicated).
        position_error, orientation_error: residual of ``q`` [m, rad] (inf without q).
    """

    success: bool
    q: np.ndarray | None
    reason: IkStatus
    message: str = ""
    frame: str = ""
    mode: IkMode = IkMode.POSE
    solver: str = ""
    candidates: int = 0
    rejected_by_limits: int = 0
    rejected_by_validity: int = 0
    attempts: int = 0
    contacts: tuple[str, ...] = ()
    position_error: float = math.inf
    orientation_error: float = math.inf

    def __bool__(self) -> bool:
        return self.success

    def raise_for_status(self) -> np.ndarray:
        """Return ``q`` on success, else raise UnreachableError / JointLimitError /
        CollisionError (with ``contacts``) carrying the message."""
        if self.success and self.q is not None:
            return self.q
        if self.reason is IkStatus.JOINT_LIMITS:
            raise JointLimitError(self.message)
        if self.reason is IkStatus.COLLISION:
            raise CollisionError(self.message, self.contacts)
        raise UnreachableError(self.message)


@dataclass
class Tally:
    """Counts of one query (candidates, rejections, attempts) and what the rejections named."""

    candidates: int = 0
    rejected_by_limits: int = 0
    rejected_by_validity: int = 0
    attempts: int = 0
    contacts: list = field(default_factory=list)
    details: list = field(default_factory=list)

    def add_contacts(self, detail):
        for name in detail:
            if name not in self.contacts:
                self.contacts.append(name)

    def counts(self, result: IkResult) -> IkResult:
        """``result`` with this tally's counts and contacts."""
        return replace(result, candidates=self.candidates, rejected_by_limits=self.rejected_by_limits,
                       rejected_by_validity=self.rejected_by_validity, attempts=self.attempts,
                       contacts=tuple(self.contacts))


def check_validity(fn: ValidityFn | None, q: np.ndarray) -> tuple[bool, tuple[str, ...]]:
    """(valid, detail names) of ``fn(q)`` in any of its accepted return forms (see kinematics)."""
    if fn is None:
        return True, ()
    out = fn(q.copy())
    detail: Any = ()
    if isinstance(out, tuple):
        ok = out[0]
        detail = out[1] if len(out) > 1 else ()
    elif hasattr(out, "valid"):
        ok = out.valid
        detail = getattr(out, "contacts", None) or getattr(out, "reason", None) or ()
    else:
        ok = out
    if detail is None:
        detail = ()
    if isinstance(detail, str):
        detail = (detail,) if detail else ()
    else:
        detail = tuple(str(d) for d in detail)
    return bool(ok), detail



def collision_message(frame: str, tally: Tally) -> str:
    """The message of a query whose candidates validity_fn all rejected."""
    n = tally.rejected_by_validity
    what = f": in collision with {', '.join(tally.contacts)}" if tally.contacts else ""
    return f"all {n} solution(s) for {frame!r} within limits were rejected as invalid{what}"
