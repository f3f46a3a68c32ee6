"""The ROS edge of the scene markers: MarkerSpec -> visualization_msgs/Marker (no master needed),
and SceneToRViz refusing to run without a node (it never creates one behind the caller's back)."""
from __future__ import annotations

import pytest
from visualization_msgs.msg import Marker

from task_trees.ros.scene_to_rviz import SceneToRViz, to_marker
from task_trees.scene.published_format import Scene
from task_trees.views import scene_markers


def test_specs_become_markers_with_pose_scale_colour_and_points():
    scene = Scene(data={"scenes": {"root": {"regions": {"bench": [-0.8, -0.4, 0.9, 0.6]},
                                            "positions": {"x_line": [None, 0.2, 0.3]}}}})
    (region,) = scene_markers.region_markers("regions", scene.query_config("regions"), "world")
    marker = to_marker(region)
    assert marker.type == Marker.CUBE and marker.header.frame_id == "world" and marker.ns == "regions.bench"
    assert (marker.pose.position.x, marker.pose.position.y) == pytest.approx((0.05, 0.1))
    assert marker.pose.orientation.w == pytest.approx(1.0) and marker.scale.x == pytest.approx(1.7)
    assert marker.color.a == pytest.approx(0.2)
    (line,) = scene_markers.position_markers("positions", scene.query_config("positions"), "world")
    line_marker = to_marker(line)
    assert line_marker.type == Marker.LINE_LIST and [p.x for p in line_marker.points] == [-1.0, 1.0]


def test_scene_to_rviz_needs_the_callers_node():
    scene = Scene(data={"scenes": {"root": {}}})
    with pytest.raises(RuntimeError, match="rospy.init_node"):
        SceneToRViz(scene)
