"""Orphaned-goal detection (ROS-free): a goal whose owner is gone is stopped.

A real trajectory controller stops when the client that commanded it goes away; the sim driver
does the same with its trajectory goals, and the commander node with its move and servo goals.
The owner of a goal is the node that sent it. A watchdog thread (ROS side:
`validation/ros/goal_owners.py`, shared by every action server of ours) probes each owner of
an active goal a few times a second, in wall time and off the physics loop, and feeds the
verdicts to an :class:`OwnerWatch`, which says which goals are orphaned:

* ``Liveness.GONE`` (the owner's process does not answer its XML-RPC API: connection refused; the
  master no longer knows the node; or the owner was subscribed to the action's status topic and
  no longer is): orphaned at once;
* ``Liveness.UNKNOWN`` (a probe timed out, or the master did not answer): orphaned only once that
  lasted ``unresponsive_timeout`` wall seconds (a hung client), so a busy machine does not stop a
  healthy motion;
* ``Liveness.ALIVE`` clears the doubt.

    watch = OwnerWatch(unresponsive_timeout=3.0)
    watch.track("goal-1", "/commander")
    for goal_id, reason in watch.check(probe, now=time.monotonic()):
        driver.abort_goal(goal_id, reason)
"""
from __future__ import annotations

import enum
import threading
from dataclasses import dataclass
from typing import Callable, Dict, Hashable, List, Optional, Tuple

__all__ = ["Liveness", "Verdict", "OwnerWatch"]


class Liveness(enum.Enum):
    """What one probe of an owner found."""

    ALIVE = "alive"
    GONE = "gone"
    UNKNOWN = "unknown"


@dataclass(frozen=True)
class Verdict:
    """One probe's finding and its detail (for the abort reason)."""

    liveness: Liveness
    detail: str = ""


@dataclass
class _Tracked:
    owner: str
    doubt_since: Optional[float] = None
    detail: str = ""


class OwnerWatch:
    """Active goals and their owners; :meth:`check` returns the orphaned ones (thread-safe)."""

    def __init__(self, unresponsive_timeout: float = 3.0) -> None:
        if not unresponsive_timeout > 0:
            raise ValueError(f"unresponsive_timeout must be > 0, got {unresponsive_timeout!r}")
        self.unresponsive_timeout = float(unresponsive_timeout)
        self._lock = threading.Lock()
        self._goals: Dict[Hashable, _Tracked] = {}

    def track(self, goal_id: Hashable, owner: str) -> None:
        """Watch ``goal_id``, owned by node ``owner`` (an empty owner is never orphaned)."""
        if owner:
            with self._lock:
                self._goals[goal_id] = _Tracked(owner)

    def forget(self, goal_id: Hashable) -> None:
        """The goal ended (or was aborted): stop watching it."""
        with self._lock:
            self._goals.pop(goal_id, None)

    def owners(self) -> List[str]:
        """The distinct owners of the watched goals."""
        with self._lock:
            return sorted({t.owner for t in self._goals.values()})

    def __len__(self) -> int:
        with self._lock:
            return len(self._goals)

    def check(self, probe: Callable[[str], Verdict], now: float) -> List[Tuple[Hashable, str]]:
        """Probe every owner once (``now``: wall seconds, monotonic); (goal id, reason) of each
        goal that is orphaned now. Those goals are forgotten (they are reported once)."""
        verdicts = {owner: probe(owner) for owner in self.owners()}  # outside the lock: probes wait
        orphaned: List[Tuple[Hashable, str]] = []
        with self._lock:
            for goal_id, t in list(self._goals.items()):
                v = verdicts.get(t.owner)
                if v is None:
                    continue  # tracked after the probes ran: next round
                reason = self._judge(t, v, now)
                if reason:
                    orphaned.append((goal_id, reason))
                    del self._goals[goal_id]
        return orphaned

    def _judge(self, t: _Tracked, v: Verdict, now: float) -> str:
        if v.liveness is Liveness.ALIVE:
            t.doubt_since, t.detail = None, ""
            return ""
        if v.liveness is Liveness.GONE:
            return f"the goal's owner {t.owner} is gone ({v.detail})" if v.detail else \
                f"the goal's owner {t.owner} is gone"
        if t.doubt_since is None:
            t.doubt_since = now
        t.detail = v.detail
        if now - t.doubt_since >= self.unresponsive_timeout:
            return (f"the goal's owner {t.owner} has not answered for {now - t.doubt_since:.1f} s"
                    + (f" ({v.detail})" if v.detail else ""))
        return ""
