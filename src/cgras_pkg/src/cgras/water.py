"""The water of the CGRAS tank in the simulator: a sim plug-in (``cgras.water:water_plugin``).

PyBullet's TinyRenderer (the only renderer of a DIRECT client) draws every colour with alpha > 0
opaque, so the translucent water surface would hide the tiles from a camera above the water.
After the world is built the plug-in therefore makes the water body fully transparent (alpha 0,
which TinyRenderer skips) unless the client has an OpenGL GUI, where it blends properly, and
hides it from camera renders. It then applies the water to each camera image instead: every
pixel fades towards the water colour by 1 - exp(-k * L), L being the length of its line of
sight that runs under water inside the tank.

The parameters come from the cell description's extras (``cgras.cell.WATER_EXTRA``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Sequence, Tuple

import numpy as np
import pybullet

from arm_commander.sim.plugins import RenderedImage

__all__ = ["WaterVolume", "WaterPlugin", "water_plugin", "tint", "set_water_visible"]

# Connection methods whose renderer blends alpha (OpenGL).
_OPENGL_METHODS = {pybullet.GUI, pybullet.GUI_SERVER, pybullet.SHARED_MEMORY_GUI}


@dataclass(frozen=True)
class WaterVolume:
    """Water in the tank: a box of inner_size x depth on the tank floor (tank frame z = 0)."""

    world_from_tank: np.ndarray     # 4x4
    inner_size: Tuple[float, float]
    depth: float
    rgb: Tuple[float, float, float]  # 0..1
    attenuation_per_m: float

    def surface_z(self) -> float:
        """World height of the water surface at the tank's centre."""
        return float((self.world_from_tank @ np.array([0.0, 0.0, self.depth, 1.0]))[2])


def tint(image: RenderedImage, water: WaterVolume) -> np.ndarray:
    """The image with the water's colour over every under-water part of a line of sight."""
    if water.attenuation_per_m <= 0:
        return image.rgb
    points_optical = image.rays * image.depth[..., None]
    tank_from_world = np.linalg.inv(water.world_from_tank)
    rot = tank_from_world[:3, :3] @ image.rotation
    cam = tank_from_world[:3, :3] @ image.origin + tank_from_world[:3, 3]
    points = points_optical @ rot.T + cam                      # in the tank frame
    length = np.linalg.norm(points - cam, axis=-1)
    half_x, half_y = water.inner_size[0] / 2, water.inner_size[1] / 2
    inside = (np.abs(points[..., 0]) <= half_x) & (np.abs(points[..., 1]) <= half_y)
    below = points[..., 2] < water.depth
    rise = points[..., 2] - cam[2]
    safe_rise = np.where(np.abs(rise) > 1e-12, rise, 1e-12)
    cam_in_water = abs(cam[0]) <= half_x and abs(cam[1]) <= half_y and 0.0 <= cam[2] < water.depth
    if cam_in_water:
        # From the lens to the point, or to where the sight line leaves through the surface.
        fraction = np.where(below, 1.0, np.clip((water.depth - cam[2]) / safe_rise, 0.0, 1.0))
    else:
        # Only the part below the surface of a sight line ending in the water counts.
        fraction = np.where(inside & below & (rise < 0),
                            np.clip((points[..., 2] - water.depth) / safe_rise, 0.0, 1.0), 0.0)
    alpha = (1.0 - np.exp(-water.attenuation_per_m * length * fraction))[..., None]
    colour = np.asarray(water.rgb, dtype=np.float64) * 255.0
    tinted = image.rgb.astype(np.float64) * (1.0 - alpha) + colour * alpha
    return np.clip(np.rint(tinted), 0, 255).astype(np.uint8)


def set_water_visible(bodies: Any, visible: bool, rgba: Sequence[float], body: str = "water") -> None:
    """Shows the water surface body of ``bodies`` (CellBodies) with ``rgba`` or hides it (alpha 0)."""
    colour = list(rgba)
    if len(colour) != 4:
        raise ValueError(f"water rgba: expected 4 numbers, got {rgba!r}")
    if not visible:
        colour[3] = 0.0
    pybullet.changeVisualShape(bodies.body_id(body), -1, rgbaColor=colour, physicsClientId=bodies.client_id)


def _has_opengl(client: int) -> bool:
    return pybullet.getConnectionInfo(physicsClientId=client).get("connectionMethod") in _OPENGL_METHODS


class WaterPlugin:
    """The sim plug-in: water surface visibility after the build, tint on every image."""

    def __init__(self, params: dict):
        self.params = params
        self.volume: Optional[WaterVolume] = None

    def prepare(self, bodies: Any, show_water: Optional[bool] = None) -> WaterVolume:
        """Sets the water body's visibility (None: visible only with an OpenGL GUI) and returns the
        volume at the tank's pose as built."""
        p = self.params
        visible = _has_opengl(bodies.client_id) if show_water is None else bool(show_water)
        set_water_visible(bodies, visible, p["rgba"], p["body"])
        self.volume = WaterVolume(bodies.frame_pose(p["frame"]), tuple(p["inner_size"]), float(p["depth"]),
                                  tuple(p["rgba"][:3]), float(p["attenuation_per_m"]))
        return self.volume

    def after_world_built(self, world: Any, bodies: Any) -> None:
        """Hook: visibility, and the water body hidden from camera renders (the tint replaces it)."""
        if bodies is None:
            return
        self.prepare(bodies)
        world.hide_in_renders(bodies.body_id(self.params["body"]))

    def post_process_image(self, image: RenderedImage) -> np.ndarray:
        """Hook: the tinted image."""
        return image.rgb if self.volume is None else tint(image, self.volume)


def water_plugin(cell: Any) -> WaterPlugin:
    """Factory named by the CGRAS description: the plug-in with the description's water parameters."""
    from cgras.cell import WATER_EXTRA

    if cell is None or WATER_EXTRA not in cell.extras:
        raise ValueError(f"the cell description has no {WATER_EXTRA!r} extras (use cgras.cell:cell_description)")
    return WaterPlugin(dict(cell.extras[WATER_EXTRA]))
