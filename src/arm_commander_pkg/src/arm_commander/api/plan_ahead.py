"""Planning the next move while the current one executes: the GeneralCommander's view from a
hypothetical state (ROS-free).

``with commander.planning_ahead(q) as ahead:`` makes, *in the calling thread only*, the
commander answer its state queries (``current_joint_positions*``, ``pose_in_frame*`` and what is
built on them) at joint positions ``q`` (e.g. where the executing trajectory ends:
``commander.trajectory_end()``) and turns its move commands (``move_to_*``, ``execute_request``)
into plan-only requests from ``q`` (:meth:`CommanderCore.plan_ahead`), registered as no command:
the commander's state, outcomes and settings are as before the block (settings changed inside,
e.g. a speed cap or path constraints, are restored at its end). So code that computes a target
from the current pose and issues a move (a tree behaviour's ``update_when_ready``) plans the
move it would issue from ``q``, unchanged. Servo, tracking and end-effector commands are refused
inside (``ahead.refused`` says why). Other threads see the real commander throughout.

When the move is later issued for real, the core executes the stored plan only if it still
applies (same request, unchanged scene, the measured start within tolerance of the plan's):
:mod:`arm_commander.moves.plan_store`; otherwise it plans as usual.
"""
from __future__ import annotations

import copy
import threading
from typing import Any, Callable, List, Optional, Sequence

import numpy as np

from arm_commander.api.handles import MoveHandle
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode, CommandOutcome, GeneralCommanderStates
from arm_commander.validation.checks import finite_vector

__all__ = ["AheadView", "SETTINGS"]

# The commander's settings a block may change (restored at its end).
SETTINGS = ("_planning_time", "_planner", "_velocity_scaling", "_acceleration_scaling", "_max_cartesian_speed",
            "_goal_tolerance", "_ee_link", "_constraints", "_constraints_enabled")


class AheadView:
    """One ``planning_ahead`` block (see the module docstring): ``q`` the state planned from,
    ``handles`` the plan-only moves it started, ``refused`` why a command could not be planned
    ahead ("" when none was)."""

    def __init__(self, commander: Any, q: Sequence[float], local: threading.local) -> None:
        names = commander.core.joint_names()
        self.q = tuple(float(v) for v in finite_vector(q, len(names), "planning_ahead: start state"))
        self.commander = commander
        self.names = tuple(names)
        self.handles: List[MoveHandle] = []
        self.refused = ""
        self._local = local
        self._saved: Optional[dict] = None

    def __enter__(self) -> "AheadView":
        if getattr(self._local, "view", None) is not None:
            raise RuntimeError("planning_ahead: already planning ahead in this thread")
        with self.commander._lock:
            self._saved = {k: copy.copy(getattr(self.commander, k)) for k in SETTINGS}
        self._local.view = self
        return self

    def __exit__(self, *exc: Any) -> None:
        self._local.view = None
        with self.commander._lock:
            for k, v in (self._saved or {}).items():
                setattr(self.commander, k, v)

    # -------------------------------------------------------------- what the commander asks
    def joint_values(self) -> dict:
        return dict(zip(self.names, self.q, strict=True))

    def pose(self, link: str, frame: str) -> np.ndarray:
        return self.commander.core.forward_kinematics(list(self.q), link, frame)

    def issue(self, description: str, build: Callable[[], Any], plannable: bool) -> CommandOutcome:
        """A command issued inside the block: planned ahead if it is a move, else refused."""
        outcome = CommandOutcome(0, f"plan ahead: {description}")
        request = None
        if plannable:
            try:
                request = build()
            except (ValueError, TypeError) as exc:
                self.refused = f"{description}: {exc}"
        if not isinstance(request, MoveRequest):
            self.refused = self.refused or f"{description} cannot be planned ahead"
            outcome.state, outcome.error_code, outcome.message = (
                GeneralCommanderStates.ABORTED, CommanderErrorCode.INVALID_INPUT, self.refused)
            return outcome
        self.handles.append(self.commander.core.plan_ahead(request, list(self.q)))
        outcome.message = f"planning ahead from {np.round(self.q, 4).tolist()}"
        return outcome
