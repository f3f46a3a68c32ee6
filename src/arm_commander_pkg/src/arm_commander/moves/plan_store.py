"""Plans kept for later: plans made ahead of their move and plans that repeat (ROS-free).

A :class:`PlanStore` holds, in a bounded LRU, the plans a core made: the pre-planned ones
(:meth:`MoveRun.run` of a ``plan_only`` run: planned from a given start state, typically the end
of the trajectory executing now) and the executed ones (so the same move between the same named
or scene poses is not planned again). A stored plan is used for a move only when it still
applies, checked against the state measured when the move starts:

* the same request: the same kind, names, frames, flags and settings, numbers within
  :data:`REQUEST_TOLERANCE` (a target the tree computed from the measured end pose differs from
  the one computed ahead from the planned end pose by the arm's tracking error only);
* the same scene: :func:`scene_revision` of the move group (objects, attached objects, walls,
  custom frames, named poses, the end-effector link) is unchanged;
* the same start: every joint of the measured state within :data:`START_TOLERANCE` of the
  plan's first point (:data:`RELATIVE_START_TOLERANCE` when the request's target depends on the
  start: displacements, kept components), well within the driver's start check (0.01 rad).

Otherwise the move is planned as usual. Any scene change therefore invalidates every stored plan
(their revision no longer matches; they age out of the LRU).
"""
from __future__ import annotations

import collections
import contextlib
import dataclasses
import hashlib
import itertools
import math
import threading
import time
from typing import Any, Callable, Optional, Tuple

import numpy as np

from arm_commander.api.requests import MoveKind, MoveRequest

__all__ = ["PlanStore", "StoredPlan", "scene_revision", "requests_match", "START_TOLERANCE",
           "RELATIVE_START_TOLERANCE", "REQUEST_TOLERANCE", "CAPACITY"]

#: [rad] a stored plan of an absolute target applies when the measured start is this close to its first point
START_TOLERANCE = 1e-3
#: [rad] ... of a target relative to the start (displacement, a component kept at its current value)
RELATIVE_START_TOLERANCE = 1e-4
#: [m, rad, ...] numbers of two requests closer than this are the same
REQUEST_TOLERANCE = 1e-4
#: plans kept (least recently used dropped first)
CAPACITY = 32
# Fields that say how a request is issued, not what it asks for.
_IGNORED_FIELDS = ("description",)


@dataclasses.dataclass(frozen=True)
class StoredPlan:
    """One stored plan: its id, request, start (the trajectory's first point), scene revision,
    the MovePlan itself, and whether it was made ahead (``plan_only``) or by an executed move."""

    plan_id: str
    request: MoveRequest
    start: np.ndarray
    revision: str
    plan: Any
    ahead: bool


def _same(a: Any, b: Any, tol: float) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
        return a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(float(a), float(b), rel_tol=0.0, abs_tol=tol)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.allclose(a, b, rtol=0.0, atol=tol))
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y, tol) for x, y in zip(a, b, strict=True))
    if dataclasses.is_dataclass(a) and type(a) is type(b):
        return all(_same(getattr(a, f.name), getattr(b, f.name), tol) for f in dataclasses.fields(a))
    return a == b


def requests_match(a: MoveRequest, b: MoveRequest, tol: float = REQUEST_TOLERANCE) -> bool:
    """Whether two requests ask for the same move (numbers within ``tol``; the description aside)."""
    if type(a) is not type(b):
        return False
    return all(_same(getattr(a, f.name), getattr(b, f.name), tol)
               for f in dataclasses.fields(a) if f.name not in _IGNORED_FIELDS)


def _relative(request: MoveRequest) -> bool:
    """Whether the request's target depends on the start state."""
    if request.kind in (MoveKind.DISPLACEMENT, MoveKind.POSITION, MoveKind.ORIENTATION):
        return True
    if request.kind is MoveKind.JOINT:
        return any(v is None for v in request.joint_positions) or bool(request.joint_names)
    return "None" in repr(request.targets)


def scene_revision(group) -> str:
    """A digest of everything of ``group`` (a MoveGroup) a plan depends on besides the start:
    world and attached objects with their poses and shapes, workspace walls, custom frames,
    named poses, the default end-effector link."""
    h = hashlib.blake2b(digest_size=12)
    with group.locked():
        scene = group.scene
        for name, body in sorted(scene.objects.items()):
            h.update(f"o{name}{body.shape!r}".encode())
            h.update(np.asarray(body.pose, dtype=float).tobytes())
        for name, att in sorted(scene.attached_objects.items()):
            h.update(f"a{name}{att.link}{att.shape!r}{getattr(att, 'touch_links', '')}".encode())
            h.update(np.asarray(getattr(att, "offset", np.eye(4)), dtype=float).tobytes())
        h.update(repr(group.workspace_walls()).encode())
        for name in sorted(group.frames.custom_names()):
            parent, pose = group.frames.custom(name)
            h.update(f"f{name}{parent}".encode())
            h.update(np.asarray(pose, dtype=float).tobytes())
        for name in group.named_poses.names():
            h.update(f"n{name}".encode())
            h.update(group.named_poses.values(name).tobytes())
        h.update(f"e{group.end_effector_link}".encode())
    return h.hexdigest()


class PlanStore:
    """The bounded LRU of stored plans of one core (thread-safe); see the module docstring.

    Counters (for logs, benchmarks and tests): ``planned`` plans made (ahead or not),
    ``hits`` moves that executed a stored plan, ``ahead_hits`` of them pre-planned,
    ``misses`` lookups that found none that applies.
    """

    def __init__(self, capacity: int = CAPACITY, *, enabled: bool = True) -> None:
        if not isinstance(capacity, int) or isinstance(capacity, bool) or capacity < 1:
            raise ValueError(f"plan store capacity: expected an int >= 1, got {capacity!r}")
        self.capacity = capacity
        #: False: nothing is stored or looked up (every move plans; plan_only still plans)
        self.enabled = bool(enabled)
        self._lock = threading.Lock()
        self._plans: "collections.OrderedDict[str, StoredPlan]" = collections.OrderedDict()
        self._ids = itertools.count(1)
        self._pending: list = []   # (request, Event) of the plans being made ahead now
        self.planned = self.hits = self.ahead_hits = self.misses = 0

    def __len__(self) -> int:
        with self._lock:
            return len(self._plans)

    def add(self, request: MoveRequest, plan: Any, revision: str, *, ahead: bool) -> str:
        """Store ``plan`` (a MovePlan) of ``request`` made at scene ``revision``; its id."""
        plan_id = f"plan{next(self._ids)}"
        start = np.array(plan.trajectory.positions[0], dtype=float)
        with self._lock:
            self.planned += 1
            if not self.enabled and not ahead:
                return plan_id
            self._plans[plan_id] = StoredPlan(plan_id, request, start, revision, plan, ahead)
            while len(self._plans) > self.capacity:
                self._plans.popitem(last=False)
        return plan_id

    @contextlib.contextmanager
    def planning_ahead(self, request: MoveRequest):
        """Around the planning of a plan_only run: a move of the same request that starts
        meanwhile waits for it (:meth:`wait_pending`) instead of planning the same again."""
        item = (request, threading.Event())
        with self._lock:
            self._pending.append(item)
        try:
            yield
        finally:
            with self._lock:
                self._pending.remove(item)
            item[1].set()

    def wait_pending(self, request: MoveRequest, timeout: float, cancelled: Callable[[], bool]) -> bool:
        """Wait (at most ``timeout`` s, cancellably) while a plan of ``request`` is being made
        ahead; whether one was."""
        with self._lock:
            events = [e for r, e in self._pending if requests_match(r, request)]
        deadline = time.monotonic() + max(0.0, timeout)
        for event in events:
            while not event.wait(0.02):
                if cancelled() or time.monotonic() >= deadline:
                    return True
        return bool(events)

    def get(self, plan_id: str) -> Optional[StoredPlan]:
        with self._lock:
            return self._plans.get(plan_id)

    def drop(self, plan_id: str) -> bool:
        """Forget a plan (e.g. a pre-planned move that no longer applies); whether it was there."""
        with self._lock:
            return self._plans.pop(plan_id, None) is not None

    def clear(self) -> None:
        with self._lock:
            self._plans.clear()

    def find_ahead(self, request: MoveRequest, q, revision: str) -> Optional[StoredPlan]:
        """The most recent plan made ahead (and not used yet) for ``request`` from state ``q`` at
        ``revision``, left in the store and not counted: a plan_only run asked for a plan that is
        already there."""
        q = np.asarray(q, dtype=float)
        with self._lock:
            for entry in reversed(self._plans.values()):
                if entry.ahead and not _mismatch(entry, request, q, revision):
                    return entry
        return None

    def lookup(self, request: MoveRequest, q, revision: str, plan_id: str = "") -> Tuple[Optional[StoredPlan], str]:
        """The stored plan for ``request`` from measured state ``q`` at ``revision`` (``plan_id``:
        that one only), the most recent first, and why none applies ("" on a hit)."""
        q = np.asarray(q, dtype=float)
        with self._lock:
            if not self.enabled and not plan_id:
                return None, "plan store disabled"
            candidates = [self._plans[plan_id]] if plan_id in self._plans else [] if plan_id else \
                list(reversed(self._plans.values()))
            why = f"no stored plan {plan_id!r}" if plan_id and not candidates else "no stored plan"
            for entry in candidates:
                reason = _mismatch(entry, request, q, revision)
                if not reason:
                    self._plans.move_to_end(entry.plan_id)
                    if entry.ahead:   # a pre-planned move is used once
                        self._plans.pop(entry.plan_id, None)
                    self.hits += 1
                    self.ahead_hits += int(entry.ahead)
                    return entry, ""
                if plan_id:
                    why = f"plan {plan_id!r}: {reason}"
            self.misses += 1
            return None, why


def _mismatch(entry: StoredPlan, request: MoveRequest, q: np.ndarray, revision: str) -> str:
    if entry.revision != revision:
        return "the scene changed since it was planned"
    if not requests_match(entry.request, request):
        return "the request differs"
    if q.shape != entry.start.shape:
        return f"the state has {q.size} joints, the plan {entry.start.size}"
    tol = RELATIVE_START_TOLERANCE if _relative(request) else START_TOLERANCE
    error = float(np.max(np.abs(q - entry.start))) if q.size else 0.0
    if error > tol:
        return f"the arm is {error:.2g} rad from the plan's start (tolerance {tol:g} rad)"
    return ""
