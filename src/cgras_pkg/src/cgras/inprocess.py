"""Wiring of the CGRAS application to the in-process commander core (no ROS).

`inprocess_sensors(core, arm_commander, namespace)` gives the camera over the core's SimDriver
and forwards the driver's range readings to the blackboard key the behaviours read.

The forwarding wraps the driver's listener (`SimDriver.listener`, a public attribute) in a tee
that passes every event on unchanged; it is the stop-gap until the in-process core offers a
range-listener hook of its own.
"""
from __future__ import annotations

from typing import Any

from cgras.sensors import CAMERA_FRAME, RangeFinderBlackboardWriter, SimDriverCamera, commander_link_pose

__all__ = ["inprocess_sensors", "RangeTee"]


class RangeTee:
    """A DriverListener that forwards everything to `inner` and range readings also to `writer`."""

    def __init__(self, inner: Any, writer: RangeFinderBlackboardWriter) -> None:
        self.inner = inner
        self.writer = writer

    def on_range(self, time: float, distance: float) -> None:  # noqa: A002
        self.inner.on_range(time, distance)
        self.writer.on_range(time, distance)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def inprocess_sensors(core: Any, arm_commander: Any, namespace: str, scene: Any = None) -> tuple:
    """(camera, range writer) for an InProcessCore; `namespace` is the task manager's; `scene`
    (a CGRASSceneModel) names the camera's link (``camera_frame``: prefixed robots)."""
    link = getattr(scene, "camera_frame", CAMERA_FRAME) if scene is not None else CAMERA_FRAME
    camera = SimDriverCamera(core.driver, lambda: commander_link_pose(arm_commander, link))
    writer = RangeFinderBlackboardWriter(namespace)
    driver = core.driver
    if not isinstance(driver.listener, RangeTee):
        driver.listener = RangeTee(driver.listener, writer)
    else:
        driver.listener.writer = writer
    return camera, writer
