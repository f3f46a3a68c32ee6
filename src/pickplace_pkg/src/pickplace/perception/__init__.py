"""Perception of the objects on the belt from an overhead camera (ROS-free).

`Detector` (one image -> `Detection` list: segmentation against the belt, contours, moments,
the top face on the belt plane by the pinhole model and the camera pose), `Tracker` (identities
and velocities across frames, track loss, prediction out of view), `Perception` (both, for one
camera: what the ROS node and in-process runs call per frame) and `scoring` (error against the
sim's truth).
"""
from pickplace.perception.config import (
    BeltRegion,
    DetectorConfig,
    ObjectType,
    PerceptionConfig,
    TrackerConfig,
    load_perception_config,
    perception_config_from_mapping,
)
from pickplace.perception.detector import Detection, Detector
from pickplace.perception.geometry import CameraView
from pickplace.perception.pipeline import FrameResult, Perception
from pickplace.perception.tracker import TrackedObject, Tracker

__all__ = ["BeltRegion", "DetectorConfig", "ObjectType", "PerceptionConfig", "TrackerConfig", "load_perception_config",
           "perception_config_from_mapping", "Detection", "Detector", "CameraView", "Perception", "FrameResult",
           "TrackedObject", "Tracker"]
