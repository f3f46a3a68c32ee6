"""One camera's perception: detector + tracker per frame, with the frame's processing time.

Used by the ROS node (`pickplace.ros.perception_node`) and by in-process runs alike:
``Perception(config).process(rgb, K, T_world_camera, stamp)``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from pickplace.perception.config import PerceptionConfig
from pickplace.perception.detector import Detection, Detector
from pickplace.perception.geometry import CameraView
from pickplace.perception.tracker import TrackedObject, Tracker

__all__ = ["FrameResult", "Perception"]


@dataclass(frozen=True)
class FrameResult:
    """What one frame gave: the published tracks, the raw detections, the time it took [s]
    (wall clock, and this thread's CPU time: the figure that does not grow with the load)."""

    stamp: float
    objects: List[TrackedObject]
    detections: List[Detection]
    seconds: float
    cpu_seconds: float = 0.0


class Perception:
    """Detector and tracker of one camera (not thread-safe: one caller at a time)."""

    def __init__(self, config: PerceptionConfig) -> None:
        self.config = config
        self.detector = Detector(config.detector)
        self.tracker = Tracker(config.tracker, config.detector.belt)
        self._view: Optional[CameraView] = None
        self.frames = 0
        self.total_seconds = 0.0
        self.total_cpu_seconds = 0.0
        self.max_seconds = 0.0

    def process(self, rgb: np.ndarray, K: np.ndarray, T_world_camera: np.ndarray, stamp: float) -> FrameResult:
        """Detect and track in one image taken at `stamp` [s] (ValueError on a bad input)."""
        start, cpu_start = time.perf_counter(), time.thread_time()
        image = np.asarray(rgb)
        if image.ndim != 3:
            raise ValueError(f"image: expected an (H, W, 3) array, got shape {image.shape}")
        view = CameraView(K, T_world_camera, image.shape[1], image.shape[0])
        if self._view is not None and self._view.key() == view.key():
            view = self._view                 # keep the detector's cached regions' key cheap
        self._view = view
        detections = self.detector.detect(image, view)
        objects = self.tracker.update(detections, float(stamp),
                                      lambda p, r: self.detector.in_view(view, p, r))
        seconds, cpu = time.perf_counter() - start, time.thread_time() - cpu_start
        self.frames += 1
        self.total_seconds += seconds
        self.total_cpu_seconds += cpu
        self.max_seconds = max(self.max_seconds, seconds)
        return FrameResult(float(stamp), objects, detections, seconds, cpu)

    def set_belt_speed(self, speed: Optional[float], stamp: Optional[float] = None) -> None:
        """The belt's speed [m/s] from `stamp` on (default: the last frame's time); tracks out
        of view move with it. None: unknown (they keep their own estimate)."""
        self.tracker.set_belt_velocity(speed, stamp)

    @property
    def mean_seconds(self) -> float:
        """Mean wall time of a frame so far [s]."""
        return self.total_seconds / self.frames if self.frames else 0.0

    @property
    def mean_cpu_seconds(self) -> float:
        """Mean CPU time of a frame so far [s]."""
        return self.total_cpu_seconds / self.frames if self.frames else 0.0
