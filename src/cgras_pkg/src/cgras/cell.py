"""The CGRAS cell as a generic cell description (``arm_commander.cell``).

``config/cgras_cell.yaml`` keeps its own format and validation (:mod:`cgras.cell_model`);
:func:`cell_description` turns it into the platform's description that the simulator, the
commander's planning scene and the URDF writer read:

==========================  =========  ======  ============================================
object                      frame      flags   what
==========================  =========  ======  ============================================
floor                       world      c + v   room floor slab, top face at z = 0
tank_stand                  tank       c + v   table under the tank, floor to tank underside
tank_floor, tank_wall_*     tank       c + v   inner floor slab and four walls (x walls span
                                               the full outer width, closing the corners)
apriltag_<id>               tank       c       the tag plate resting on the rim
apriltag_<id>_print         tank       v       the plate's textured mesh (tag on its top face)
tile_<x>_<y>                tank       v       textured quad 1 mm above the inner floor
water                       tank       v       thin translucent box at the water surface
==========================  =========  ======  ============================================

The ``tank`` frame is the tank frame of the cell config at its nominal pose, with the config's
``true_offset`` as the frame's true offset (only the simulator applies it). The water look in
camera images is the :mod:`cgras.water` sim plug-in, which the description names.

Node parameters name it as the factory ``cgras.cell:cell_description`` with the cell config's
path as its argument.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Optional, Union

from arm_commander.cell import CellBuilder, CellDescription, TexturedMesh, TexturedQuad
from arm_commander.geometry.transforms import make_transform
from cgras.cell_model import (  # noqa: F401  (re-exported: the CGRAS cell model's home)
    APRILTAG_FAMILIES,
    AprilTagMarker,
    AprilTags,
    Cell,
    CellConfigError,
    Floor,
    Pedestal,
    Stand,
    Tank,
    TileGrid,
    cell_from_dict,
    load_cell,
)
from cgras.textures import generate_cell_textures

__all__ = ["cell_description", "TANK_FRAME", "WATER_BODY", "TILE_LIFT", "WATER_SURFACE_THICKNESS",
           "DEFAULT_CELL_CONFIG", "WATER_EXTRA", "Cell", "CellConfigError", "load_cell", "cell_from_dict"]

#: The cell config of the workspace.
DEFAULT_CELL_CONFIG = str(Path(__file__).resolve().parents[4] / "config" / "cgras_cell.yaml")
#: Name of the tank frame (the commander's cell frame that calibration moves).
TANK_FRAME = "tank"
#: Name of the water surface object.
WATER_BODY = "water"
#: Key of the water parameters in the description's extras (read by cgras.water).
WATER_EXTRA = "cgras_water"
# Tiles float this far above the inner floor so the renderer never z-fights the two surfaces.
TILE_LIFT = 0.001
# The water is drawn as a very thin box: a zero-thickness quad would be invisible edge-on and
# some renderers cull its underside, while the camera may look at it from below.
WATER_SURFACE_THICKNESS = 0.0005
#: Image attenuation under water: pixels fade to the water colour by 1 - exp(-k * path in water).
WATER_ATTENUATION_PER_M = 1.5


def _tank_objects(b: CellBuilder, cell: Cell) -> None:
    tank = cell.tank
    ox, oy = tank.outer_size
    ix, iy = tank.inner_size
    wt, wh, ft = tank.wall_thickness, tank.wall_height, tank.floor_thickness
    b.box("tank_stand", (ox, oy, tank.stand.height), frame=TANK_FRAME,
          pose=make_transform((0.0, 0.0, -ft - tank.stand.height / 2)), rgba=tank.stand.rgba)
    parts = [
        ("tank_floor", (0.0, 0.0, -ft / 2), (ox, oy, ft)),
        ("tank_wall_x_pos", (+(ix + wt) / 2, 0.0, wh / 2), (wt, oy, wh)),
        ("tank_wall_x_neg", (-(ix + wt) / 2, 0.0, wh / 2), (wt, oy, wh)),
        ("tank_wall_y_pos", (0.0, +(iy + wt) / 2, wh / 2), (ix, wt, wh)),
        ("tank_wall_y_neg", (0.0, -(iy + wt) / 2, wh / 2), (ix, wt, wh)),
    ]
    for name, centre, size in parts:
        b.box(name, size, frame=TANK_FRAME, pose=make_transform(centre), rgba=tank.rgba)


def _textured_objects(b: CellBuilder, cell: Cell, texture_dir: Union[str, Path]) -> None:
    tank = cell.tank
    textures = generate_cell_textures(cell, texture_dir)
    tags = tank.apriltags
    plate = (tags.plate_size, tags.plate_size, tags.plate_thickness)
    for marker in tags.markers:
        T = tank.marker_pose(marker.id)
        b.box(f"apriltag_{marker.id}", plate, frame=TANK_FRAME,
              pose=T @ make_transform((0.0, 0.0, -tags.plate_thickness / 2)), visual=False, rgba=(1, 1, 1, 1))
        b.add(f"apriltag_{marker.id}_print",
              TexturedMesh(str(textures.apriltag_obj[marker.id]), str(textures.apriltag_png[marker.id])),
              frame=TANK_FRAME, pose=T, collision=False)
    grid = tank.tiles
    for tx, ty in grid.indices():
        b.add(f"tile_{tx}_{ty}", TexturedQuad((grid.size, grid.size), str(textures.tile_png[(tx, ty)])),
              frame=TANK_FRAME, pose=tank.tile_centre(tx, ty) @ make_transform((0.0, 0.0, TILE_LIFT)))


def cell_description(config: Union[str, Path, Cell] = "", texture_dir: Optional[Union[str, Path]] = None
                     ) -> CellDescription:
    """The generic description of the CGRAS cell (see the module docstring).

    Args:
        config: the cell config (a path, default the workspace's config/cgras_cell.yaml, or a
            loaded :class:`Cell`).
        texture_dir: where the tile and tag images and meshes are written (default
            <tmp>/cgras_cell_textures; files are reused).
    """
    cell = config if isinstance(config, Cell) else load_cell(str(config) or DEFAULT_CELL_CONFIG)
    texture_dir = texture_dir or os.path.join(tempfile.gettempdir(), "cgras_cell_textures")
    tank = cell.tank
    b = CellBuilder(root=cell.frame)
    b.box("floor", cell.floor.size, pose=make_transform((0.0, 0.0, -cell.floor.size[2] / 2)), rgba=cell.floor.rgba)
    b.frame(TANK_FRAME, pose=tank.nominal_matrix(), true_offset=tank.offset_matrix())
    _tank_objects(b, cell)
    _textured_objects(b, cell, texture_dir)
    ix, iy = tank.inner_size
    b.box(WATER_BODY, (ix, iy, WATER_SURFACE_THICKNESS), frame=TANK_FRAME,
          pose=make_transform((0.0, 0.0, tank.water_depth)), collision=False, rgba=tank.water_rgba)
    b.sim_plugin("cgras.water:water_plugin")
    b.extra(WATER_EXTRA, {"frame": TANK_FRAME, "body": WATER_BODY, "inner_size": list(tank.inner_size),
                          "depth": tank.water_depth, "rgba": list(tank.water_rgba),
                          "attenuation_per_m": WATER_ATTENUATION_PER_M})
    return b.build(source=cell.source)
