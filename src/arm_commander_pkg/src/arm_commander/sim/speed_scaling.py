"""The speed slider and the speed scaling of the simulated UR controller, without ROS.

The effective factor (what ``speed_scaling_factor`` reports) is slider x safety scaling, and 0
while the program does not play (stopped, paused, protective stop). The scaled trajectory
controller advances a trajectory's time parameter by factor x dt per sim step, so at slider 0.5
a trajectory takes twice as long, and its goal_time_tolerance is counted in trajectory time too.
"""
from __future__ import annotations

from typing import Tuple

SLIDER_MIN = 0.01
SLIDER_MAX = 1.0


class SpeedScaling:
    """Slider fraction and safety scaling. Not thread-safe (the driver's state lock guards it)."""

    def __init__(self, slider: float = 1.0, safety_scaling: float = 1.0):
        ok, message = self.check(slider)
        if not ok:
            raise ValueError(f"speed slider: {message}")
        self.slider = float(slider)
        self.safety_scaling = float(safety_scaling)

    @staticmethod
    def check(fraction: float) -> Tuple[bool, str]:
        """(acceptable, message) for a slider fraction: the driver takes 0.01 .. 1.0."""
        try:
            value = float(fraction)
        except (TypeError, ValueError):
            return False, f"speed slider fraction {fraction!r} is not a number"
        if not SLIDER_MIN <= value <= SLIDER_MAX:  # also refuses NaN
            return False, f"speed slider fraction {value!r} is outside [{SLIDER_MIN}, {SLIDER_MAX}]"
        return True, f"speed slider set to {value:g}"

    def set_slider(self, fraction: float) -> Tuple[bool, str]:
        """Set the slider; (success, message). A refused value changes nothing."""
        ok, message = self.check(fraction)
        if ok:
            self.slider = float(fraction)
        return ok, message

    def factor(self, program_playing: bool) -> float:
        """The effective speed scaling."""
        return self.slider * self.safety_scaling if program_playing else 0.0
