"""A workspace shared by several arms: each arm an obstacle in the others' planning (ROS-free).

:class:`SharedWorkspace` knows every registered arm's sphere model
(:class:`~.arm_spheres.SphereModel`), its current configuration (fed continuously from its
joint states) and the motions it has reserved. The protocol of one move:

1. ``obstacles_for(arm)``: the other arms' current spheres plus their reserved sweeps, merged
   into at most ``max_obstacles`` enclosing spheres (conservative), grown by the padding and the
   planning inflation, as planning-scene spheres named ``<other_arm>/...`` (so a planning failure
   on them names the arm);
2. ``reserve(arm, path_q)``: the planned trajectory's configurations, densified so no sphere
   moves more than ``sweep_step`` between two of them, are checked *atomically* against every
   other arm's current spheres and reserved sweeps (a time-agnostic swept volume:
   conservative): a :class:`Reservation`, or :class:`WorkspaceConflict` naming the other arm and
   the distance;
3. ``release(arm, reservation_id)`` when the move ends, whatever the end.

``wait_for_change(timeout)`` returns when a reservation, release, registration or a
significant state change (``notify_motion`` rad on any joint of an arm that holds no
reservation) happened; a blocked move waits on it and re-plans.

An arm already closer than the padding (placed so, or moved without a reservation) may still
move away: its reservation is refused only if it comes closer than at its start, and its
obstacles never grow into its current spheres. Every method is thread-safe (one lock; the
sphere FK runs outside it).
"""
from __future__ import annotations

import itertools
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from arm_commander.planning.arm_spheres import SphereModel
from arm_commander.planning.collision.shapes import Sphere, WorldBody
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.checks import check_name, finite_float, short_repr

__all__ = ["SharedWorkspace", "Reservation", "WorkspaceConflict", "decimate_spheres", "min_gap", "MAX_MARGIN"]

#: The largest growth of a reservation's spheres [m] (a zone wider than this is a mistake).
MAX_MARGIN = 2.0


class WorkspaceConflict(Exception):
    """A reservation refused: ``blocking_arm`` is within ``distance`` [m] (< the padding) of it."""

    def __init__(self, arm: str, blocking_arm: str, distance: float, detail: str, padding: float,
                 message: Optional[str] = None) -> None:
        super().__init__(message or f"{arm}: the motion would come within {distance:.3f} m of arm {blocking_arm!r} "
                         f"({detail}; padding {padding:.3f} m)")
        self.arm, self.blocking_arm, self.distance, self.detail = arm, blocking_arm, distance, detail


@dataclass(frozen=True)
class Reservation:
    """A granted motion: its id, arm, and swept spheres (centres (k, 3), radii (k,))."""

    id: str
    arm: str
    centres: np.ndarray = field(repr=False)
    radii: np.ndarray = field(repr=False)


@dataclass
class _Arm:
    model: SphereModel
    q: Optional[np.ndarray] = None
    centres: Optional[np.ndarray] = None
    notified_q: Optional[np.ndarray] = None
    reservations: Dict[str, Reservation] = field(default_factory=dict)


def _radius_classes(radii: np.ndarray, ratio: float = 1.25) -> List[np.ndarray]:
    """Indices of ``radii`` in classes whose largest radius is at most ``ratio`` times the smallest."""
    order = np.argsort(radii)
    classes, start = [], 0
    for k in range(1, len(order) + 1):
        if k == len(order) or radii[order[k]] > ratio * max(radii[order[start]], 1e-6):
            classes.append(order[start:k])
            start = k
    return classes


def min_gap(ca: np.ndarray, ra: np.ndarray, cb: np.ndarray, rb: np.ndarray,
            cutoff: Optional[float] = None, stop_below: Optional[float] = None) -> Tuple[float, int, int]:
    """Smallest surface gap between two sphere sets (negative: overlap) and the pair (i, j).

    With ``cutoff``, only pairs closer than it are examined: inf and (-1, -1) mean "no gap below
    ``cutoff``". KD-trees per class of similar radii: the nearest centre rules most spheres out,
    the exact pairs are computed for the rest only (a sweep holds thousands of spheres). With
    ``stop_below``, the search ends at the first class with a gap below it (a refusal needs no more)."""
    if len(ca) == 0 or len(cb) == 0:
        return float("inf"), -1, -1
    if cutoff is None:
        gaps = np.linalg.norm(ca[:, None, :] - cb[None, :, :], axis=2) - ra[:, None] - rb[None, :]
        i, j = divmod(int(np.argmin(gaps)), len(cb))
        return float(gaps[i, j]), i, j
    from scipy.spatial import cKDTree

    best: Tuple[float, int, int] = (float("inf"), -1, -1)
    for idx in _radius_classes(rb):
        tree, rmax = cKDTree(cb[idx]), float(rb[idx].max())
        nearest, _ = tree.query(ca, k=1)
        unsure = np.flatnonzero(nearest - ra - rmax < cutoff)
        if len(unsure) == 0:
            continue
        near = tree.query_ball_point(ca[unsure], ra[unsure] + rmax + cutoff)
        rows = np.repeat(unsure, [len(n) for n in near])
        if len(rows) == 0:
            continue
        cols = idx[np.fromiter(itertools.chain.from_iterable(near), dtype=np.int64, count=len(rows))]
        gaps = np.linalg.norm(ca[rows] - cb[cols], axis=1) - ra[rows] - rb[cols]
        k = int(np.argmin(gaps))
        if gaps[k] < best[0]:
            best = (float(gaps[k]), int(rows[k]), int(cols[k]))
        if stop_below is not None and best[0] < stop_below:
            break
    return best


def decimate_spheres(centres: np.ndarray, radii: np.ndarray, max_count: int,
                     cell: float = 0.05) -> Tuple[np.ndarray, np.ndarray]:
    """At most ``max_count`` spheres enclosing the given ones (grid clustering, the cell growing
    by 1.5 until few enough clusters; each cluster's sphere encloses its members)."""
    centres, radii = np.asarray(centres, dtype=float).reshape(-1, 3), np.asarray(radii, dtype=float).reshape(-1)
    if len(centres) <= max_count:
        return centres, radii
    while True:
        keys = np.floor(centres / cell).astype(np.int64)
        _, inverse = np.unique(keys, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        count = int(inverse.max()) + 1
        if count <= max_count:
            break
        cell *= 1.5
    lo = np.full((count, 3), np.inf)
    hi = np.full((count, 3), -np.inf)
    np.minimum.at(lo, inverse, centres)
    np.maximum.at(hi, inverse, centres)
    mid = (lo + hi) / 2.0
    out = np.zeros(count)
    np.maximum.at(out, inverse, np.linalg.norm(centres - mid[inverse], axis=1) + radii)
    return mid, out



def wait_for_version(cond: threading.Condition, current: Callable[[], int], timeout: float,
                     since: Optional[int] = None) -> bool:
    """Wait on ``cond`` at most ``timeout`` wall seconds for ``current()`` (read under ``cond``) to
    differ from ``since`` (default: its value now); True if it did. Shared by the in-process
    workspace and the arbiter's ROS client."""
    deadline = time.monotonic() + max(0.0, float(timeout))
    with cond:
        start = current() if since is None else since
        while current() == start:
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            cond.wait(left)
        return True

class SharedWorkspace:
    """The arms of one cell, their states and reserved motions (see the module docstring)."""

    def __init__(self, padding: float = 0.05, *, planning_inflation: float = 0.04, max_obstacles: int = 160,
                 sweep_step: float = 0.03, notify_motion: float = 0.02) -> None:
        """Args:
            padding: the smallest allowed gap between two arms' sphere models [m].
            planning_inflation: added to the obstacles' radii beyond the padding, for the gap
                between the planning arm's collision geometry and its own (larger) spheres [m].
            max_obstacles: bound on the spheres :meth:`obstacles_for` returns.
            sweep_step: largest motion of a sphere between two checked configurations [m].
            notify_motion: a state change of this much on a joint wakes :meth:`wait_for_change` [rad].
        """
        self.padding = finite_float(padding, "padding", error=InvalidInputError, non_negative=True)
        self.planning_inflation = finite_float(planning_inflation, "planning_inflation", error=InvalidInputError,
                                               non_negative=True)
        if not isinstance(max_obstacles, int) or max_obstacles < 1:
            raise InvalidInputError(f"max_obstacles: expected a positive integer, got {short_repr(max_obstacles)}")
        self.max_obstacles = max_obstacles
        self.sweep_step = finite_float(sweep_step, "sweep_step", error=InvalidInputError, positive=True)
        self.notify_motion = finite_float(notify_motion, "notify_motion", error=InvalidInputError, positive=True)
        self._arms: Dict[str, _Arm] = {}
        self._cond = threading.Condition(threading.Lock())
        self._version = 0
        self._ids = itertools.count(1)

    # ------------------------------------------------------------------ arms and states
    def register(self, arm: str, sphere_model: SphereModel) -> None:
        """Add ``arm`` (a unique name) with its sphere model; re-registering replaces the model."""
        check_name(arm, "arm name", error=InvalidInputError)
        if not isinstance(sphere_model, SphereModel):
            raise InvalidInputError(f"register {arm!r}: expected a SphereModel, got {short_repr(sphere_model)}")
        with self._cond:
            self._arms[arm] = _Arm(sphere_model)
            self._changed()

    def arms(self) -> Tuple[str, ...]:
        with self._cond:
            return tuple(self._arms)

    def _arm(self, arm: str) -> _Arm:
        entry = self._arms.get(arm)
        if entry is None:
            raise UnknownNameError("arm", arm, tuple(self._arms))
        return entry

    def update_state(self, arm: str, q, wait: bool = True) -> bool:
        """The arm's current configuration (call it with every joint state). ``wait=False``
        (a driver's thread): skipped, returning False, while another call holds the lock
        (a reservation check); the caller gives the next state instead."""
        # The model read without the lock (a dict read is atomic; a re-registration meanwhile
        # gets the next state): a driver thread must not wait here while a reservation is checked.
        model = self._arm(arm).model
        q = model.robot.check_configuration(q, f"{arm} configuration")
        centres = model.centres(q)
        if not self._cond.acquire(blocking=wait):
            return False
        try:
            self._update_locked(arm, q, centres)
        finally:
            self._cond.release()
        return True

    def _update_locked(self, arm: str, q: np.ndarray, centres: np.ndarray) -> None:
        entry = self._arm(arm)
        entry.q, entry.centres = q, centres
        # A motion inside its own reservation changes nothing for the others (its sweep is
        # already their obstacle): only an arm moving without one wakes the waiting moves.
        if entry.reservations:
            return
        if entry.notified_q is None or float(np.max(np.abs(q - entry.notified_q))) > self.notify_motion:
            entry.notified_q = q
            self._changed()

    def _changed(self) -> None:
        self._version += 1
        self._cond.notify_all()

    @property
    def version(self) -> int:
        """Counts the changes :meth:`wait_for_change` reports."""
        with self._cond:
            return self._version

    def wait_for_change(self, timeout: float, since: Optional[int] = None) -> bool:
        """Wait at most ``timeout`` [wall s] for a change after version ``since`` (default: now);
        True if one happened."""
        return wait_for_version(self._cond, lambda: self._version, timeout, since)

    # ------------------------------------------------------------------ reservations
    def _sweep(self, model: SphereModel, path_q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Spheres over the path, densified so no centre moves more than sweep_step between samples."""
        C = model.centres_many(path_q)
        if len(path_q) > 1:
            moves = np.linalg.norm(np.diff(C, axis=0), axis=2).max(axis=1)
            parts = [C[:1]]
            for i, move in enumerate(moves):
                k = int(np.ceil(move / self.sweep_step))
                if k > 1:
                    s = np.linspace(0.0, 1.0, k + 1)[1:-1, None]
                    parts.append(model.centres_many(path_q[i] + s * (path_q[i + 1] - path_q[i])))
                parts.append(C[i + 1:i + 2])
            C = np.concatenate(parts)
        radii = np.broadcast_to(model.radii + self.sweep_step / 2.0, C.shape[:2]).reshape(-1)
        return C.reshape(-1, 3), radii

    def reserve(self, arm: str, path_q, margin: float = 0.0) -> Reservation:
        """Reserve the motion through configurations ``path_q`` (m, nq), every swept sphere grown
        by ``margin`` [m] (a zone around a streamed motion), or raise :class:`WorkspaceConflict`
        naming the closest other arm, or an other arm whose state is not known yet (nothing
        reserved then). The arm's earlier reservations are dropped (one motion at a time)."""
        margin = finite_float(margin, f"reserve {arm!r}: margin", non_negative=True, error=InvalidInputError)
        if margin > MAX_MARGIN:
            raise InvalidInputError(f"reserve {arm!r}: margin {margin:g} m is over {MAX_MARGIN:g} m")
        with self._cond:
            model = self._arm(arm).model
        Q = np.asarray(path_q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != model.robot.nq or len(Q) == 0 or not np.all(np.isfinite(Q)):
            raise InvalidInputError(f"reserve {arm!r}: path_q must be a finite (m, {model.robot.nq}) array "
                                    f"with m >= 1, got {short_repr(path_q)}")
        centres, radii = self._sweep(model, Q)
        radii = radii + margin
        with self._cond:
            own = self._arm(arm)
            for other, entry in self._arms.items():
                if other == arm:
                    continue
                if entry.centres is None:   # where it is is unknown: nothing may be granted near it
                    raise WorkspaceConflict(arm, other, float("nan"), "", self.padding,
                                            message=f"{arm}: arm {other!r} has no joint state yet (its joint "
                                                    "states never reached the workspace): nothing is reserved")
                self._check_against(arm, centres, radii, other, entry, model)
            # An arm runs one motion at a time: a new reservation replaces what a failed release
            # may have left behind (it would block the others for good).
            own.reservations.clear()
            res = Reservation(f"{arm}-{next(self._ids)}", arm, centres, radii)
            own.reservations[res.id] = res
            self._changed()
            return res

    def _check_against(self, arm: str, centres, radii, other: str, entry: _Arm, model: SphereModel) -> None:
        """Refuse a sweep closer than the padding to ``other`` -- or, when its start is already
        closer (arms placed close, or moved without a reservation), closer than at its start:
        an arm may always move away."""
        n = len(model.radii)
        sets = []
        if entry.centres is not None:
            sets.append(("{link} where it is now", entry.centres, entry.model.radii, entry.model.links))
        for res in entry.reservations.values():
            sets.append((f"reserved motion {res.id} ({{link}})", res.centres, res.radii, entry.model.links))
        for what, oc, orad, olinks in sets:
            limit = self.padding
            start_gap = min_gap(centres[:n], model.radii, oc, orad, cutoff=self.padding)[0]
            if start_gap < self.padding:
                limit = start_gap - self.sweep_step / 2.0 - 1e-3
            gap, i, j = min_gap(centres, radii, oc, orad, cutoff=self.padding, stop_below=limit)
            if gap < limit:
                mine, theirs = model.links[i % len(model.links)], olinks[j % len(olinks)]
                raise WorkspaceConflict(arm, other, gap, f"{mine} near {other}'s " + what.format(link=theirs),
                                        self.padding)

    def release(self, arm: str, reservation_id: str) -> bool:
        """Drop a reservation; False if it was not held (already released)."""
        with self._cond:
            held = self._arm(arm).reservations.pop(reservation_id, None)
            if held is not None:
                self._changed()
            return held is not None

    def reservations(self, arm: str) -> Tuple[str, ...]:
        with self._cond:
            return tuple(self._arm(arm).reservations)

    # ------------------------------------------------------------------ obstacles and distances
    def obstacles_for(self, arm: str) -> List[WorldBody]:
        """The other arms as planning-scene spheres (current state + reserved sweeps), at most
        ``max_obstacles`` in all, radii grown by padding + planning_inflation (less where that would
        reach ``arm``'s own current spheres: its start state stays free), named
        ``<other_arm>/<link>/<k>`` (current spheres) or ``<other_arm>/motion/<k>`` (merged), posed in
        ``arm``'s base frame (its sphere model's ``base_pose`` undone)."""
        with self._cond:
            to_base = np.linalg.inv(self._arm(arm).model.base_pose)
            others = [(name, e.model, e.centres, list(e.reservations.values()))
                      for name, e in self._arms.items() if name != arm]
            mine = self._arms[arm].centres, self._arms[arm].model.radii
        others = [o for o in others if o[2] is not None or o[3]]
        if not others:
            return []
        share = max(1, self.max_obstacles // len(others))
        grow = self.padding + self.planning_inflation
        bodies: List[WorldBody] = []
        for name, model, current, reservations in others:
            parts_c = [current] if current is not None else []
            parts_r = [model.radii] if current is not None else []
            parts_c += [r.centres for r in reservations]
            parts_r += [r.radii for r in reservations]
            C, R = np.concatenate(parts_c), np.concatenate(parts_r)
            if not reservations and len(C) <= share:
                labels = list(model.labels)
            else:
                C, R = decimate_spheres(C, R, share)
                labels = [f"motion/{k}" for k in range(len(C))]
            room = np.full(len(C), grow)
            if mine[0] is not None:   # never grown into the planning arm where it is now (it may leave)
                near = np.linalg.norm(C[:, None, :] - mine[0][None], axis=2) - R[:, None] - mine[1][None]
                room = np.clip(near.min(axis=1) - 0.005, 0.0, grow)
            for label, c, r, extra in zip(labels, C, R, room, strict=True):
                pose = np.eye(4)
                pose[:3, 3] = to_base[:3, :3] @ c + to_base[:3, 3]
                bodies.append(WorldBody(f"{name}/{label}", Sphere(float(r + extra)), pose))
        return bodies

    def min_distance(self) -> Tuple[float, str, str]:
        """Closest approach between any two arms' current sphere models now [m] (inf when fewer
        than two have a state), and the two arms."""
        with self._cond:
            current = [(n, e.centres, e.model.radii) for n, e in self._arms.items() if e.centres is not None]
        best = (float("inf"), "", "")
        for (a, ca, ra), (b, cb, rb) in itertools.combinations(current, 2):
            gap = min_gap(ca, ra, cb, rb)[0]
            if gap < best[0]:
                best = (gap, a, b)
        return best

    def blocking_arm(self, message: str, arm: str) -> Optional[str]:
        """The other arm whose obstacle a planning failure message names (``<other>/...``), if any."""
        for other in self.arms():
            if other != arm and f"{other}/" in message:
                return other
        return None
