"""The pick-and-place cell as a generic cell description (``arm_commander.cell``).

``config/pickplace_cell.yaml`` (format: :mod:`pickplace.cell_model`) becomes the description
the simulator, the commander's planning scene and the URDF writer read. Node parameters name
it as the factory ``pickplace.cell:cell_description`` with an argument choosing the config file
and the robot placement: ``""`` (the workspace's file, its default robot), ``"panda_suction"``
(a robot config name), ``"path/to/cell.yaml"`` or ``"path/to/cell.yaml#panda_suction"``.

=================  ========  ======  ===================================================
object             frame     flags   what
=================  ========  ======  ===================================================
floor              world     c + v   slab, top face at the placement's floor_z
pedestal           world     c + v   (Panda) column from the floor to the robot's base
belt               belt      c + v   the belt slab, top face at the belt frame's z = 0
belt_stand         belt      c + v   under the belt, down to the floor
reject_tray        belt      c + v   low tray past the belt's end
bin_floor          bin       c + v   the bin's floor (its top at the bin frame's z = 0)
bin_wall_*         bin       c + v   four walls up to the rim
bin_stand          bin       c + v   under the bin, down to the floor
=================  ========  ======  ===================================================

Frames: ``belt`` at the centre line of the belt's top surface at its upstream end (x along
the travel, z up), ``bin`` at the centre of the bin's inner floor. Extras: ``conveyor`` (read
by :mod:`pickplace.conveyor`, the sim plug-in the description names), ``suction`` (read by
``arm_commander.sim.suction``, also named) and ``cameras`` (the overhead camera, rendered by
the simulator's fixed cameras).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, Tuple

from arm_commander.cell import CellBuilder, CellDescription
from arm_commander.geometry.transforms import make_transform
from pickplace.cell_model import PickPlaceCell, RobotPlacement, load_pickplace_cell

__all__ = ["cell_description", "DEFAULT_CELL_CONFIG", "BELT_FRAME", "BIN_FRAME", "BELT_BODY",
           "CONVEYOR_PLUGIN", "SUCTION_PLUGIN", "parse_cell_arg"]

#: The cell config of the workspace.
DEFAULT_CELL_CONFIG = str(Path(__file__).resolve().parents[4] / "config" / "pickplace_cell.yaml")
# Not "belt": the belt body has that name, and the commander keeps frame and object names apart.
BELT_FRAME = "belt_frame"
BIN_FRAME = "bin"
BELT_BODY = "belt"
CONVEYOR_PLUGIN = "pickplace.conveyor:conveyor_plugin"
SUCTION_PLUGIN = "arm_commander.sim.suction:suction_plugin"


def parse_cell_arg(arg: str) -> Tuple[str, str]:
    """(config path, robot name) from the factory argument (see the module docstring)."""
    text = str(arg or "")
    path, _, robot = text.partition("#")
    if not path.endswith((".yaml", ".yml")):
        path, robot = "", robot or path
    return path or DEFAULT_CELL_CONFIG, robot


def _belt_objects(b: CellBuilder, cfg: PickPlaceCell, place: RobotPlacement) -> None:
    belt = cfg.belt
    b.frame(BELT_FRAME, make_transform((belt.x_start, place.belt_y, place.belt_top_z)))
    b.box(BELT_BODY, (belt.length, belt.width, belt.thickness), frame=BELT_FRAME,
          pose=make_transform((belt.length / 2, 0.0, -belt.thickness / 2)), rgba=belt.rgba)
    stand_h = place.belt_top_z - belt.thickness - place.floor_z
    if stand_h > 0.005:
        b.box("belt_stand", (belt.length - 0.1, belt.width - 0.06, stand_h), frame=BELT_FRAME,
              pose=make_transform((belt.length / 2, 0.0, -belt.thickness - stand_h / 2)), rgba=belt.stand_rgba)
    tray = cfg.reject_area
    tray_z = place.floor_z - place.belt_top_z + tray.height / 2    # on the floor, in the belt frame
    b.box("reject_tray", (tray.length, tray.width, tray.height), frame=BELT_FRAME,
          pose=make_transform((belt.length + tray.length / 2 + 0.05, 0.0, tray_z)), rgba=tray.rgba)


def _bin_objects(b: CellBuilder, cfg: PickPlaceCell, place: RobotPlacement) -> Tuple[float, float]:
    """The bin's parts; returns (floor top z, rim z) in the world."""
    bn = cfg.bin
    floor_top = place.bin_rim_z - bn.depth
    b.frame(BIN_FRAME, make_transform((place.bin_xy[0], place.bin_xy[1], floor_top)))
    (ix, iy), w, d = bn.size, bn.wall, bn.depth
    ox, oy = ix + 2 * w, iy + 2 * w
    b.box("bin_floor", (ox, oy, w), frame=BIN_FRAME, pose=make_transform((0.0, 0.0, -w / 2)), rgba=bn.rgba)
    for name, centre, size in (("bin_wall_x_pos", ((ix + w) / 2, 0.0), (w, oy)),
                               ("bin_wall_x_neg", (-(ix + w) / 2, 0.0), (w, oy)),
                               ("bin_wall_y_pos", (0.0, (iy + w) / 2), (ix, w)),
                               ("bin_wall_y_neg", (0.0, -(iy + w) / 2), (ix, w))):
        b.box(name, (size[0], size[1], d), frame=BIN_FRAME, pose=make_transform((centre[0], centre[1], d / 2)),
              rgba=bn.rgba)
    stand_h = floor_top - w - place.floor_z
    if stand_h > 0.005:
        b.box("bin_stand", (ox, oy, stand_h), frame=BIN_FRAME, pose=make_transform((0.0, 0.0, -w - stand_h / 2)),
              rgba=cfg.belt.stand_rgba)
    return floor_top, place.bin_rim_z


def _camera_extra(cfg: PickPlaceCell, place: RobotPlacement) -> Dict[str, Any]:
    cam = cfg.camera
    # Optical frame looking down: z = -world z, x = world x (along the belt), y = -world y.
    pose = [cam.x, place.belt_y, place.belt_top_z + cam.height, math.pi, 0.0, 0.0]
    return {cam.name: {"parent": cfg.frame, "pose": pose, "optical_frame": f"{cam.name}_optical_frame",
                       "width": cam.width, "height": cam.height_px, "vertical_fov_deg": cam.vertical_fov_deg,
                       "near": 0.05, "far": cam.height + 2.0, "rate": cam.rate}}


def _conveyor_extra(cfg: PickPlaceCell, place: RobotPlacement, bin_z: Tuple[float, float]) -> Dict[str, Any]:
    belt, sp = cfg.belt, cfg.spawn
    return {"belt_body": BELT_BODY, "x_start": belt.x_start, "length": belt.length, "width": belt.width,
            "belt_y": place.belt_y, "top_z": place.belt_top_z, "floor_z": place.floor_z,
            "bin_centre": list(place.bin_xy), "bin_size": list(cfg.bin.size), "bin_floor_z": bin_z[0],
            "bin_rim_z": bin_z[1], "speed": belt.speed, "max_speed": belt.max_speed, "friction": belt.friction,
            "spawn": {"interval": sp.interval, "seed": sp.seed, "x_offset": sp.x_offset,
                      "lateral_range": sp.lateral_range, "yaw_range": sp.yaw_range, "max_objects": sp.max_objects,
                      "kinds": [{"shape": k.shape, "size": list(k.size), "mass": k.mass} for k in sp.kinds],
                      "colours": {name: list(rgba) for name, rgba in sp.colours.items()}}}


def cell_description(arg: str = "") -> CellDescription:
    """The generic description of the pick-and-place cell (see the module docstring).

    ``arg``: ``""``, a robot config name, a cell config path, or ``path#robot``. Raises
    ConfigError naming the file and key for a bad config, KeyError for an unknown robot.
    """
    path, robot = parse_cell_arg(arg)
    cfg = load_pickplace_cell(path)
    place = cfg.placement(robot)
    b = CellBuilder(cfg.frame)
    fx, fy, fz = cfg.floor.size
    b.box("floor", (fx, fy, fz), pose=make_transform((0.0, 0.0, place.floor_z - fz / 2)), rgba=cfg.floor.rgba)
    if place.pedestal is not None:
        # 1 mm below the base: the robot's fixed base never counts as touching its column.
        h = -0.001 - place.floor_z
        b.box("pedestal", (place.pedestal[0], place.pedestal[1], h),
              pose=make_transform((0.0, 0.0, place.floor_z + h / 2)), rgba=cfg.belt.stand_rgba)
    _belt_objects(b, cfg, place)
    bin_z = _bin_objects(b, cfg, place)
    b.sim_plugin(CONVEYOR_PLUGIN).sim_plugin(SUCTION_PLUGIN)
    b.extra("conveyor", _conveyor_extra(cfg, place, bin_z))
    b.extra("suction", dict(cfg.suction))
    b.extra("cameras", _camera_extra(cfg, place))
    b.extra("robot_placement", robot or cfg.default_robot)
    return b.build(source=f"{path}#{robot or cfg.default_robot}")
