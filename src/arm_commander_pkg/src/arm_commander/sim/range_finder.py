"""Ray-cast range finder along the x axis of a robot link (sensor_msgs/Range frame convention).

Visual-only bodies (images, a liquid surface) have no collision shape, so the beam passes through
them and hits the solid surface behind. The robot's own links are skipped: the beam starts
on the face of the camera housing. Readings follow REP 117: +inf when nothing is within
max_range, -inf when the hit is closer than min_range.
"""
from __future__ import annotations

import math

from arm_commander.sim.world import SimWorld

# How far past a hit on the robot itself the beam is restarted (m).
_SELF_SKIP = 1e-4
_MAX_SELF_HITS = 8


class RangeFinder:
    """Distance from `frame`'s origin along its x axis to the first non-robot surface."""

    def __init__(self, world: SimWorld, frame: str, min_range: float, max_range: float):
        world.link_pose(frame)  # KeyError naming the link now rather than at the first reading
        self.world = world
        self.frame = frame
        self.min_range = float(min_range)
        self.max_range = float(max_range)

    def measure(self) -> float:
        """Range in metres (+inf: no hit within max_range; -inf: closer than min_range)."""
        origin, rotation = self.world.link_pose(self.frame)
        direction = rotation[:, 0]
        travelled = 0.0
        for _ in range(_MAX_SELF_HITS):
            start = origin + direction * travelled
            end = origin + direction * self.max_range
            if travelled >= self.max_range:
                return math.inf
            hit = self.world.client.rayTest(start.tolist(), end.tolist())[0]
            body, fraction = hit[0], hit[2]
            if body < 0:
                return math.inf
            distance = travelled + fraction * (self.max_range - travelled)
            if body != self.world.robot:
                return -math.inf if distance < self.min_range else float(distance)
            travelled = distance + _SELF_SKIP
        return math.inf

