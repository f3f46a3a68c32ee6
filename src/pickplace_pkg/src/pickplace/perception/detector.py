"""Objects on the belt from one overhead image (OpenCV).

1. Segmentation against the belt: the pixels whose rays meet the belt's rectangle (cached per
   camera view) are the region of interest; the belt's colour is their median, and a pixel is an
   object's when its colour is farther than ``colour_threshold`` from it (then a 3x3 opening).
2. Blobs: external contours, their moments (pixel centroid) and convex hulls; blobs that touch
   the image border or the belt's edge are cut off and skipped (the tracker predicts them).
3. Geometry: an upright prism of height h seen from a camera shows its top face plus the sides
   facing the camera. Projected onto the top-face plane z_top, the silhouette is the hull of the
   top face F and of its copy shrunk towards the camera's nadir by s = (z_cam - z_top) /
   (z_cam - z_belt) (the bottom outline). Intersecting the projected hull with its copy grown
   about the nadir by 1/s leaves F itself (exact for convex F). `cv2.minAreaRect` of F gives
   centre, length, width and yaw (x along the long side, yaw in (-90, 90] deg); its fill tells a
   box (~1) from a cylinder (pi/4).
4. Classification: with object types configured, every type's height is tried and the footprint
   closest to a type's (shape, length, width) wins; that type's size is reported.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, List, Optional, Tuple

import cv2
import numpy as np

from pickplace.perception.config import DetectorConfig, ObjectType
from pickplace.perception.geometry import CameraView, clip_convex, polygon_area

__all__ = ["Detection", "Detector", "wrap_yaw", "vec3"]


def vec3(values: Any) -> Tuple[float, float, float]:
    """Three floats of a length-3 sequence or array."""
    x, y, z = (float(v) for v in values)
    return x, y, z


def wrap_yaw(yaw: float, period: float = math.pi) -> float:
    """yaw folded into (-period/2, period/2]."""
    y = math.fmod(yaw + period / 2.0, period)
    if y <= 0.0:
        y += period
    return y - period / 2.0


@dataclass(frozen=True)
class Detection:
    """One object seen in one image; position = its top face centre in the belt's frame."""

    position: Tuple[float, float, float]
    yaw: float                                  # rad; boxes mod pi (pi/2 if square), cylinders 0
    size: Tuple[float, float, float]            # the matched type's, else measured (l, w, h)
    shape: str                                  # box | cylinder
    colour: str
    confidence: float                           # 0..1: how well the footprint fits its type
    measured_size: Tuple[float, float] = (0.0, 0.0)
    pixel_centroid: Tuple[float, float] = (0.0, 0.0)
    pixels: int = 0
    footprint: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False, compare=False)

    @property
    def yaw_period(self) -> Optional[float]:
        """The yaw's symmetry period: pi for boxes, pi/2 for square ones, None for cylinders."""
        if self.shape == "cylinder":
            return None
        return math.pi / 2.0 if abs(self.size[0] - self.size[1]) < 1e-6 else math.pi


class Detector:
    """Detects the objects on the belt in RGB images (see the module docstring)."""

    def __init__(self, config: DetectorConfig) -> None:
        self.config = config
        self._roi_key: Optional[bytes] = None
        self._roi: Optional[np.ndarray] = None
        self._inner: Optional[np.ndarray] = None
        names = sorted(config.palette)
        self._palette_names = names
        self._palette = np.array([config.palette[n] for n in names], dtype=float).reshape(-1, 3)
        self._kernel = np.ones((3, 3), np.uint8)

    # ------------------------------------------------------------------ public
    def detect(self, rgb: np.ndarray, view: CameraView) -> List[Detection]:
        """The objects fully in view in `rgb` (H, W, 3 uint8) taken by `view`."""
        image = np.asarray(rgb)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"image: expected an (H, W, 3) uint8 array, got {image.dtype} {image.shape}")
        if image.shape[:2] != (view.height, view.width):
            raise ValueError(f"image of {image.shape[1]}x{image.shape[0]} does not match the camera's "
                             f"{view.width}x{view.height}")
        roi, inner = self._regions(view)
        if not roi.any():
            return []
        mask = self.segment(image, roi)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        out: List[Detection] = []
        for contour in contours:
            detection = self._measure(contour, image, mask, inner, view)
            if detection is not None:
                out.append(detection)
        return out

    def segment(self, image: np.ndarray, roi: np.ndarray) -> np.ndarray:
        """uint8 mask (255 = object) of the pixels in `roi` whose colour is not the belt's."""
        sample = image[::4, ::4][roi[::4, ::4]]
        if len(sample) == 0:
            sample = image[roi]
        belt_colour = np.median(sample, axis=0)
        scalar: Any = (*(float(c) for c in belt_colour), 0.0)   # a cv2 Scalar (typed stubs lack it)
        diff = cv2.absdiff(image, scalar)
        # L1 colour distance (saturating at 255, far above any threshold), in one OpenCV pass.
        distance: Any = cv2.transform(diff, np.ones((1, 3), np.float32))
        threshold: Any = float(self.config.colour_threshold)
        mask = cv2.compare(distance, threshold, cv2.CMP_GT)
        mask &= roi.view(np.uint8) * np.uint8(255)
        return cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._kernel)

    def in_view(self, view: CameraView, position: np.ndarray, radius: float) -> bool:
        """True when a disc of `radius` about `position` (x, y, z) on the belt is wholly where
        this detector measures objects (not cut off by the image or the belt's edge)."""
        _, inner = self._regions(view)
        c = np.asarray(position, dtype=float)
        angles = np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)
        ring = np.column_stack([c[0] + radius * np.cos(angles), c[1] + radius * np.sin(angles),
                                np.full(8, c[2])])
        uv, front = view.project(np.vstack([c, ring]))
        if not front.all():
            return False
        px = np.round(uv).astype(int)
        inside = (px[:, 0] >= 0) & (px[:, 0] < view.width) & (px[:, 1] >= 0) & (px[:, 1] < view.height)
        return bool(inside.all() and inner[px[:, 1], px[:, 0]].all())

    # ------------------------------------------------------------------ regions
    def _regions(self, view: CameraView) -> Tuple[np.ndarray, np.ndarray]:
        """(roi, inner): the pixels seeing the belt, and those at least border_margin_px inside
        both the image and the belt (cached while the view does not change)."""
        key = view.key()
        if key != self._roi_key or self._roi is None or self._inner is None:
            belt = self.config.belt
            xy, hit = view.pixel_grid_on_plane(belt.z)
            with np.errstate(invalid="ignore"):
                roi = hit & (xy[..., 0] >= belt.x_min) & (xy[..., 0] <= belt.x_max) & \
                    (xy[..., 1] >= belt.y_min) & (xy[..., 1] <= belt.y_max)
            m = self.config.border_margin_px + 1
            padded = np.zeros((roi.shape[0] + 2, roi.shape[1] + 2), np.uint8)
            padded[1:-1, 1:-1] = roi
            inner = cv2.erode(padded, np.ones((2 * m + 1, 2 * m + 1), np.uint8))[1:-1, 1:-1].astype(bool)
            self._roi_key, self._roi, self._inner = key, roi, inner
        return self._roi, self._inner

    # ------------------------------------------------------------------ one blob
    def _measure(self, contour: np.ndarray, image: np.ndarray, mask: np.ndarray, inner: np.ndarray,
                 view: CameraView) -> Optional[Detection]:
        cfg = self.config
        moments = cv2.moments(contour)
        if moments["m00"] <= 0 or len(contour) < 3:
            return None
        points = contour.reshape(-1, 2)
        if not inner[points[:, 1], points[:, 0]].all():
            return None                       # cut off by the image or belt edge: not measurable
        x, y, w, h = cv2.boundingRect(contour)
        blob = np.zeros((h, w), np.uint8)
        cv2.drawContours(blob, [contour - np.array([x, y])], -1, 255, thickness=cv2.FILLED)
        blob &= mask[y:y + h, x:x + w]
        pixels = int(np.count_nonzero(blob))
        if pixels < cfg.min_pixels:
            return None
        # The hull simplified within a quarter pixel: a few corners instead of every boundary pixel.
        hull = cv2.approxPolyDP(cv2.convexHull(contour), 0.25, True).reshape(-1, 2).astype(float)
        candidate = self._best_fit(hull, view)
        if candidate is None:
            return None
        footprint, rect, kind, error = candidate
        (cx, cy), (length, width), yaw = rect
        if length * width > cfg.max_footprint:
            return None
        mean_rgb = image[y:y + h, x:x + w][blob > 0].mean(axis=0)
        colour = self._palette_names[int(np.argmin(np.linalg.norm(self._palette - mean_rgb, axis=1)))] \
            if len(self._palette_names) else ""
        shape, size = kind
        confidence = max(0.0, 1.0 - error / cfg.max_size_error)
        if confidence == 0.0 and cfg.object_types and not cfg.report_unmatched:
            return None
        if size[0] - size[1] < 1e-6 and shape == "box":
            yaw = wrap_yaw(yaw, math.pi / 2.0)
        if shape == "cylinder":
            yaw = 0.0
        top = cfg.belt.z + size[2]
        return Detection((float(cx), float(cy), float(top)), float(yaw), vec3(size), shape,
                         colour, confidence, (float(length), float(width)),
                         (moments["m10"] / moments["m00"], moments["m01"] / moments["m00"]), pixels, footprint)

    def _best_fit(self, hull: np.ndarray, view: CameraView):
        """(footprint, rect, (shape, size), error) of the object type the hull fits best."""
        cfg = self.config
        types: List[Optional[ObjectType]] = list(cfg.object_types) or [None]
        best = None
        heights = {}
        for kind in types:
            height = kind.size[2] if kind is not None else cfg.default_height
            if height not in heights:
                heights[height] = self._footprint(hull, view, height)
            fit = heights[height]
            if fit is None:
                continue
            footprint, rect, fill = fit
            error, label = self._type_error(rect, fill, kind, height)
            if best is None or error < best[3]:
                best = (footprint, rect, label, error)
        return best

    def _type_error(self, rect, fill: float, kind: Optional[ObjectType], height: float):
        (_, _), (length, width), _ = rect
        shape = "box" if fill >= self.config.box_fill else "cylinder"
        if kind is None:
            return 0.0, (shape, (length, width, height))
        error = abs(length - kind.size[0]) + abs(width - kind.size[1])
        if kind.shape != shape:
            error += self.config.max_size_error   # the wrong shape costs as much as being unmatched
        if error > self.config.max_size_error:
            return error, (shape, (length, width, height))
        return error, (kind.shape, kind.size)

    def _footprint(self, hull: np.ndarray, view: CameraView, height: float):
        """(polygon, ((cx, cy), (length, width), yaw), fill) of the top face of an object of
        `height` whose silhouette hull is `hull` (pixels), or None when it does not fit."""
        belt = self.config.belt
        z_top = belt.z + height
        camera_height = view.origin[2] - belt.z
        if camera_height <= height + 1e-6:
            return None
        top, ok = view.on_plane(hull, z_top)
        if not ok.all():
            return None
        # Boundary pixel centres lie half a pixel inside the object's edge: grow the hull by that.
        centre = top.mean(axis=0)
        half_pixel = 0.5 * abs(view.origin[2] - z_top) / float(view.K[1, 1])
        radial = top - centre
        norms = np.linalg.norm(radial, axis=1, keepdims=True)
        top = top + half_pixel * radial / np.maximum(norms, 1e-12)
        nadir = view.origin[:2]
        s = (view.origin[2] - z_top) / camera_height
        grown = nadir + (top - nadir) / s
        polygon = clip_convex(top, grown)
        area = abs(polygon_area(polygon))
        if area <= 0:
            return None
        rect = cv2.minAreaRect(polygon.astype(np.float32))
        corners = cv2.boxPoints(rect).astype(float)
        edges = [corners[1] - corners[0], corners[2] - corners[1]]
        lengths = [float(np.linalg.norm(e)) for e in edges]
        long_edge = edges[int(np.argmax(lengths))]
        yaw = wrap_yaw(math.atan2(long_edge[1], long_edge[0]))
        length, width = max(lengths), min(lengths)
        fill = float(area) / max(length * width, 1e-12)
        return polygon, ((float(rect[0][0]), float(rect[0][1])), (length, width), yaw), fill
