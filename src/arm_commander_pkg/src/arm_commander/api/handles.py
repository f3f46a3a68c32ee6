"""The handle of one asynchronous move of a core, its phases and its result.

A core returns a :class:`MoveHandle` for every :class:`~.requests.MoveRequest` or
:class:`~.requests.ServoRequest` it accepts; the GeneralCommander tracks its own commands by
their handles only. Shared by every core (in-process, ROS) and by the commander node's actions.
"""
from __future__ import annotations

import enum
import logging
import threading
from dataclasses import dataclass
from typing import Any, Callable, List, Optional, Sequence, Tuple

from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates

__all__ = ["MovePhase", "MoveResult", "MoveHandle"]

_log = logging.getLogger(__name__)


class MovePhase(enum.Enum):
    """Where a move stands."""

    PENDING = "PENDING"        # accepted, not started
    PLANNING = "PLANNING"      # resolving and planning
    EXECUTING = "EXECUTING"    # the trajectory (or servo stream) runs on the robot
    STOPPING = "STOPPING"      # cancelled: braking to rest
    DONE = "DONE"


@dataclass(frozen=True)
class MoveResult:
    """How a move ended.

    state: SUCCEEDED, ABORTED (cancelled, preempted, stopped by the robot) or ERROR (invalid,
        unreachable, in collision, no plan).
    error_code: why (CommanderErrorCode.SUCCESS when it succeeded).
    message: human-readable detail naming the offending value / object / constraint.
    planning_time: wall time spent resolving + planning [s].
    execution_time: robot time the execution took [s] (0 if it never started).
    moved: whether a trajectory was sent to the robot.
    final_positions: measured joint positions at the end (None if unknown).
    plan_id: the stored plan it made (``plan_only``) or executed ("" when none; :mod:`arm_commander.moves.plan_store`).
    trajectory_end: the joint positions its planned trajectory ends in (None when nothing was
        planned): for a ``plan_only`` move, where a move after it may be planned from.
    """

    state: GeneralCommanderStates
    error_code: CommanderErrorCode
    message: str = ""
    planning_time: float = 0.0
    execution_time: float = 0.0
    moved: bool = False
    final_positions: Optional[Tuple[float, ...]] = None
    plan_id: str = ""
    trajectory_end: Optional[Tuple[float, ...]] = None

    def __post_init__(self) -> None:
        if not self.state.is_final:
            raise ValueError(f"MoveResult: state {self.state.name} is not a final state")


class MoveHandle:
    """Handle of one asynchronous move (or servo session) of a core. Thread-safe.

    The core calls :meth:`_set_phase` and :meth:`_finish`; clients call :meth:`cancel`,
    :meth:`wait`, :meth:`result`, :meth:`add_done_callback` (and :meth:`update_twist` for a
    servo session). Done callbacks run once, in the thread that finishes the move (or at once
    in the caller's thread if it is already done); they must return quickly and not raise.
    """

    def __init__(self, request_id: str, request: Any,
                 cancel_fn: Optional[Callable[[], None]] = None,
                 twist_fn: Optional[Callable[[Sequence[float]], None]] = None) -> None:
        self.request_id = request_id
        self.request = request
        self._cancel_fn = cancel_fn
        self._twist_fn = twist_fn
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._phase = MovePhase.PENDING
        self._result: Optional[MoveResult] = None
        self._callbacks: List[Callable[[MoveResult], None]] = []
        self._cancel_requested = False
        self._trajectory_end: Optional[Tuple[float, ...]] = None

    # -------------------------------------------------------------- client side
    @property
    def trajectory_end(self) -> Optional[Tuple[float, ...]]:
        """The joint positions the trajectory being executed ends in (None before it executes,
        or when the core does not say): where a move planned ahead of the next one starts. A
        ``plan_only`` move's handle says where its stored plan ends once it is planned."""
        return self._trajectory_end

    @property
    def phase(self) -> MovePhase:
        return self._phase

    @property
    def cancel_requested(self) -> bool:
        return self._cancel_requested

    def done(self) -> bool:
        return self._done.is_set()

    def result(self) -> Optional[MoveResult]:
        """The result, or None while the move runs."""
        return self._result

    def wait(self, timeout: float) -> Optional[MoveResult]:
        """Block until done or ``timeout`` seconds passed; the result or None."""
        self._done.wait(max(0.0, float(timeout)))
        return self._result

    def cancel(self) -> None:
        """Request cancellation (of the planning or of the motion); returns at once. The move
        then ends ABORTED/CANCELLED once the arm is at rest (or with its own result if it
        finished first)."""
        with self._lock:
            if self._done.is_set() or self._cancel_requested:
                return
            self._cancel_requested = True
            fn = self._cancel_fn
        if fn is not None:
            fn()

    def update_twist(self, twist: Sequence[float]) -> None:
        """Servo sessions: a new twist (6 numbers); refreshes the deadman. ValueError for other moves."""
        if self._twist_fn is None:
            raise ValueError(f"move {self.request_id}: update_twist is only for servo sessions")
        self._twist_fn(twist)

    def add_done_callback(self, fn: Callable[[MoveResult], None]) -> None:
        """Call ``fn(result)`` once the move is done (at once if it already is)."""
        with self._lock:
            if not self._done.is_set():
                self._callbacks.append(fn)
                return
            result = self._result
        fn(result)  # type: ignore[arg-type]

    # -------------------------------------------------------------- core side
    def _set_phase(self, phase: MovePhase) -> None:
        with self._lock:
            if not self._done.is_set():
                self._phase = phase

    def _set_trajectory_end(self, positions: Optional[Sequence[float]]) -> None:
        self._trajectory_end = None if positions is None else tuple(float(v) for v in positions)

    def _finish(self, result: MoveResult) -> bool:
        """Record the result (first call wins) and run the callbacks; False if already done."""
        with self._lock:
            if self._done.is_set():
                return False
            self._result = result
            self._phase = MovePhase.DONE
            callbacks, self._callbacks = self._callbacks, []
            self._done.set()
        for fn in callbacks:
            try:
                fn(result)
            except Exception:  # a client's callback must not break the core's thread
                _log.exception("move %s: done callback failed", self.request_id)
        return True

    def __repr__(self) -> str:
        return f"MoveHandle({self.request_id}, {self._phase.name})"
