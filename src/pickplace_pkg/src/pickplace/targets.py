"""What the tree knows of the objects on the belt: the target book and the commander's object frames.

Perception sees objects only under its camera, upstream of the arm; the arm picks them further
down the belt. Between the two the book predicts each object's pose from the belt's motion (as a
conveyor-tracking cell does with the belt encoder): the position advances by the belt speed
integrated over time, so a belt that stops or speeds up moves the prediction with it. While an
object is in the camera's view its observations replace the prediction; an object unseen for
``timing.lost_after`` seconds there is *lost* (taken off the belt, fallen): its frame is removed
and the commander's tracking of it ends ("disappeared"), which the tree handles as the behaviour
exception of a lost object.

* `ObservedObject` / `Observation`: what a perception source gives (one image's objects).
* `ObjectSource` / `BeltSource`: the two sensor interfaces (in-process: the perception loop and
  the conveyor plug-in; ROS: the `objects` and `conveyor/state` topics).
* `TargetBook`: the predicted state and the record (detected, picked, placed, missed, grasp
  attempts, tracking error at grasp) of every object; thread-safe.
* `FrameFeeder`: keeps a moving custom frame per tracked object in the commander
  (``add_custom_transform(..., velocity=)`` / ``update_custom_transform_pose(..., velocity=,
  stamp=)``), from its own thread, so no tick waits for the commander's frame calls.
"""
from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Protocol, Sequence, Tuple

from pickplace.scene import PickPlaceScene

__all__ = ["ObservedObject", "Observation", "ObjectSource", "BeltSource", "ObjectRecord", "Target",
           "TargetBook", "FrameFeeder", "region_interval"]

_log = logging.getLogger("pickplace.targets")
Vec3 = Tuple[float, float, float]


@dataclass(frozen=True)
class ObservedObject:
    """One object in one image: top face centre (belt frame), yaw, velocity, size (l, w, h)."""

    id: int
    position: Vec3
    yaw: float
    velocity: Vec3
    size: Vec3
    shape: str = "box"
    colour: str = ""


@dataclass(frozen=True)
class Observation:
    """The objects seen in one image taken at robot time `stamp`."""

    stamp: float
    objects: Tuple[ObservedObject, ...]


class ObjectSource(Protocol):
    """Perception output: the newest observation (None before the first image)."""

    def latest(self) -> Optional[Observation]:
        ...


class BeltSource(Protocol):
    """The conveyor's state: its speed [m/s] along the belt direction (None: unknown)."""

    def belt_speed(self) -> Optional[float]:
        ...


@dataclass
class ObjectRecord:
    """What happened to one object (the summary's row)."""

    id: int
    first_seen: float
    shape: str = "box"
    size: Vec3 = (0.0, 0.0, 0.0)
    picked: bool = False
    placed: bool = False
    missed: str = ""                      # why it was not placed ("" while open or when placed)
    grasp_attempts: int = 0
    tracking_error_at_grasp: Optional[float] = None   # m, tip to the object frame's grasp pose
    ended: Optional[float] = None         # robot time it was placed or given up

    @property
    def handled(self) -> bool:
        return self.ended is not None

    def as_dict(self) -> Dict[str, Any]:
        return {"id": self.id, "detected": True, "picked": self.picked, "placed": self.placed,
                "missed": bool(self.missed), "reason": self.missed, "grasp_attempts": self.grasp_attempts,
                "tracking_error_at_grasp_mm": None if self.tracking_error_at_grasp is None
                else round(1000.0 * self.tracking_error_at_grasp, 2),
                "shape": self.shape, "size": [round(v, 4) for v in self.size], "first_seen": round(self.first_seen, 3),
                "ended": None if self.ended is None else round(self.ended, 3)}


# States of a target; the first three have a frame in the commander.
SEEN, COASTING, HELD, LOST, GONE, DONE = "seen", "coasting", "held", "lost", "gone", "done"
CARRIED = "carried"     # held, its frame no longer needed (tracking stopped)
_FRAMED = (SEEN, COASTING, HELD)
LOST_FRAMES = 3         # and at least this many newer images without it
BLEND = 0.5             # weight of a new reading of the object the arm follows


@dataclass
class Target:
    """The predicted state of one object at robot time `stamp` (belt frame)."""

    id: int
    frame: str
    position: List[float]
    yaw: float
    velocity: List[float]
    size: Vec3
    stamp: float
    last_seen: float
    state: str = SEEN
    missed_frames: int = 0                # newer images without it
    frame_yaw: float = 0.0                # yaw of its commander frame: the first reading, kept (see _push)
    record: ObjectRecord = field(default=None)  # type: ignore[assignment]

    def predicted(self, t: float) -> List[float]:
        """Position at robot time t at the current velocity."""
        dt = t - self.stamp
        return [p + v * dt for p, v in zip(self.position, self.velocity, strict=True)]

    @property
    def speed(self) -> float:
        return math.sqrt(sum(v * v for v in self.velocity))


def region_interval(position: Sequence[float], velocity: Sequence[float], region: Sequence[float]
                    ) -> Optional[Tuple[float, float]]:
    """(t_enter, t_exit) [s from now] of a point moving at `velocity` in the 2-D `region`
    [xmin, xmax, ymin, ymax]; None if it never is inside (t_exit may be inf, t_enter <= 0 if inside)."""
    t0, t1 = -math.inf, math.inf
    for axis, (lo, hi) in enumerate(((region[0], region[1]), (region[2], region[3]))):
        p, v = float(position[axis]), float(velocity[axis])
        if abs(v) < 1e-9:
            if not lo <= p <= hi:
                return None
            continue
        a, b = (lo - p) / v, (hi - p) / v
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    if t1 < max(t0, 0.0):
        return None
    return t0, t1


class TargetBook:
    """The objects the tree may pick (see the module docstring). `clock()` is robot time."""

    def __init__(self, scene: PickPlaceScene, objects: ObjectSource, belt: Optional[BeltSource],
                 clock: Callable[[], float]) -> None:
        self.scene = scene
        self.settings = scene.settings
        self.objects = objects
        self.belt = belt
        self.clock = clock
        self._lock = threading.RLock()
        self._targets: Dict[int, Target] = {}
        self._records: Dict[int, ObjectRecord] = {}
        self._last_stamp: Optional[float] = None
        self._last_update: Optional[float] = None
        self.belt_speed: Optional[float] = None
        self.engaged: Optional[int] = None     # the object the tree is picking (set by the context)

    # -- the belt --------------------------------------------------------------------------
    def _belt_velocity(self, fallback: Sequence[float]) -> List[float]:
        speed = self.belt.belt_speed() if self.belt is not None else None
        self.belt_speed = speed
        if speed is None:
            return list(fallback)
        return [speed * d for d in self.scene.belt_direction]

    # -- updates (feeder thread) -----------------------------------------------------------
    def update(self, now: Optional[float] = None) -> None:
        """Advance every prediction to `now` and take in a new observation, if any."""
        now = self.clock() if now is None else now
        observation = self.objects.latest()
        with self._lock:
            seen = set()
            new_frame = observation is not None and observation.stamp != self._last_stamp
            if observation is not None and new_frame:
                self._last_stamp = observation.stamp
                for obj in observation.objects:
                    seen.add(obj.id)
                    self._observe(obj, observation.stamp, now)
            for target in self._targets.values():
                if target.id in seen:
                    target.missed_frames = 0
                else:
                    target.missed_frames += 1 if new_frame else 0
                    self._coast(target, now)
            self._last_update = now

    def _observe(self, obj: ObservedObject, stamp: float, now: float) -> None:
        target = self._targets.get(obj.id)
        if target is not None and target.state not in (SEEN, COASTING, LOST):
            return                   # held, placed or given up: a late sighting changes nothing
        if target is not None and target.state == LOST and not target.record.picked:
            target.record.ended, target.record.missed = None, ""     # seen again: it was not lost
        velocity = self._belt_velocity(obj.velocity)
        position = [p + v * max(0.0, now - stamp) for p, v in zip(obj.position, velocity, strict=True)]
        size = (float(obj.size[0]), float(obj.size[1]), float(obj.size[2]))
        if target is None:
            record = self._records.get(obj.id) or ObjectRecord(obj.id, now, obj.shape, size)
            self._records[obj.id] = record
            target = Target(obj.id, f"{self.settings.tracking.frame_prefix}{obj.id}", position, obj.yaw,
                            velocity, size, now, stamp, frame_yaw=float(obj.yaw), record=record)
            self._targets[obj.id] = target
            return
        # Continuous yaw: a box looks the same turned by pi, so a reading pi away is the same pose.
        yaw = float(obj.yaw)
        while yaw - target.yaw > math.pi / 2:
            yaw -= math.pi
        while yaw - target.yaw < -math.pi / 2:
            yaw += math.pi
        if target.id == self.engaged and target.state in (SEEN, COASTING):
            # The arm follows this one: a new reading pulls the prediction half way, so that the
            # perception's noise (and its lag after a belt speed change) does not jerk the arm.
            predicted = target.predicted(now)
            position = [p + BLEND * (o - p) for p, o in zip(predicted, position, strict=True)]
        target.position, target.yaw, target.velocity = position, yaw, velocity
        target.size, target.stamp, target.last_seen, target.state = size, now, stamp, SEEN

    def _coast(self, target: Target, now: float) -> None:
        if target.state == HELD:     # still followed while it is lifted: the frame moves on with the belt
            target.position, target.stamp = target.predicted(now), now
            return
        if target.state not in (SEEN, COASTING):
            return
        # The speed read now applies since the last update (updates come every ~50 ms).
        target.velocity = self._belt_velocity(target.velocity)
        target.position = target.predicted(now)
        target.stamp = now
        in_view = self.scene.perception_region.contains(target.position[:2])
        # The arm hides the object it is picking from the camera: that one is never "lost".
        if in_view and target.id != self.engaged and now - target.last_seen > self.settings.timing.lost_after \
                and target.missed_frames >= LOST_FRAMES:
            target.state = LOST
            self._end(target, f"lost: not seen for {now - target.last_seen:.2f} s inside the camera's view", now)
        elif self.scene.along_belt(target.position) > self.settings.belt.end:
            target.state = GONE
            self._end(target, "fell off the belt's end unpicked", now)
        else:
            target.state = SEEN if in_view else COASTING

    def _end(self, target: Target, reason: str, now: float) -> None:
        record = target.record
        if record.ended is None:
            record.missed = record.missed or reason
            record.ended = now
            _log.info("object %d: %s", target.id, record.missed)

    # -- queries and changes (tick thread) ---------------------------------------------------
    def get(self, object_id: int) -> Optional[Target]:
        with self._lock:
            return self._targets.get(object_id)

    def open_targets(self) -> List[Target]:
        """Objects with a frame that nobody has dealt with yet (not held, not ended)."""
        with self._lock:
            return [t for t in self._targets.values() if t.state in (SEEN, COASTING) and t.record.ended is None]

    def is_trackable(self, object_id: int) -> bool:
        with self._lock:
            target = self._targets.get(object_id)
            return target is not None and target.state in _FRAMED

    def state_at(self, object_id: int, t: Optional[float] = None) -> Optional[Tuple[List[float], float]]:
        """(predicted position, frame yaw) of a framed target at robot time t (default now)."""
        with self._lock:
            target = self._targets.get(object_id)
            if target is None or target.state not in _FRAMED:
                return None
            return target.predicted(self.clock() if t is None else t), target.frame_yaw

    def mark_held(self, object_id: int, tracking_error: Optional[float]) -> None:
        with self._lock:
            target = self._targets[object_id]
            target.state = HELD
            target.record.picked = True
            target.record.tracking_error_at_grasp = tracking_error

    def drop_frame(self, object_id: int) -> None:
        """The held object needs no frame any more (tracking stopped): the feeder removes it."""
        with self._lock:
            target = self._targets.get(object_id)
            if target is not None and target.state == HELD:
                target.state = CARRIED

    def count_attempt(self, object_id: int) -> int:
        with self._lock:
            record = self._targets[object_id].record
            record.grasp_attempts += 1
            return record.grasp_attempts

    def finish(self, object_id: int, *, placed: bool, reason: str = "") -> None:
        """The tree is done with the object: placed, or given up with `reason`."""
        with self._lock:
            target = self._targets.get(object_id)
            if target is None:
                return
            record = target.record
            if record.ended is None:
                record.placed = placed
                record.missed = "" if placed else (reason or "not placed")
                record.ended = self.clock()
                _log.info("object %d: %s", object_id, "placed" if placed else record.missed)
            if target.state in (SEEN, COASTING, HELD, CARRIED):
                target.state = DONE

    def skip(self, object_id: int, reason: str) -> None:
        self.finish(object_id, placed=False, reason=reason)

    def records(self) -> List[ObjectRecord]:
        with self._lock:
            return [dataclass_copy(r) for r in self._records.values()]

    def handled_since(self, t: float) -> int:
        with self._lock:
            return sum(1 for r in self._records.values() if r.ended is not None and r.ended >= t)

    def framed(self) -> List[Target]:
        """Snapshot copies of the targets that should have a commander frame now."""
        with self._lock:
            return [dataclass_copy(t) for t in self._targets.values() if t.state in _FRAMED]

    def known_ids(self) -> List[int]:
        with self._lock:
            return sorted(self._targets)


def dataclass_copy(obj: Any) -> Any:
    import copy
    return copy.copy(obj)


class FrameFeeder:
    """Keeps the commander's moving frames in step with a TargetBook, in its own thread.

    Every `period` s (wall clock): `book.update()`, then for each framed target
    ``add_custom_transform(frame, xyz, rpy, parent_frame, velocity=)`` the first time and
    ``update_custom_transform_pose(frame, xyz, rpy, velocity=, stamp=)`` after; frames of
    targets no longer framed are removed. A failing frame call is logged (once per frame and
    kind) and retried on the next cycle; the thread never dies of it.
    """

    def __init__(self, book: TargetBook, arm_commander: Any, *, period: float = 0.05) -> None:
        self.book = book
        self.arm_commander = arm_commander
        self.period = float(period)
        self.parent = book.settings.belt.frame
        self._frames: Dict[int, str] = {}
        self._errors: set = set()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.cycles = 0

    def start(self) -> "FrameFeeder":
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="pickplace_frames", daemon=True)
            self._thread.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def _run(self) -> None:
        while not self._stop.is_set():
            started = time.monotonic()
            try:
                self.step()
            except Exception as exc:  # noqa: BLE001 - the feeder outlives one bad cycle
                self._report("cycle", exc)
            self._stop.wait(max(0.0, self.period - (time.monotonic() - started)))

    def step(self) -> None:
        """One cycle (also callable directly, e.g. from a test)."""
        self.book.update()
        wanted = {t.id: t for t in self.book.framed()}
        for object_id in [i for i in self._frames if i not in wanted]:
            self._remove(object_id)
        for target in wanted.values():
            self._push(target)
        self.cycles += 1

    def _push(self, target: Target) -> None:
        # The frame keeps the first yaw reading: objects do not turn on the belt, and a frame that
        # turned with each noisy reading would turn the tracked goal (the cup needs no yaw).
        rpy = [0.0, 0.0, target.frame_yaw]
        velocity = list(target.velocity) + [0.0, 0.0, 0.0]
        try:
            if target.id not in self._frames:
                self.arm_commander.add_custom_transform(target.frame, target.position, rpy, parent_frame=self.parent,
                                                        velocity=velocity)
                self._frames[target.id] = target.frame
            else:
                self.arm_commander.update_custom_transform_pose(target.frame, target.position, rpy,
                                                                velocity=velocity, stamp=target.stamp)
        except Exception as exc:  # noqa: BLE001
            self._report(target.frame, exc)

    def _remove(self, object_id: int) -> None:
        frame = self._frames.pop(object_id)
        try:
            if frame in self.arm_commander.list_custom_transforms():
                self.arm_commander.remove_custom_transform(frame)
        except Exception as exc:  # noqa: BLE001
            self._report(frame, exc)

    def _report(self, what: str, exc: Exception) -> None:
        key = (what, type(exc).__name__)
        if key not in self._errors:
            self._errors.add(key)
            _log.warning("frame feeder: %s: %s: %s", what, type(exc).__name__, exc)

    def remove_all(self) -> None:
        for object_id in list(self._frames):
            self._remove(object_id)
