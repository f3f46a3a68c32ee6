"""Simulator plug-ins: application-only effects the platform's simulator offers every application.

A plug-in is any object with (some of) the hooks of :class:`SimPlugin`; a missing hook does
nothing. Plug-ins are named by ``module:attr`` specs, from the cell description
(``sim_plugins``) and from the driver config (``sim_plugins`` parameter); ``attr`` is called
with the cell description (or None when there is no cell) and returns the plug-in.

Hooks, in the simulation thread:

* ``after_world_built(world, bodies)``: once, after the robot and the cell's bodies exist (e.g.
  recolour a body, hide one from the camera with ``world.hide_in_renders``);
* ``post_process_image(image) -> rgb``: every rendered camera frame, in registration order
  (e.g. an underwater tint from the depth buffer).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional, Protocol, Sequence, runtime_checkable

import numpy as np

from arm_commander.validation.imports import import_spec

__all__ = ["SimPlugin", "RenderedImage", "load_plugins", "PluginError"]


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
