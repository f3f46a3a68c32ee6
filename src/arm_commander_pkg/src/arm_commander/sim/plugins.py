"""Simulator plug-ins: application-only effects the platform's simulator offers every application.

A plug-in is any object with (some of) the hooks of :class:`SimPlugin`; a missing hook does
nothing. Plug-ins are named by ``module:attr`` specs, from the cell description
(``sim_plugins``) and from the driver config (``sim_plugins`` parameter); ``attr`` is called
with the cell description (or None when there is no cell) and returns the plug-in.

Hooks, in the simulation thread:

* ``after_world_built(world, bodies)``: once, after the robot and the cell's bodies exist (e.g.
  recolour a body, hide one from the camera with ``world.hide_in_renders``);
* ``post_process_image(image) -> rgb``: every rendered camera frame, in registration order
  (e.g. an underwater tint from the depth buffer);
* ``before_step(world, time, dt, io)``: every physics step, before PyBullet steps, with the
  driver's :class:`~arm_commander.sim.io.IOState` (held under the driver's state lock, so the
  hook must not call the driver's own thread-safe methods): drive bodies (a moving belt), read
  digital outputs and set digital inputs (a suction cup and its vacuum sensor);
* ``contact_allowed(robot_link, body_id) -> bool``: asked for every contact of a robot link with
  another body that would otherwise be a protective stop; True exempts it (a suction cup
  touching or holding an object).

A cell plug-in with ``per_robot = True`` is a robot plug-in: in a world of several robots each
robot runs its own instance (with its I/O) if its optional ``applies_to(world) -> bool`` says
so; `robot_link` finds a link by its unprefixed name (see ``arm_commander.sim.driver_build``).

A plug-in's ROS side (topics, services in the driver process) is offered through the driver
node's ``ros_plugins`` parameter, see ``arm_commander.sim.ros.driver_node``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional, Protocol, Sequence, runtime_checkable

import numpy as np

from arm_commander.validation.imports import import_spec

__all__ = ["SimPlugin", "RenderedImage", "load_plugins", "PluginError", "step_hooks", "contact_hooks", "robot_link"]


class PluginError(ValueError):
    """A plug-in spec that cannot be imported or whose factory fails."""


@dataclass(frozen=True, eq=False)
class RenderedImage:
    """One camera frame before post-processing.

    Attributes:
        rgb: (height, width, 3) uint8.
        depth: (height, width) distance along the optical axis [m] of each pixel's surface.
        origin: camera position in the world (3,).
        rotation: world-from-optical rotation (3, 3): columns are the optical x, y, z axes.
        rays: (height, width, 3) direction of each pixel's ray in the optical frame, z = 1.
    """

    rgb: np.ndarray
    depth: np.ndarray
    origin: np.ndarray
    rotation: np.ndarray
    rays: np.ndarray

    def points_in_world(self) -> np.ndarray:
        """(height, width, 3) world position of each pixel's surface point."""
        return (self.rays * self.depth[..., None]) @ self.rotation.T + self.origin


@runtime_checkable
class SimPlugin(Protocol):
    """The hooks a plug-in may implement (see the module docstring)."""

    def after_world_built(self, world: Any, bodies: Any) -> None:
        """Called once the robot and the cell bodies (CellBodies or None) are in ``world``."""

    def post_process_image(self, image: RenderedImage) -> np.ndarray:
        """The camera frame after this plug-in's effect (uint8, same shape as ``image.rgb``)."""

    def before_step(self, world: Any, time: float, dt: float, io: Any) -> None:
        """Called every physics step before the world steps (sim time ``time`` of the step's start)."""

    def contact_allowed(self, robot_link: str, body_id: int) -> bool:
        """Whether a contact of ``robot_link`` with body ``body_id`` is no protective stop."""


def load_plugins(specs: Sequence[str], cell: Optional[Any]) -> List[Any]:
    """The plug-ins of ``specs`` (each factory called with ``cell``), in order, duplicates once."""
    plugins = []
    seen = set()
    for spec in specs:
        if spec in seen:
            continue
        seen.add(spec)
        factory = import_spec(spec, "sim plug-in", error=PluginError)
        try:
            plugins.append(factory(cell))
        except (ValueError, KeyError, TypeError) as exc:
            raise PluginError(f"sim plug-in {spec!r}: {exc}") from None
    return plugins


def after_world_built(plugins: Sequence[Any], world: Any, bodies: Any) -> None:
    """Runs every plug-in's ``after_world_built`` hook."""
    for plugin in plugins:
        hook = getattr(plugin, "after_world_built", None)
        if hook is not None:
            hook(world, bodies)


def image_hooks(plugins: Sequence[Any]) -> List[Any]:
    """The ``post_process_image`` hooks of ``plugins``, in order."""
    return [p.post_process_image for p in plugins if getattr(p, "post_process_image", None) is not None]


def step_hooks(plugins: Sequence[Any]) -> List[Any]:
    """The ``before_step`` hooks of ``plugins``, in order."""
    return [p.before_step for p in plugins if getattr(p, "before_step", None) is not None]


def contact_hooks(plugins: Sequence[Any]) -> List[Any]:
    """The ``contact_allowed`` hooks of ``plugins``, in order."""
    return [p.contact_allowed for p in plugins if getattr(p, "contact_allowed", None) is not None]


def robot_link(world: Any, name: str) -> Optional[str]:
    """The robot's link `name`, or its prefixed name in a shared world (``arm2_`` + `name`); None
    if the robot has neither."""
    if name in world.link_index:
        return name
    prefixed = getattr(world, "prefix", "") + name
    return prefixed if prefixed in world.link_index else None
