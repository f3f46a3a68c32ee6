"""visualization_msgs markers of the planning scene (for RViz): one marker per object.

World objects are drawn in the scene frame at their pose, attached objects in the frame of the
link carrying them (so they move with the arm without re-publishing). Each publication starts
with a DELETEALL marker, so removed objects disappear. An object given a colour (``rgba``) is
drawn in it; the workspace walls, when set, are one translucent box named ``workspace_walls``.
A marker's name is its namespace, ``<namespace>/<object name>`` (``scene/table``): its text
stays empty, as RViz warns about (and ignores) text on a shape marker.
"""
from __future__ import annotations

import threading
from typing import Callable, Optional, Sequence

import numpy as np
import rospy
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from arm_commander.moves.scene_colours import SceneColours
from arm_commander.planning.collision import Box, Cylinder, Mesh, Sphere
from arm_commander.ros.convert import pose_from_matrix

WORLD_COLOUR = (0.55, 0.6, 0.65, 0.6)
ATTACHED_COLOUR = (0.9, 0.5, 0.1, 0.8)
WALLS_MARKER = "workspace_walls"


def shape_marker(shape, pose: np.ndarray, frame: str, namespace: str, marker_id: int,
                 rgba: Sequence[float], stamp) -> Marker:
    """A Marker drawing one planning-library shape at ``pose`` in ``frame``."""
    m = Marker(ns=namespace, id=marker_id, action=Marker.ADD, pose=pose_from_matrix(pose))
    m.header.frame_id = frame
    m.header.stamp = stamp
    m.color = ColorRGBA(*rgba)
    m.frame_locked = True
    if isinstance(shape, Box):
        m.type = Marker.CUBE
        m.scale.x, m.scale.y, m.scale.z = shape.size
    elif isinstance(shape, Sphere):
        m.type = Marker.SPHERE
        m.scale.x = m.scale.y = m.scale.z = 2.0 * shape.radius
    elif isinstance(shape, Cylinder):
        m.type = Marker.CYLINDER
        m.scale.x = m.scale.y = 2.0 * shape.radius
        m.scale.z = shape.length
    elif isinstance(shape, Mesh):
        m.type = Marker.MESH_RESOURCE
        m.mesh_resource = "file://" + shape.path
        m.scale.x, m.scale.y, m.scale.z = shape.scale
    else:  # a shape type added to the library later: draw nothing rather than crash
        m.action = Marker.DELETE
    return m


def _walls_marker(scene, namespace: str, marker_id: int, rgba, stamp) -> Optional[Marker]:
    bounds = scene.workspace_bounds
    if bounds is None:
        return None
    lo, hi = np.asarray(bounds.minimum, dtype=float), np.asarray(bounds.maximum, dtype=float)
    pose = np.eye(4)
    pose[:3, 3] = (lo + hi) / 2.0
    return shape_marker(Box(tuple(float(v) for v in hi - lo)), pose, scene.frame,
                        marker_namespace(namespace, WALLS_MARKER), marker_id, rgba, stamp)


def marker_namespace(namespace: str, name: str) -> str:
    """The namespace of the marker of object ``name``: ``<namespace>/<name>``."""
    return f"{namespace}/{name}"


def scene_markers(scene, stamp, namespace: str = "scene", colours: Optional[SceneColours] = None) -> MarkerArray:
    """DELETEALL followed by one marker per world object and attached object of ``scene`` (in
    their ``colours``, else the defaults) and one of the workspace walls."""
    colours = colours if colours is not None else SceneColours()
    out = MarkerArray()
    clear = Marker(action=Marker.DELETEALL, ns=namespace)
    clear.header.frame_id = scene.frame
    clear.header.stamp = stamp
    out.markers.append(clear)
    marker_id = 0
    for name, body in sorted(scene.objects.items()):
        marker_id += 1
        out.markers.append(shape_marker(body.shape, body.pose, scene.frame, marker_namespace(namespace, name),
                                        marker_id, colours.object(name) or WORLD_COLOUR, stamp))
    for name, body in sorted(scene.attached_objects.items()):
        marker_id += 1
        out.markers.append(shape_marker(body.shape, body.link_pose, body.link, marker_namespace(namespace, name),
                                        marker_id, colours.object(name) or ATTACHED_COLOUR, stamp))
    walls = _walls_marker(scene, namespace, marker_id + 1, colours.walls(), stamp)
    if walls is not None:
        out.markers.append(walls)
    return out


class SceneMarkerPublisher:
    """Publishes the scene's markers (latched) on change and every ``period`` seconds."""

    def __init__(self, topic: str, scene_source: Callable[[], object], period: float,
                 namespace: str = "scene", scene_lock=None, colours: Optional[SceneColours] = None):
        self._scene = scene_source
        self._colours = colours
        self._namespace = namespace
        self._lock = threading.Lock()
        self._scene_lock = scene_lock if scene_lock is not None else threading.Lock()
        self._pub = rospy.Publisher(topic, MarkerArray, queue_size=2, latch=True)
        self._timer: Optional[rospy.Timer] = None
        if period > 0:
            self._timer = rospy.Timer(rospy.Duration.from_sec(period), lambda _e: self.publish_now(),
                                      reset=True)  # survives a clock jump

    def publish_now(self) -> None:
        try:
            with self._scene_lock:
                msg = scene_markers(self._scene(), rospy.Time.now(), self._namespace, self._colours)
        except Exception as exc:  # never kill the timer thread
            rospy.logerr_throttle(10.0, f"commander: cannot build the scene markers: {exc}")
            return
        with self._lock:
            self._pub.publish(msg)

    def shutdown(self) -> None:
        if self._timer is not None:
            self._timer.shutdown()
