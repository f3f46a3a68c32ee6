"""Exception types shared by every module of the planning library.

All of them derive from :class:`PlanningError`, so a caller that only wants to know "the
planning library refused" catches one type. Input validation errors also derive from
``ValueError`` (unknown names included) so code written
against plain Python conventions keeps working. Messages always name the offending value.
"""
from __future__ import annotations

from typing import Sequence


class PlanningError(Exception):
    """Base class of every error raised by the planning library."""


class InvalidInputError(PlanningError, ValueError):
    """An argument is malformed: NaN, wrong length, wrong shape, out of range, not a rotation."""


class UnknownNameError(InvalidInputError):
    """A frame, link, joint or object name that the model/scene does not know.

    Attributes:
        name: the unknown name.
        kind: what was looked up ("frame", "joint", "link", "object", ...).
        known: the names that would have been accepted (possibly truncated in the message).
    """

    def __init__(self, kind: str, name: object, known: Sequence[str] = ()):
        self.kind = kind
        self.name = name
        self.known = tuple(known)
        shown = ", ".join(self.known[:12]) + (", ..." if len(self.known) > 12 else "")
        super().__init__(f"unknown {kind} {name!r}" + (f" (known: {shown})" if self.known else ""))


class ModelError(PlanningError):
    """The robot description cannot be used (unreadable URDF, missing limits, bad group)."""


class UnsupportedKinematicsError(ModelError):
    """A specialised solver was asked for a robot whose structure it does not handle
    (e.g. the closed-form UR solver on a Panda); the message says which check failed."""


class UnreachableError(PlanningError):
    """No configuration reaches the requested pose/position/orientation."""


class JointLimitError(PlanningError):
    """Solutions or states exist but all violate the joint limits."""


class CollisionError(PlanningError):
    """A state or all candidate solutions are in collision.

    Attributes:
        contacts: names of what collides (e.g. ``("forearm_link", "box_wall_north")``), if known.
    """

    def __init__(self, message: str, contacts: Sequence[str] = ()):
        self.contacts = tuple(contacts)
        super().__init__(message)


class PlanningFailedError(PlanningError):
    """A planner ran but found no solution (timeout, no path, constraints unsatisfiable)."""


class TrajectoryError(PlanningError):
    """Time parameterization of a path failed (with every method that was tried)."""
