"""Tracking a pose in a moving frame: the request, the feedback and the handle of a tracking move.

A :class:`TrackRequest` asks the core to keep the end-effector at ``pose`` *relative to* a frame
(a custom frame with a velocity, or any frame) while that frame moves: a servo session whose twist
each cycle is the target's own velocity (feed-forward) plus ``gain`` times the pose error. Its
:class:`TrackHandle` reports :class:`TrackFeedback` (converged, errors) and takes a new relative
target (:meth:`TrackHandle.update_target`, e.g. descend onto the object) while tracking.

How a tracking move ends:

* SUCCEEDED: stopped by the caller (cancel / ``stop_tracking``) after it had converged;
* ABORTED with the reason: stopped by the caller before it converged (CANCELLED); the target
  frame removed or stale (UNKNOWN_NAME); the (predicted) target beyond the reach, outside the
  workspace walls or without an IK solution (UNREACHABLE); the target faster than the arm can
  track (INVALID_INPUT, at once when already so at the start: nothing moves); not converged within
  ``timeout`` (TIMEOUT); every servo stop (singularity, joint limit or collision ahead, robot stop).
"""
from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from arm_commander.api.handles import MoveHandle
from arm_commander.api.poses import TargetError, frame_name, parse_pose
from arm_commander.validation.checks import finite_float, optional_float

__all__ = ["TrackRequest", "TrackFeedback", "TrackHandle", "TRACKABLE_FRACTION"]

#: The target may move at most this fraction of the speed caps; the rest corrects the error.
TRACKABLE_FRACTION = 0.8


@dataclass(frozen=True)
class TrackRequest:
    """Track ``pose`` (4x4) given in ``reference_frame`` with ``link`` (None: the end-effector).

    position_tolerance / orientation_tolerance [m / rad]: converged when the errors stay within
        them for ``settle_time`` [s of robot time].
    stale_after: a moving target frame (or moving ancestor) whose newest pose is older than this
        [s] counts as disappeared.
    timeout: ABORTED (TIMEOUT) when not converged within this many seconds of robot time (None:
        no limit).
    gain: of the pose error [1/s]. max_linear_speed / max_angular_speed: caps of the twist [m/s,
        rad/s]; the target may move at most TRACKABLE_FRACTION of them.
    lookahead: the target this far ahead [s] must stay reachable.
    singularity_threshold / collision_lookahead: as ServoRequest's.
    """

    pose: np.ndarray
    reference_frame: str
    link: Optional[str] = None
    position_tolerance: float = 0.005
    orientation_tolerance: float = 0.03
    settle_time: float = 0.2
    stale_after: float = 0.5
    timeout: Optional[float] = None
    gain: float = 4.0
    max_linear_speed: float = 0.6
    max_angular_speed: float = 1.5
    lookahead: float = 0.5
    singularity_threshold: float = 0.02
    collision_lookahead: float = 0.15
    description: str = ""

    @classmethod
    def of(cls, pose: Any, reference_frame: Any, **settings: Any) -> "TrackRequest":
        """From any pose format (a PoseStamped's frame is used when ``reference_frame`` is None)."""
        T, stamped = parse_pose(pose, "track_pose pose")
        frame = frame_name(reference_frame, "reference_frame") or stamped
        if not frame:
            raise TargetError("track_pose: reference_frame: give the (moving) frame to track the pose in")
        settings.setdefault("description", f"track_pose(frame={frame})")
        return cls(T, frame, **settings).validated()

    def validated(self) -> "TrackRequest":
        """Self after checking every field (TargetError naming the field and the value)."""
        parse_pose(self.pose, "track_pose pose")
        frame_name(self.reference_frame, "reference_frame")
        frame_name(self.link, "link")
        for name in ("position_tolerance", "orientation_tolerance", "stale_after", "gain", "max_linear_speed",
                     "max_angular_speed", "singularity_threshold", "collision_lookahead"):
            finite_float(getattr(self, name), name, error=TargetError, positive=True)
        for name in ("settle_time", "lookahead"):
            finite_float(getattr(self, name), name, error=TargetError, non_negative=True)
        optional_float(self.timeout, "timeout", error=TargetError, positive=True)
        return self


@dataclass(frozen=True)
class TrackFeedback:
    """Where a tracking move stands.

    converged: within the tolerances for the settle time now (on the latest relative target).
    ever_converged: it has been. position_error / orientation_error: of the latest cycle [m / rad].
    target_speed: linear speed of the target [m/s]. time: robot time of the cycle [s].
    target_updates: relative-target updates applied when the cycle ran.
    """

    converged: bool = False
    ever_converged: bool = False
    position_error: float = float("nan")
    orientation_error: float = float("nan")
    target_speed: float = 0.0
    time: float = 0.0
    target_updates: int = 0


class TrackHandle(MoveHandle):
    """A MoveHandle with the tracking feedback and the relative-target update."""

    def __init__(self, request_id: str, request: Any, cancel_fn: Optional[Callable[[], None]] = None,
                 target_fn: Optional[Callable[[np.ndarray], None]] = None) -> None:
        super().__init__(request_id, request, cancel_fn)
        self._target_fn = target_fn
        self._feedback = TrackFeedback()
        self._feedback_changed = threading.Condition()
        self._updates_sent = 0

    def feedback(self) -> TrackFeedback:
        """The latest feedback (not converged while a target update is on its way)."""
        with self._feedback_changed:
            fb = self._feedback
            if fb.converged and fb.target_updates < self._updates_sent:
                fb = dataclasses.replace(fb, converged=False)
            return fb

    def wait_converged(self, timeout: float) -> bool:
        """Block until the move is converged (True; after :meth:`update_target`: on the new
        target) or ended or ``timeout`` [s] passed (False)."""
        with self._feedback_changed:
            self._feedback_changed.wait_for(lambda: self.feedback().converged or self.done(),
                                            max(0.0, float(timeout)))
            return self.feedback().converged and not self.done()

    def update_target(self, pose: Any) -> None:
        """A new relative target (any pose format, in the request's reference frame)."""
        T, _ = parse_pose(pose, "track_update pose")
        if self._target_fn is None:
            raise ValueError(f"move {self.request_id}: this tracking move takes no target updates")
        with self._feedback_changed:
            self._updates_sent += 1
        self._target_fn(T)

    def _set_feedback(self, feedback: TrackFeedback) -> None:
        with self._feedback_changed:
            self._feedback = feedback
            self._feedback_changed.notify_all()

    def _finish(self, result) -> bool:
        done = super()._finish(result)
        with self._feedback_changed:
            self._feedback_changed.notify_all()
        return done
