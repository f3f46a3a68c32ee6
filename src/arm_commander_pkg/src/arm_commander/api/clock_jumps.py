"""Backward clock jumps (ROS-free): a restarted clock source (the sim driver's /clock starts again
from 0) is a restart of everything stamped on it.

ROS's own semantics: rospy raises ROSTimeMovedBackwardsException from Rate.sleep and ends a
rospy.Timer thread (unless reset=True); tf2's listener clears its buffer. Ours: every reading of
a clock (joint-state stamps, ROS time) goes through a :class:`ClockJumpDetector`; a reading
earlier than the previous one by more than ``tolerance`` is a :class:`ClockJump`, after which
the owner clears its stale state (joint-state buffer, the end of the previous move), logs one
warning naming the jump and aborts what was in flight.

    detector = ClockJumpDetector()
    jump = detector.update(215.0)      # None
    jump = detector.update(14.9)       # ClockJump(before=215.0, after=14.9)
    print(jump.describe("/clock"))     # "/clock jumped back from t = 215.000 s to t = 14.900 s ..."
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Optional

__all__ = ["ClockJump", "ClockJumpDetector"]


@dataclass(frozen=True)
class ClockJump:
    """A clock reading ``after`` that came after a reading ``before`` > ``after``."""

    before: float
    after: float

    @property
    def size(self) -> float:
        return self.before - self.after

    def describe(self, clock: str = "the clock") -> str:
        return (f"{clock} jumped back from t = {self.before:.3f} s to t = {self.after:.3f} s "
                f"({self.size:.3f} s): its source restarted; stale state cleared")


class ClockJumpDetector:
    """Watches the readings of one clock for backward jumps (thread-safe).

    Args:
        tolerance: a reading may be this much earlier than the previous one without counting as a
            jump [s] (0: any step back counts).
    """

    def __init__(self, tolerance: float = 1e-3) -> None:
        if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
            raise ValueError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
        self.tolerance = float(tolerance)
        self._lock = threading.Lock()
        self._last: Optional[float] = None
        self.jumps = 0

    @property
    def last(self) -> Optional[float]:
        """The latest reading (None before the first)."""
        with self._lock:
            return self._last

    def update(self, reading: float) -> Optional[ClockJump]:
        """Record ``reading``; the ClockJump if it is a backward jump, else None. Non-finite
        readings are ignored (they are no time)."""
        t = float(reading)
        if not math.isfinite(t):
            return None
        with self._lock:
            last, self._last = self._last, t
            if last is not None and t < last - self.tolerance:
                self.jumps += 1
                return ClockJump(last, t)
            return None

    def reset(self) -> None:
        """Forget the readings (the next one never counts as a jump)."""
        with self._lock:
            self._last = None
