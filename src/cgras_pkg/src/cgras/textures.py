"""Deterministic textures and textured meshes of the CGRAS cell: AprilTag plates and tiles.

Images are drawn here; the generic mesh writers (OBJ with UVs, PNG, atomic replacement) are
``arm_commander.cell.textures``. Files go into a caller-chosen directory under names that encode
a hash of their parameters, so a second call reuses them and a changed parameter makes new ones.

Image orientation on the meshes: image right = mesh +x, image top = mesh +y, face normal +z.
Seen from above (looking down -z, with +x to the right and +y up) an image reads as drawn.
"""
from __future__ import annotations

import colorsys
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from arm_commander.cell.textures import write_png, write_textured_plate_obj, write_textured_quad_obj
from cgras.cell_model import APRILTAG_FAMILIES, AprilTags, Cell, TileGrid

__all__ = [
    "CellTextures", "apriltag_image", "tile_image", "tile_colour",
    "generate_cell_textures",
]

# Bump when the drawing code changes so that cached files are regenerated.
_TEXTURE_VERSION = 1
_ARUCO_DICTS = {"tag36h11": cv2.aruco.DICT_APRILTAG_36h11}
# tag36h11: 6 x 6 data bits inside a 1-bit black border -> 8 bits across the black square.
_TAG_BITS_ACROSS = {"tag36h11": 8}


@dataclass(frozen=True)
class CellTextures:
    """Paths of the generated files: PNG textures and OBJ meshes (each OBJ has its .mtl beside it)."""

    directory: Path
    apriltag_png: dict[int, Path] = field(default_factory=dict)
    apriltag_obj: dict[int, Path] = field(default_factory=dict)
    tile_png: dict[tuple[int, int], Path] = field(default_factory=dict)
    tile_obj: dict[tuple[int, int], Path] = field(default_factory=dict)


def apriltag_image(tag_id: int, family: str, size: float, plate_size: float,
                   pixels_per_bit: int = 16) -> np.ndarray:
    """Greyscale image (uint8, square) of a tag on its white plate.

    The black square spans ``size / plate_size`` of the image, centred; the rest is the white
    quiet zone. ``pixels_per_bit`` sets the resolution (8 bits across the black square).
    """
    if family not in _ARUCO_DICTS:
        raise ValueError(f"AprilTag family {family!r} not supported (supported: {sorted(_ARUCO_DICTS)})")
    count = APRILTAG_FAMILIES[family]
    if isinstance(tag_id, bool) or not isinstance(tag_id, (int, np.integer)) or not 0 <= tag_id < count:
        raise ValueError(f"AprilTag id {tag_id!r} outside {family} (0..{APRILTAG_FAMILIES[family] - 1})")
    if not 0 < size < plate_size:
        raise ValueError(f"AprilTag size {size!r} must be positive and smaller than plate_size {plate_size!r}")
    if pixels_per_bit < 1:
        raise ValueError(f"pixels_per_bit must be >= 1, got {pixels_per_bit!r}")
    dictionary = cv2.aruco.getPredefinedDictionary(_ARUCO_DICTS[family])
    tag_px = _TAG_BITS_ACROSS[family] * pixels_per_bit
    tag = cv2.aruco.generateImageMarker(dictionary, int(tag_id), tag_px, borderBits=1)
    # Whole-pixel margins: the black square's share of the plate is off by less than a pixel.
    margin = int(round(tag_px * (plate_size / size - 1.0) / 2.0))
    return cv2.copyMakeBorder(tag, margin, margin, margin, margin, cv2.BORDER_CONSTANT, value=255)


def tile_colour(index: int, count: int) -> tuple[float, float, float]:
    """Distinct RGB colour (0..1) for tile `index` of `count`: hues spread evenly, saturated."""
    if count < 1 or not 0 <= index < count:
        raise ValueError(f"tile colour index {index!r} outside 0..{count - 1}")
    # Alternate the value so neighbours in index also differ in brightness, not only hue.
    value = 0.95 if index % 2 == 0 else 0.75
    return colorsys.hsv_to_rgb(index / count, 0.75, value)


def tile_image(tile_x: int, tile_y: int, grid: TileGrid, pixels: int = 256) -> np.ndarray:
    """RGB image (uint8, pixels x pixels) of tile (tile_x, tile_y).

    Each tile differs in colour and in pattern (one of four stripe/check styles), carries its
    number "x,y" in a white disc, and a black triangle at the image top (tank +y) that shows
    its orientation in camera images.
    """
    grid.check_index(tile_x, tile_y)
    if pixels < 64:
        raise ValueError(f"tile texture needs at least 64 pixels, got {pixels!r}")
    count = grid.rows * grid.cols
    index = tile_x * grid.cols + tile_y
    base = np.array(tile_colour(index, count)) * 255.0
    dark = base * 0.55
    img = np.empty((pixels, pixels, 3), np.uint8)
    img[:] = base.astype(np.uint8)
    yy, xx = np.mgrid[0:pixels, 0:pixels]
    period = pixels // 8
    style = index % 4
    if style == 0:
        mask = (yy // period) % 2 == 0                              # horizontal stripes
    elif style == 1:
        mask = (xx // period) % 2 == 0                              # vertical stripes
    elif style == 2:
        mask = ((xx // period) + (yy // period)) % 2 == 0           # checkerboard
    else:
        mask = ((xx + yy) // period) % 2 == 0                       # diagonal stripes
    img[mask] = dark.astype(np.uint8)
    border = max(2, pixels // 40)
    cv2.rectangle(img, (0, 0), (pixels - 1, pixels - 1), (20, 20, 20), border)
    centre = (pixels // 2, pixels // 2)
    cv2.circle(img, centre, int(pixels * 0.30), (255, 255, 255), -1)
    text = f"{tile_x},{tile_y}"
    font = cv2.FONT_HERSHEY_SIMPLEX
    scale = pixels / 140.0
    thickness = max(2, pixels // 50)
    (tw, th), _ = cv2.getTextSize(text, font, scale, thickness)
    cv2.putText(img, text, (centre[0] - tw // 2, centre[1] + th // 2), font, scale, (0, 0, 0), thickness,
                cv2.LINE_AA)
    tri = np.array([[pixels // 2, border * 2], [pixels // 2 - pixels // 12, border * 2 + pixels // 8],
                    [pixels // 2 + pixels // 12, border * 2 + pixels // 8]], np.int32)
    cv2.fillPoly(img, [tri], (0, 0, 0))
    return img


def _digest(*parts) -> str:
    return hashlib.sha1(repr((_TEXTURE_VERSION,) + parts).encode()).hexdigest()[:10]


def _apriltag_files(directory: Path, tags: AprilTags, tag_id: int, pixels_per_bit: int) -> tuple[Path, Path]:
    key = _digest("apriltag", tags.family, tag_id, tags.size, tags.plate_size, tags.plate_thickness, pixels_per_bit)
    stem = f"{tags.family}_{tag_id:03d}_{key}"
    png, obj = directory / f"{stem}.png", directory / f"{stem}.obj"
    if not (png.exists() and obj.exists() and obj.with_suffix(".mtl").exists()):
        write_png(png, apriltag_image(tag_id, tags.family, tags.size, tags.plate_size, pixels_per_bit))
        write_textured_plate_obj(obj, tags.plate_size, tags.plate_size, tags.plate_thickness, png)
    return png, obj


def _tile_files(directory: Path, grid: TileGrid, tile_x: int, tile_y: int, pixels: int) -> tuple[Path, Path]:
    key = _digest("tile", grid.rows, grid.cols, grid.size, tile_x, tile_y, pixels)
    stem = f"tile_{tile_x}_{tile_y}_{key}"
    png, obj = directory / f"{stem}.png", directory / f"{stem}.obj"
    if not (png.exists() and obj.exists() and obj.with_suffix(".mtl").exists()):
        write_png(png, tile_image(tile_x, tile_y, grid, pixels))
        write_textured_quad_obj(obj, grid.size, grid.size, png)
    return png, obj


def generate_cell_textures(cell: Cell, texture_dir: str | Path, tag_pixels_per_bit: int = 16,
                           tile_pixels: int = 256) -> CellTextures:
    """Creates (or reuses) the PNG textures and OBJ meshes of every AprilTag plate and tile.

    AprilTag plate meshes have their origin at the centre of the printed top face; tile quads
    at their centre. Returns the paths, keyed by tag id and by (tile_x, tile_y).
    """
    directory = Path(texture_dir)
    directory.mkdir(parents=True, exist_ok=True)
    tags = cell.tank.apriltags
    out = CellTextures(directory=directory)
    for marker in tags.markers:
        png, obj = _apriltag_files(directory, tags, marker.id, tag_pixels_per_bit)
        out.apriltag_png[marker.id] = png
        out.apriltag_obj[marker.id] = obj
    grid = cell.tank.tiles
    for tx, ty in grid.indices():
        png, obj = _tile_files(directory, grid, tx, ty, tile_pixels)
        out.tile_png[(tx, ty)] = png
        out.tile_obj[(tx, ty)] = obj
    return out
