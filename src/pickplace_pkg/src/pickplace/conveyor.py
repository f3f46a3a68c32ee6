"""The conveyor in the simulator: a sim plug-in (``pickplace.conveyor:conveyor_plugin``).

The belt is a static body whose surface moves: every physics step each object touching it gets
the friction force that drives it towards the belt's velocity, ``F = -m (v - v_belt) / dt``
bounded by ``friction * m * g`` (Coulomb), so objects accelerate with the belt, slide when it
changes speed faster than friction allows, and PyBullet integrates their motion (nothing is
teleported). Bullet's own friction on the belt is switched off so that it does not brake them.

A seeded spawner puts objects of a small set of kinds (boxes, cylinders) and colours on the
belt's upstream end at an interval, with a random lateral offset and yaw; `spawn()` adds one on
request. Objects are counted by where they are: on the belt, past its end in the reject area
(`rejected`, then removed), fallen below the bin's rim inside it (`in_bin`, then removed: the bin
is a chute, as a real cell's bin is emptied, so released objects never pile up over its rim and
roll off; `true_objects()` keeps the last IN_BIN_KEPT of them at the pose where they were counted),
anywhere else at rest below the belt (`dropped`, then removed). An object attached to anything by a constraint (the
suction cup) is held, counted nowhere. `true_objects()` gives their true poses for scoring.

Every public method is thread-safe and never blocks on the simulation; the hooks run in the
simulation thread. The settings come from the cell description's ``conveyor`` extra
(:class:`pickplace.cell_model.ConveyorSettings`, written by :mod:`pickplace.cell`).
"""
from __future__ import annotations

import math
import threading
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import pybullet

from arm_commander.validation.checks import finite_float, short_repr
from pickplace.cell_model import ConveyorSettings, ObjectKind

__all__ = ["Conveyor", "ConveyorCounts", "ObjectTruth", "conveyor_plugin", "GRAVITY"]

GRAVITY = 9.81
# Objects are classified every this many physics steps (20 Hz at 500 Hz physics).
CLASSIFY_STEPS = 25
# Below this speed [m/s] an object off the belt counts as at rest.
REST_SPEED = 0.02
# Free belt length needed at the spawn point [m] (a stopped belt does not pile objects up).
SPAWN_CLEARANCE = 0.14
# How many objects gone down the bin's chute `true_objects()` still reports (where = in_bin).
IN_BIN_KEPT = 50


@dataclass(frozen=True)
class ConveyorCounts:
    """The conveyor's state (pickplace_pkg/ConveyorState)."""

    time: float
    speed: float
    running: bool
    spawned: int
    on_belt: int
    rejected: int
    in_bin: int
    dropped: int


@dataclass(frozen=True)
class ObjectTruth:
    """The true state of one spawned object (for scoring perception; never for control).

    ``pose``: 4x4 world pose of its centre; ``top_pose``: of its top face centre (what the
    perception reports); ``where``: on_belt | held | moving | in_bin."""

    id: int
    name: str
    shape: str
    size: Tuple[float, float, float]
    colour: str
    pose: np.ndarray
    top_pose: np.ndarray
    linear_velocity: Tuple[float, float, float]
    yaw_rate: float
    where: str
    time: float


@dataclass
class _Object:
    id: int
    name: str
    body: int
    kind: ObjectKind
    colour: str
    where: str = "on_belt"


class Conveyor:
    """The plug-in (hooks ``after_world_built`` and ``before_step``) and its thread-safe API."""

    def __init__(self, settings: ConveyorSettings):
        self.settings = s = settings
        self._lock = threading.Lock()
        self._speed = float(s.speed)
        self._rng = np.random.default_rng(s.spawn.seed)
        self._interval = float(s.spawn.interval)
        self._last_spawn: Optional[float] = None    # sim time of the last timed spawn
        self._requests: List[Tuple[Future, Dict[str, Any]]] = []
        self._objects: Dict[int, _Object] = {}      # by body id
        self._counts = {"spawned": 0, "rejected": 0, "in_bin": 0, "dropped": 0}
        self._truth: List[ObjectTruth] = []
        self._in_bin: List[ObjectTruth] = []        # the last IN_BIN_KEPT objects gone down the chute
        self._state = ConveyorCounts(0.0, self._speed, self._speed > 0, 0, 0, 0, 0, 0)
        self._world: Any = None
        self._belt = -1
        self._steps = 0

    # ------------------------------------------------------------------ thread-safe API
    @property
    def max_speed(self) -> float:
        return self.settings.max_speed

    def set_speed(self, speed: Any) -> Tuple[bool, str]:
        """Set the belt speed [m/s] from the next step; (False, reason) outside 0 .. max_speed."""
        try:
            value = finite_float(speed, "belt speed", non_negative=True, maximum=self.settings.max_speed)
        except ValueError as exc:
            return False, f"{exc} (0 .. {self.settings.max_speed:g} m/s)"
        with self._lock:
            self._speed = value
        return True, f"belt speed {value:g} m/s" if value > 0 else "belt stopped"

    def speed(self) -> float:
        """The belt speed set [m/s]."""
        with self._lock:
            return self._speed

    def set_spawn_interval(self, interval: Any) -> Tuple[bool, str]:
        """Seconds of sim time between spawned objects (0: on request only)."""
        try:
            value = finite_float(interval, "spawn interval", non_negative=True)
        except ValueError as exc:
            return False, str(exc)
        with self._lock:
            self._interval = value
        return True, f"spawn interval {value:g} s" if value > 0 else "spawning on request only"

    def spawn(self, *, kind: Optional[int] = None, colour: Optional[str] = None, x: Optional[float] = None,
              lateral: Optional[float] = None, yaw: Optional[float] = None) -> "Future[str]":
        """Put one object on the belt at the next step; the Future gives its name. ``kind``
        indexes the spawn kinds, ``colour`` names a spawn colour, ``x`` is along the belt from
        its upstream end, ``lateral`` across it (+ = world +y), ``yaw`` about z; unset ones are
        drawn from the seeded generator. ValueError (in the Future) for a bad value."""
        future: Future = Future()
        sp = self.settings.spawn
        try:
            if kind is not None and not (isinstance(kind, int) and 0 <= kind < len(sp.kinds)):
                raise ValueError(f"kind {short_repr(kind)}: expected an index 0 .. {len(sp.kinds) - 1}")
            if colour is not None and colour not in sp.colours:
                raise ValueError(f"colour {short_repr(colour)}: expected one of {sorted(sp.colours)}")
            if x is not None:
                finite_float(x, "x", minimum=0.0, maximum=self.settings.length)
            if lateral is not None:
                finite_float(lateral, "lateral", minimum=-self.settings.width / 2, maximum=self.settings.width / 2)
            if yaw is not None:
                finite_float(yaw, "yaw")
        except ValueError as exc:
            future.set_exception(ValueError(str(exc)))
            return future
        with self._lock:
            self._requests.append((future, {"kind": kind, "colour": colour, "x": x, "lateral": lateral, "yaw": yaw}))
        return future

    def state(self) -> ConveyorCounts:
        """The counts as of the last classification (at most CLASSIFY_STEPS physics steps old)."""
        with self._lock:
            return self._state

    def true_objects(self) -> List[ObjectTruth]:
        """The true state of every object on the belt, held, moving or in the bin."""
        with self._lock:
            return list(self._truth)

    # ------------------------------------------------------------------ hooks (simulation thread)
    def after_world_built(self, world: Any, bodies: Any) -> None:
        if bodies is None:
            raise ValueError("the conveyor plug-in needs the cell's bodies (no cell description given)")
        self._world = world
        self._belt = bodies.body_id(self.settings.belt_body)
        # The belt drives the objects itself (before_step); Bullet's friction would brake them.
        world.client.changeDynamics(self._belt, -1, lateralFriction=0.0, spinningFriction=0.0,
                                    rollingFriction=0.0)

    def before_step(self, world: Any, time: float, dt: float, io: Any) -> None:
        with self._lock:
            speed, interval = self._speed, self._interval
            requests, self._requests = self._requests, []
        for future, options in requests:
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(self._spawn(time, **options))
                except Exception as exc:  # the caller's Future carries it
                    future.set_exception(exc)
        due = self._last_spawn is None or time >= self._last_spawn + interval - 1e-9
        if interval > 0 and due and self._may_spawn():
            self._spawn(time)
            self._last_spawn = time
        self._drive(speed, dt)
        self._steps += 1
        if self._steps % CLASSIFY_STEPS == 0:
            self._classify(time, speed)

    # ------------------------------------------------------------------ internals
    def _may_spawn(self) -> bool:
        sp = self.settings.spawn
        if sp.max_objects and self._counts["spawned"] >= sp.max_objects:
            return False
        c, s = self._world.client, self.settings
        x0 = s.x_start + sp.x_offset
        for obj in self._objects.values():
            pos = c.getBasePositionAndOrientation(obj.body)[0]
            if obj.where == "on_belt" and abs(pos[0] - x0) < SPAWN_CLEARANCE:
                return False
        return True

    def _spawn(self, time: float, kind: Optional[int] = None, colour: Optional[str] = None,
               x: Optional[float] = None, lateral: Optional[float] = None, yaw: Optional[float] = None) -> str:
        s, sp = self.settings, self.settings.spawn
        rng = self._rng
        # Always four draws in this order, so explicit values do not shift the sequence.
        draws = (int(rng.integers(len(sp.kinds))), int(rng.integers(len(sp.colours))),
                 float(rng.uniform(-1.0, 1.0)), float(rng.uniform(-1.0, 1.0)))
        k = sp.kinds[draws[0] if kind is None else kind]
        colour_name = sorted(sp.colours)[draws[1]] if colour is None else colour
        lat = draws[2] * sp.lateral_range if lateral is None else float(lateral)
        psi = draws[3] * sp.yaw_range if yaw is None else float(yaw)
        along = sp.x_offset if x is None else float(x)
        c = self._world.client
        if k.shape == "box":
            half = [v / 2 for v in k.size]
            col = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
            vis = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=list(sp.colours[colour_name]))
        else:
            col = c.createCollisionShape(c.GEOM_CYLINDER, radius=k.size[0] / 2, height=k.size[2])
            vis = c.createVisualShape(c.GEOM_CYLINDER, radius=k.size[0] / 2, length=k.size[2],
                                      rgbaColor=list(sp.colours[colour_name]))
        position = [s.x_start + along, s.belt_y + lat, s.top_z + k.size[2] / 2 + 0.001]
        body = c.createMultiBody(baseMass=k.mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
                                 basePosition=position, baseOrientation=c.getQuaternionFromEuler([0, 0, psi]))
        c.changeDynamics(body, -1, lateralFriction=0.8, spinningFriction=0.001, linearDamping=0.0)
        self._counts["spawned"] += 1
        number = self._counts["spawned"]
        name = f"obj_{number}"
        self._world.add_body_name(body, name)
        self._objects[body] = _Object(number, name, body, k, colour_name)
        return name

    def _drive(self, speed: float, dt: float) -> None:
        # The hot path (every step): pybullet's functions directly, not through BulletClient,
        # whose attribute lookup costs more than the calls here; plain floats, not numpy.
        cid = self._world.client_id
        touching = {p[2] for p in pybullet.getContactPoints(bodyA=self._belt, physicsClientId=cid)}
        for body in touching:
            obj = self._objects.get(body)
            if obj is None:
                continue
            m = obj.kind.mass
            v = pybullet.getBaseVelocity(body, physicsClientId=cid)[0]
            fx, fy = -m * (v[0] - speed) / dt, -m * v[1] / dt
            norm = math.hypot(fx, fy)
            limit = self.settings.friction * m * GRAVITY
            if norm > limit:
                fx, fy = fx * limit / norm, fy * limit / norm
            pos = pybullet.getBasePositionAndOrientation(body, physicsClientId=cid)[0]
            pybullet.applyExternalForce(body, -1, [fx, fy, 0.0], pos, pybullet.WORLD_FRAME, physicsClientId=cid)

    def _held_bodies(self) -> set:
        c = self._world.client
        return {c.getConstraintInfo(c.getConstraintUniqueId(i))[2] for i in range(c.getNumConstraints())}

    def _where(self, pos, speed_now: float, held: bool, previous: str) -> str:
        s = self.settings
        if held:
            return "held"
        x, y, z = pos
        end = s.x_start + s.length
        if s.x_start <= x <= end and abs(y - s.belt_y) <= s.width / 2 + 0.02 and s.top_z - 0.01 < z < s.top_z + 0.2:
            return "on_belt"
        if x > end and z < s.top_z - 0.02:
            return "rejected"
        (bx, by), (sx, sy) = s.bin_centre, s.bin_size
        if abs(x - bx) <= sx / 2 and abs(y - by) <= sy / 2 and s.bin_floor_z - 0.01 < z < s.bin_rim_z:
            return "in_bin"      # inside, below the rim: down the chute, whether at rest or not
        if speed_now < REST_SPEED and z < s.top_z - 0.02:
            return "dropped"
        return "moving"

    def _classify(self, time: float, belt_speed: float) -> None:
        c = self._world.client
        held = self._held_bodies()
        truth: List[ObjectTruth] = []
        for body, obj in list(self._objects.items()):
            pos, orn = c.getBasePositionAndOrientation(body)
            lin, ang = c.getBaseVelocity(body)
            obj.where = self._where(pos, math.sqrt(sum(v * v for v in lin)), body in held, obj.where)
            if obj.where in ("rejected", "dropped"):
                self._counts[obj.where] += 1
                self._remove(body)
                continue
            T = np.eye(4)
            T[:3, :3] = np.reshape(c.getMatrixFromQuaternion(orn), (3, 3))
            T[:3, 3] = pos
            top = T.copy()
            top[:3, 3] += T[:3, 2] * (obj.kind.size[2] / 2)
            record = ObjectTruth(obj.id, obj.name, obj.kind.shape, obj.kind.size, obj.colour, T, top,
                                 tuple(lin), float(ang[2]), obj.where, time)
            if obj.where == "in_bin":
                self._counts["in_bin"] += 1
                self._in_bin = (self._in_bin + [record])[-IN_BIN_KEPT:]
                self._remove(body)
                continue
            truth.append(record)
        on_belt = sum(1 for o in self._objects.values() if o.where == "on_belt")
        state = ConveyorCounts(time, belt_speed, belt_speed > 0, self._counts["spawned"], on_belt,
                               self._counts["rejected"], self._counts["in_bin"], self._counts["dropped"])
        with self._lock:
            self._truth = truth + self._in_bin
            self._state = state

    def _remove(self, body: int) -> None:
        self._objects.pop(body, None)
        self._world.body_names.pop(body, None)
        self._world.client.removeBody(body)


def conveyor_plugin(cell: Optional[Any]) -> Conveyor:
    """The plug-in factory: settings from ``cell.extras['conveyor']`` (see pickplace.cell)."""
    if cell is None or "conveyor" not in (getattr(cell, "extras", None) or {}):
        raise ValueError("the conveyor plug-in needs a cell description with a 'conveyor' extra "
                         "(pickplace.cell:cell_description)")
    return Conveyor(ConveyorSettings.from_extras(cell.extras["conveyor"], cell.source))
