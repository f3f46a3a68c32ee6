"""Pinhole geometry of a camera over a horizontal plane: pixel rays, their intersection with a
plane z = const, and the projection of points back into the image.

K is the 3x3 intrinsic matrix of an undistorted image (sensor_msgs/CameraInfo.K);
T_world_camera the 4x4 pose of the REP-103 optical frame (z forward, x right, y down) in the
reference frame. Pixel coordinates put pixel centres on integers (OpenCV's convention).
"""
from __future__ import annotations

from typing import Tuple

import numpy as np

from arm_commander.validation.checks import finite_matrix

__all__ = ["CameraView"]


class CameraView:
    """One camera's intrinsics and pose, with plane intersections for its pixels."""

    def __init__(self, K: np.ndarray, T_world_camera: np.ndarray, width: int, height: int) -> None:
        self.K = finite_matrix(K, (3, 3), "K")
        if self.K[0, 0] <= 0 or self.K[1, 1] <= 0 or self.K[2, 2] == 0:
            raise ValueError(f"K {self.K.tolist()} is not an intrinsic matrix (focal lengths must be > 0)")
        self.T = finite_matrix(T_world_camera, (4, 4), "T_world_camera")
        if int(width) <= 0 or int(height) <= 0:
            raise ValueError(f"image size {width}x{height} is empty")
        self.width, self.height = int(width), int(height)
        self.K_inv = np.linalg.inv(self.K)
        self.origin = self.T[:3, 3].copy()
        self.R = self.T[:3, :3].copy()

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """World directions (N, 3) of the rays through pixels (N, 2) [u, v] (not normalised)."""
        uv1 = np.column_stack([np.asarray(pixels, dtype=float).reshape(-1, 2), np.ones(len(pixels))])
        return (self.R @ (self.K_inv @ uv1.T)).T

    def on_plane(self, pixels: np.ndarray, z: float) -> Tuple[np.ndarray, np.ndarray]:
        """(N, 2) xy where the pixels' rays meet the plane at height z, and an (N,) bool mask of
        the rays that do meet it in front of the camera (the others' xy are NaN)."""
        d = self.rays(pixels)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (z - self.origin[2]) / d[:, 2]
        ok = np.isfinite(t) & (t > 0)
        xy = self.origin[:2] + t[:, None] * d[:, :2]
        xy[~ok] = np.nan
        return xy, ok

    def project(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(N, 2) pixels of world points (N, 3) and an (N,) mask of those in front of the camera."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        cam = (self.R.T @ (p - self.origin).T).T
        front = cam[:, 2] > 1e-9
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = (self.K @ (cam / cam[:, 2:3]).T).T[:, :2]
        uv[~front] = np.nan
        return uv, front

    def pixel_grid_on_plane(self, z: float) -> Tuple[np.ndarray, np.ndarray]:
        """xy (H, W, 2) of every pixel's ray on the plane z and the (H, W) mask of those that hit."""
        u, v = np.meshgrid(np.arange(self.width, dtype=float), np.arange(self.height, dtype=float))
        xy, ok = self.on_plane(np.column_stack([u.ravel(), v.ravel()]), z)
        return xy.reshape(self.height, self.width, 2), ok.reshape(self.height, self.width)

    def ground_sample(self, z: float) -> float:
        """Approximate size [m] of one pixel on the plane z under the principal point."""
        return abs(self.origin[2] - z) / float(self.K[1, 1])

    def key(self) -> bytes:
        """Bytes identifying intrinsics, pose and size (to cache per-view masks)."""
        return self.K.tobytes() + self.T.tobytes() + bytes(f"{self.width}x{self.height}", "ascii")


def polygon_area(polygon: np.ndarray) -> float:
    """Signed area of a 2-D polygon (N, 2): > 0 counter-clockwise."""
    p = np.asarray(polygon, dtype=float).reshape(-1, 2)
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """The intersection of two convex polygons (N, 2) and (M, 2) (Sutherland-Hodgman).

    Written here rather than taken from cv2.intersectConvexConvex, which drops corners of the
    many-vertex, nearly collinear hulls that pixel contours give.
    """
    out = np.asarray(subject, dtype=float).reshape(-1, 2)
    c = np.asarray(clip, dtype=float).reshape(-1, 2)
    if polygon_area(c) < 0:
        c = c[::-1]
    for a, b in zip(c, np.roll(c, -1, axis=0), strict=True):
        if len(out) == 0:
            break
        edge = b - a
        # > 0: left of the clip edge (inside a counter-clockwise polygon).
        side = edge[0] * (out[:, 1] - a[1]) - edge[1] * (out[:, 0] - a[0])
        kept = []
        for i in range(len(out)):
            j = (i + 1) % len(out)
            p, q, sp, sq = out[i], out[j], side[i], side[j]
            if sp >= 0:
                kept.append(p)
            if (sp >= 0) != (sq >= 0):
                kept.append(p + (q - p) * (sp / (sp - sq)))
        out = np.array(kept).reshape(-1, 2)
    return out
