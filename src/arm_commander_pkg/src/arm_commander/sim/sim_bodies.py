"""Simulated-only bodies of `SimDriver`: boxes added to (and removed from) the PyBullet world
while the simulation runs, which the planner does not know (an unexpected obstacle for the
range finder, or something to collide with).

`SimOnlyBodies` is the part of `SimDriver` that owns them (a mixin: the driver's request queue,
world and listener are its collaborators). Names are checked when called, from any thread, under
a lock: a name is reserved by `add_box` before its body exists, so two threads adding the same
name get one body and one ValueError. The bodies themselves are made and removed on the
simulation thread, at the next step.
"""
from __future__ import annotations

import re
import threading
from concurrent.futures import Future
from typing import Any, Dict, Set, Tuple

import numpy as np

from arm_commander.geometry.poses import check_transform
from arm_commander.geometry.transforms import matrix_to_quaternion
from arm_commander.sim.listener import DriverListener
from arm_commander.sim.world import SimWorld
from arm_commander.validation.checks import finite_vector, short_repr

__all__ = ["SimOnlyBodies", "check_body_name", "check_box"]

_BODY_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-/]*$")


def check_body_name(name: Any) -> str:
    """`name` if it is a usable body name (letters, digits, '_', '-', '.', '/'), else ValueError."""
    if not isinstance(name, str) or not _BODY_NAME.match(name):
        raise ValueError(f"body name {name!r}: expected a non-empty string of letters, digits, '_', '-', '.', '/'")
    return name


def check_box(name: str, size: Any, pose: Any, rgba: Any) -> Tuple[Tuple[float, ...], Tuple[float, ...],
                                                                      Tuple[float, ...], Tuple[float, ...]]:
    """(size, rgba, position, quaternion xyzw) of a box, or ValueError naming the bad value.

    `size` is 3 positive numbers (m), `rgba` 4 numbers in [0, 1], `pose` a rigid 4x4 transform.
    """
    sizes = finite_vector(size, 3, f"add_box {name!r}: size")
    if not np.all(sizes > 0):
        raise ValueError(f"add_box {name!r}: size {short_repr(size)}: every value must be > 0")
    colour = finite_vector(rgba, 4, f"add_box {name!r}: rgba")
    if not np.all((colour >= 0.0) & (colour <= 1.0)):
        raise ValueError(f"add_box {name!r}: rgba {colour.tolist()} must be in [0, 1]")
    try:
        T = check_transform(pose, f"pose of {name!r}")
    except ValueError as exc:
        raise ValueError(f"add_box {name!r}: not a rigid transform: {exc}") from None
    return (tuple(float(v) for v in sizes), tuple(float(v) for v in colour),
            tuple(float(v) for v in T[:3, 3]), tuple(float(v) for v in matrix_to_quaternion(T[:3, :3])))


class SimOnlyBodies:
    """`add_box`, `remove_body` and `sim_body_names` of `SimDriver` (see the module docstring).

    The driver sets the attributes below in its constructor and implements `_cell_body_names`.
    """

    world: SimWorld
    listener: DriverListener
    _requests: Any  # queue.SimpleQueue of callables run by the simulation thread
    _sim_bodies: Dict[str, int]
    _body_names_lock: threading.Lock
    _reserved_body_names: Set[str]
    _removing: Set[str]

    def _cell_body_names(self) -> Set[str]:
        raise NotImplementedError

    def add_box(self, name: str, size, pose, rgba=(0.9, 0.3, 0.1, 1.0)) -> "Future[int]":
        """Add a static box of `size` (x, y, z; m) at `pose` (4x4 world transform of its centre)
        to the simulated world only, at the next step; the Future gives its PyBullet id.

        Raises ValueError naming the value for a bad or taken name, size, pose or colour. The
        arm touching the box causes a protective stop naming `name`."""
        name = check_body_name(name)
        sizes, colour, position, quaternion = check_box(name, size, pose, rgba)
        with self._body_names_lock:
            if name in self._reserved_body_names:
                raise ValueError(f"add_box: a body named {name!r} already exists")
            self._reserved_body_names.add(name)
        future: Future = Future()
        self._requests.put(lambda: self._make_box(future, name, sizes, colour, position, quaternion))
        return future

    def _make_box(self, future: Future, name: str, size: Tuple[float, ...], rgba: Tuple[float, ...],
                  position: Tuple[float, ...], quaternion: Tuple[float, ...]) -> None:
        if not future.set_running_or_notify_cancel():
            self._release_name(name)
            return
        try:
            c = self.world.client
            half = [s / 2.0 for s in size]
            shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
            visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba))
            body = c.createMultiBody(0.0, shape, visual, list(position), list(quaternion))
            self.world.add_body_name(body, name)
            self._sim_bodies[name] = body
        except Exception as exc:
            self._release_name(name)
            future.set_exception(exc)
            return
        self.listener.on_log("info", f"simulated-only box {name!r} added (size {list(size)} m)")
        future.set_result(body)

    def remove_body(self, name: str) -> "Future[None]":
        """Remove a body added by `add_box`, at the next step. Raises ValueError naming `name`
        if no such simulated-only body exists (or it is already being removed); the cell's
        bodies cannot be removed."""
        name = check_body_name(name)
        with self._body_names_lock:
            if name not in self._reserved_body_names or name in self._removing:
                raise ValueError(f"remove_body: no simulated-only body named {name!r} "
                                 f"(added: {sorted(self._reserved_body_names - self._cell_body_names())})")
            if name in self._cell_body_names():
                raise ValueError(f"remove_body: {name!r} is a body of the cell, not a simulated-only body")
            self._removing.add(name)
        future: Future = Future()
        self._requests.put(lambda: self._remove(future, name))
        return future

    def _remove(self, future: Future, name: str) -> None:
        try:
            body = self._sim_bodies.pop(name, None)
            if body is None:  # still being added: queued before us, so this cannot happen
                raise ValueError(f"remove_body: no simulated-only body named {name!r}")
            self.world.client.removeBody(body)
            self.world.body_names.pop(body, None)
        except Exception as exc:
            with self._body_names_lock:
                self._removing.discard(name)
            if future.set_running_or_notify_cancel():
                future.set_exception(exc)
            return
        with self._body_names_lock:
            self._removing.discard(name)
            self._reserved_body_names.discard(name)
        self.listener.on_log("info", f"simulated-only body {name!r} removed")
        if future.set_running_or_notify_cancel():
            future.set_result(None)

    def move_cell_frame(self, name: str, pose) -> "Future[Tuple[str, ...]]":
        """Move the cell frame `name` to `pose` (4x4 world transform) in the simulated world at
        the next step, with every frame and object below it (someone moved the fixture); the
        Future gives the names of the moved objects. Raises ValueError naming a bad pose or an
        unknown frame before anything moves."""
        T = check_transform(pose, f"pose of cell frame {name!r}")
        bodies = getattr(self, "cell_bodies", None)
        if bodies is None:
            raise ValueError(f"move_cell_frame: the simulation has no cell (frame {name!r})")
        if name == bodies.description.root or name not in bodies.frame_poses:
            raise ValueError(f"move_cell_frame: unknown cell frame {name!r} "
                             f"(known: {sorted(f for f in bodies.frame_poses if f != bodies.description.root)})")
        future: Future = Future()

        def run() -> None:
            from arm_commander.sim.cell_bodies import move_frame

            if not future.set_running_or_notify_cancel():
                return
            try:
                future.set_result(move_frame(bodies, name, T))
            except Exception as exc:  # reported to the caller through the Future
                future.set_exception(exc)

        self._requests.put(run)
        return future

    def sim_body_names(self) -> Tuple[str, ...]:
        """Names of the simulated-only bodies added (or being added) and not removed."""
        with self._body_names_lock:
            return tuple(sorted(self._reserved_body_names - self._cell_body_names()))

    def _release_name(self, name: str) -> None:
        with self._body_names_lock:
            self._reserved_body_names.discard(name)
