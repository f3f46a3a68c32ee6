"""SceneToRViz: a task scene's regions, positions, rotations and links as RViz markers (ROS edge).

The published `task_trees.scene_to_rviz.SceneToRViz`, on `task_trees.views.scene_markers`: the
display_* calls add persistent markers, republished as one visualization_msgs/MarkerArray every
`pub_period` s on the topic named by the private param `~scene_markers_topic` (default
`scene_markers`, or the `topic` argument); the links of the scene (and custom transforms) go to
/tf when `publish_scenes_transform` is true. The caller owns the node (`rospy.init_node`); none is
created here, and the timer callback only publishes what was prepared by the display_* calls.
"""
from __future__ import annotations

import threading
from typing import Any, Optional, Sequence

import rospy
import tf2_ros
from geometry_msgs.msg import Point, TransformStamped
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from arm_commander.geometry import transforms as tf
from task_trees.views import scene_markers as sm

TOPIC_PARAM = "~scene_markers_topic"
DEFAULT_TOPIC = "scene_markers"
_TYPES = {"cube": Marker.CUBE, "sphere": Marker.SPHERE, "arrow": Marker.ARROW, "line": Marker.LINE_LIST,
          "mesh": Marker.MESH_RESOURCE, "cylinder": Marker.CYLINDER}


def to_marker(spec: sm.MarkerSpec) -> Marker:
    """A visualization_msgs/Marker of a MarkerSpec."""
    m = Marker()
    m.header.frame_id = spec.frame
    m.ns, m.id, m.type, m.action = spec.ns, spec.id, _TYPES[spec.type], Marker.ADD
    m.pose.position.x, m.pose.position.y, m.pose.position.z = spec.xyzrpy[:3]
    q = tf.rpy_to_quaternion(spec.xyzrpy[3:])
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = (float(v) for v in q)
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in spec.scale)
    m.color = ColorRGBA(*spec.rgba)
    m.points = [Point(*p) for p in spec.points]
    if spec.mesh:
        m.mesh_resource = spec.mesh
    return m


def _transform(name: str, parent: str, xyz: Sequence[float], rpy: Sequence[float]) -> TransformStamped:
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, name
    t.header.stamp = rospy.Time.now()
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (float(v) for v in xyz)
    q = tf.rpy_to_quaternion(rpy)
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in q)
    return t


class SceneToRViz:
    """Markers and transforms of a task scene (a TaskScene in the published format or ours)."""

    def __init__(self, the_scene: Any, base_frame: Optional[str] = None, publish_scenes_transform: bool = True,
                 pub_period: float = 0.1, topic: Optional[str] = None) -> None:
        if rospy.get_node_uri() is None:
            raise RuntimeError("SceneToRViz needs a ROS node: call rospy.init_node(...) first")
        if not pub_period > 0:
            raise ValueError(f"SceneToRViz: pub_period must be > 0 s, got {pub_period!r}")
        self.the_scene = the_scene
        self.base_frame = base_frame or "world"
        self.is_transform_publisher = bool(publish_scenes_transform)
        self.publishable_scene_names: Optional[list] = None
        self._lock = threading.Lock()
        self._markers: dict[tuple, Marker] = {}
        self._custom: dict[str, tuple] = {}
        self.topic = topic or rospy.get_param(TOPIC_PARAM, DEFAULT_TOPIC)
        self._publisher = rospy.Publisher(self.topic, MarkerArray, queue_size=10, latch=True)
        self._tf = tf2_ros.TransformBroadcaster()
        self._timer = rospy.Timer(rospy.Duration(pub_period), self._publish)

    # -- the published API -------------------------------------------------------------------
    def set_publish_links_transform(self, link_names: Optional[list] = None) -> None:
        """Publish the transforms of these scenes' links only (None: all)."""
        if link_names is not None and not isinstance(link_names, (list, tuple)):
            raise TypeError(f"set_publish_links_transform: expected a list of names or None, got {link_names!r}")
        self.publishable_scene_names = None if link_names is None else list(link_names)

    def display_bbox_regions(self, config_key: str, plane: str = "xy", reference_frame: Optional[str] = None,
                             rgba: Sequence[float] = sm.DEFAULT_RGBA) -> None:
        if plane not in (None, "xy"):
            raise ValueError(f"display_bbox_regions: only the 'xy' plane is drawn, got {plane!r}")
        self._add(sm.region_markers(config_key, self.the_scene.query_config(config_key),
                                    reference_frame or self.base_frame, rgba))

    def display_positions(self, config_key: str, reference_frame: Optional[str] = None,
                          rgba: Sequence[float] = (1.0, 0.0, 0.0, 0.8)) -> None:
        self._add(sm.position_markers(config_key, self.the_scene.query_config(config_key),
                                      reference_frame or self.base_frame, rgba))

    def display_rotations(self, config_key: str, arrow_length: float = 1.0, reference_frame: Optional[str] = None,
                          rgba: Sequence[float] = (1.0, 0.0, 0.0, 0.8)) -> None:
        self._add(sm.rotation_markers(config_key, self.the_scene.query_config(config_key),
                                      reference_frame or self.base_frame, rgba, arrow_length))

    def display_link(self, scene_name: str, reference_frame: Optional[str] = None,
                     rgba: Sequence[float] = (1.0, 0.0, 0.0, 0.8)) -> None:
        self._add(sm.link_markers(self.the_scene, scene_name, rgba, reference_frame or self.base_frame))

    def add_custom_transform(self, name: str, xyz: Sequence[float], rpy: Sequence[float], frame: str) -> None:
        if not all(v is not None for v in (name, xyz, rpy, frame)):
            raise ValueError("add_custom_transform: name, xyz, rpy and frame are required")
        with self._lock:
            self._custom[name] = (list(xyz), list(rpy), frame)

    def update_custom_transform_pose(self, name: str, xyz: Optional[Sequence[float]] = None,
                                     rpy: Optional[Sequence[float]] = None, frame: Optional[str] = None) -> None:
        with self._lock:
            if name not in self._custom:
                raise KeyError(f"update_custom_transform_pose: no custom transform {name!r}")
            old = self._custom[name]
            self._custom[name] = (list(xyz) if xyz is not None else old[0], list(rpy) if rpy is not None else old[1],
                                  frame or old[2])

    def remove_custom_transform(self, name: Optional[str] = None) -> None:
        """Remove one custom transform, or all when name is None."""
        with self._lock:
            if name is None:
                self._custom.clear()
            else:
                self._custom.pop(name, None)

    def markers(self) -> MarkerArray:
        """The persistent markers as one MarkerArray (a new message)."""
        with self._lock:
            return MarkerArray(markers=list(self._markers.values()))

    def shutdown(self) -> None:
        self._timer.shutdown()
        self._publisher.unregister()

    # -- internals ---------------------------------------------------------------------------
    def _add(self, specs: list) -> None:
        with self._lock:
            for spec in specs:
                self._markers[(spec.ns, spec.id)] = to_marker(spec)

    def _publish(self, _event: Any = None) -> None:
        array = self.markers()
        now = rospy.Time.now()
        for m in array.markers:
            m.header.stamp = now
        self._publisher.publish(array)
        transforms = []
        if self.is_transform_publisher:
            for table in (getattr(self.the_scene, "frames", {}), getattr(self.the_scene, "objects", {})):
                for name, spec in table.items():
                    if self.publishable_scene_names is None or name in self.publishable_scene_names:
                        parent = getattr(spec, "parent", None) if hasattr(spec, "parent") else spec.frame
                        transforms.append(_transform(name, parent or self.base_frame, spec.xyz, spec.rpy))
        with self._lock:
            custom = list(self._custom.items())
        transforms += [_transform(n, frame, xyz, rpy) for n, (xyz, rpy, frame) in custom]
        if transforms:
            self._tf.sendTransform(transforms)
