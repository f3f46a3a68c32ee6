"""Identities and velocities across frames.

Each frame's detections are matched to the tracks' predictions at the frame's time (greedy,
nearest first, within ``gate`` and of the same shape). A matched track's velocity and yaw rate
are the slopes of a least-squares line through its observations of the last
``velocity_window`` seconds (at most ``max_window`` of them), and its published pose is that
line at the frame's time: smoothing without lag for a constant belt speed.

A track that is not seen while its prediction is in view (`in_view`) counts a miss; after
``max_missed`` misses it is lost. A track whose prediction has left the view (the camera sees
only part of the belt) coasts: it is predicted along the belt at the belt's velocity when one is
known (`set_belt_velocity`, e.g. from the conveyor's state) or at its own last estimate, until it
passes the belt's end or ``coast_time`` runs out. Tracks are published from
``min_observations`` observations on.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, Deque, Dict, List, Optional, Sequence, Tuple

import numpy as np

from pickplace.perception.config import BeltRegion, TrackerConfig
from pickplace.perception.detector import Detection, vec3, wrap_yaw

__all__ = ["TrackedObject", "Tracker"]

InView = Callable[[np.ndarray, float], bool]


@dataclass(frozen=True)
class TrackedObject:
    """One track at one frame's time: what the perception node publishes."""

    id: int
    stamp: float
    position: Tuple[float, float, float]          # top face centre
    yaw: float                                    # rad, continuous along the track (symmetric: mod pi)
    velocity: Tuple[float, float, float]
    yaw_rate: float
    size: Tuple[float, float, float]
    shape: str
    colour: str
    confidence: float
    observations: int
    seen: bool                                    # measured in this frame (else predicted)
    state: str                                    # tracking | missed | coasting


class _Track:
    def __init__(self, track_id: int, detection: Detection, stamp: float, window: int) -> None:
        self.id = track_id
        self.shape = detection.shape
        self.size = detection.size
        self.colour = detection.colour
        self.confidence = detection.confidence
        self.period = detection.yaw_period
        self.history: Deque[Tuple[float, float, float, float, float]] = deque(maxlen=window)
        self.observations = 0
        self.missed = 0
        self.coast_since: Optional[float] = None
        # Prediction anchor: position, yaw, velocity, yaw rate at time t0.
        self.t0 = stamp
        self.p0 = np.array(detection.position, dtype=float)
        self.yaw0 = detection.yaw
        self.v = np.zeros(3)
        self.w = 0.0

    def predict(self, t: float) -> Tuple[np.ndarray, float]:
        dt = t - self.t0
        return self.p0 + self.v * dt, self.yaw0 + self.w * dt

    def unwrap(self, yaw: float, reference: float) -> float:
        """yaw moved by whole symmetry periods to lie nearest `reference`."""
        if self.period is None:
            return 0.0
        return reference + wrap_yaw(yaw - reference, self.period)

    def observe(self, detection: Detection, stamp: float, window_time: float) -> None:
        _, predicted_yaw = self.predict(stamp)
        yaw = self.unwrap(detection.yaw, predicted_yaw)
        x, y, z = detection.position
        self.history.append((stamp, x, y, z, yaw))
        while len(self.history) > 2 and stamp - self.history[0][0] > window_time:
            self.history.popleft()
        self.observations += 1
        self.missed = 0
        self.coast_since = None
        self.colour = detection.colour
        self.confidence = 0.8 * self.confidence + 0.2 * detection.confidence
        self._fit(stamp)

    def _fit(self, stamp: float) -> None:
        h = np.array(self.history)
        if len(h) == 1:
            self.t0, self.p0, self.yaw0 = stamp, h[0, 1:4].copy(), float(h[0, 4])
            return
        t = h[:, 0] - stamp
        A = np.column_stack([np.ones_like(t), t])
        coef, *_ = np.linalg.lstsq(A, h[:, 1:5], rcond=None)
        self.t0 = stamp
        self.p0 = coef[0, :3].copy()
        self.p0[2] = float(np.median(h[:, 3]))   # objects lie on the belt: no vertical motion
        self.v = np.array([coef[1, 0], coef[1, 1], 0.0])
        self.yaw0 = float(coef[0, 3]) if self.period is not None else 0.0
        self.w = float(coef[1, 3]) if self.period is not None else 0.0

    def reanchor(self, t: float, velocity: Optional[np.ndarray]) -> None:
        """Move the prediction anchor to t (and to the belt's velocity while coasting)."""
        self.p0, self.yaw0 = self.predict(t)
        self.t0 = t
        if velocity is not None:
            self.v = np.array(velocity, dtype=float)
            self.w = 0.0


class Tracker:
    """Tracks objects across frames (see the module docstring). Not thread-safe: one caller."""

    def __init__(self, config: TrackerConfig, belt: BeltRegion) -> None:
        self.config = config
        self.belt = belt
        self._tracks: Dict[int, _Track] = {}
        self._next_id = 1
        self._belt_velocity: Optional[np.ndarray] = None
        self._last_stamp: Optional[float] = None
        self.lost: List[Tuple[int, float, str]] = []     # (id, time, why) of tracks ended so far

    def set_belt_velocity(self, speed: Optional[float], stamp: Optional[float] = None) -> None:
        """The belt's surface speed [m/s] along its direction (None: not known), in force from
        `stamp` [s] (default: the last frame's time): the tracks out of view move with it."""
        if speed is None:
            self._belt_velocity = None
            return
        d = np.array(self.belt.direction, dtype=float)
        velocity = float(speed) * d / np.linalg.norm(d)
        since = stamp if stamp is not None else self._last_stamp
        for track in self._tracks.values():
            if track.coast_since is not None and since is not None:
                track.reanchor(max(since, track.t0), velocity)
        self._belt_velocity = velocity

    def forget(self, track_id: int) -> bool:
        """Drop a track (e.g. its object was picked); True when there was one."""
        return self._tracks.pop(int(track_id), None) is not None

    @property
    def track_ids(self) -> List[int]:
        return sorted(self._tracks)

    def update(self, detections: Sequence[Detection], stamp: float, in_view: InView) -> List[TrackedObject]:
        """Match one frame's detections (taken at `stamp` s); the published tracks after it.

        in_view(position, radius): whether a disc on the belt is wholly measurable in the image.
        """
        if self._last_stamp is not None and stamp < self._last_stamp:
            raise ValueError(f"frame at t = {stamp:.3f} s is older than the last one ({self._last_stamp:.3f} s)")
        self._last_stamp = stamp
        matched = self._associate(detections, stamp)
        cfg = self.config
        seen = set()
        for track_id, detection in matched:
            self._tracks[track_id].observe(detection, stamp, cfg.velocity_window)
            seen.add(track_id)
        for track in list(self._tracks.values()):
            if track.id not in seen:
                self._unseen(track, stamp, in_view)
        used = {id(d) for _, d in matched}
        for detection in detections:
            if id(detection) not in used:
                track = _Track(self._next_id, detection, stamp, cfg.max_window)
                track.observe(detection, stamp, cfg.velocity_window)
                if self._belt_velocity is not None:
                    track.v = self._belt_velocity.copy()   # the prediction until a second observation
                self._tracks[track.id] = track
                self._next_id += 1
                seen.add(track.id)
        return [self._report(t, stamp, t.id in seen) for t in sorted(self._tracks.values(), key=lambda t: t.id)
                if t.observations >= cfg.min_observations]

    # ------------------------------------------------------------------ internals
    def _associate(self, detections: Sequence[Detection], stamp: float) -> List[Tuple[int, Detection]]:
        pairs = []
        for track in self._tracks.values():
            predicted, _ = track.predict(stamp)
            for k, d in enumerate(detections):
                if d.shape != track.shape:
                    continue
                distance = float(np.hypot(d.position[0] - predicted[0], d.position[1] - predicted[1]))
                if distance <= self.config.gate:
                    pairs.append((distance, track.id, k))
        pairs.sort()
        used_tracks, used_detections, out = set(), set(), []
        for _, track_id, k in pairs:
            if track_id in used_tracks or k in used_detections:
                continue
            used_tracks.add(track_id)
            used_detections.add(k)
            out.append((track_id, detections[k]))
        return out

    def _unseen(self, track: _Track, stamp: float, in_view: InView) -> None:
        cfg = self.config
        predicted, _ = track.predict(stamp)
        radius = 0.5 * math.hypot(track.size[0], track.size[1])
        if not self.belt.contains(predicted[0], predicted[1], cfg.belt_margin):
            self._end(track, stamp, "left the belt")
        elif in_view(predicted, radius):
            track.missed += 1
            if track.missed > cfg.max_missed:
                self._end(track, stamp, f"not seen in {track.missed} frames while in view")
        else:
            if track.coast_since is None:
                track.coast_since = stamp
            track.reanchor(stamp, self._belt_velocity)
            if stamp - track.coast_since > cfg.coast_time:
                self._end(track, stamp, f"out of view for more than {cfg.coast_time:g} s")

    def _end(self, track: _Track, stamp: float, why: str) -> None:
        self._tracks.pop(track.id, None)
        self.lost.append((track.id, stamp, why))
        del self.lost[:-100]

    def _report(self, track: _Track, stamp: float, seen: bool) -> TrackedObject:
        # The yaw stays continuous over the track's life (not folded at +-90 deg): a frame that
        # flipped by 180 deg between images would turn the arm's wrist while it follows.
        position, yaw = track.predict(stamp)
        state = "tracking" if seen else ("coasting" if track.coast_since is not None else "missed")
        confidence = track.confidence if seen else track.confidence * (0.9 if state == "coasting" else 0.5)
        return TrackedObject(track.id, stamp, vec3(position), float(yaw), vec3(track.v), float(track.w), track.size,
                             track.shape, track.colour, float(confidence), track.observations, seen, state)
