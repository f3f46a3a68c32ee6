<?xml version="1.0"?>
<!--
  Looking at a running cell in RViz: rviz with a configuration (config/rviz/*.rviz) and the
  status_marker node that turns the task server's status into a text marker RViz shows.
  Included by cgras.launch and pickplace.launch with rviz:=true; on its own, against a running
  system:

    roslaunch launch/rviz.launch rviz_config:=$PWD/config/rviz/cgras.rviz

  The configurations name absolute topics of the default namespace (/commander/scene_markers,
  /commander/planned_path_marker, /task_status_marker, /sim/...); in another namespace, change
  them in RViz (and save a copy of the configuration).
-->
<launch>
  <arg name="rviz_config" doc="the .rviz file"/>
  <arg name="namespace" default="/" doc="the arm's and task server's namespace"/>
  <arg name="status_topic" default="task_status" doc="the task server's status topic (JSON in std_msgs/String)"/>
  <arg name="status_marker_topic" default="task_status_marker" doc="the text marker of the task status"/>
  <arg name="status_frame" default="world" doc="frame of the status text"/>
  <arg name="status_position" default="[0.0, 0.0, 2.0]" doc="where the status text stands in status_frame"/>
  <arg name="rviz_args" default="" doc="more arguments of the viewer (rviz: e.g. -l, log its ogre output)"/>
  <arg name="viewer_pkg" default="rviz" doc="the viewer's package: rviz, or arm_commander_pkg with viewer_type:=rviz_check"/>
  <arg name="viewer_type" default="rviz" doc="rviz, or rviz_check (the same RViz window, reporting each display's status: its tests)"/>

  <group ns="$(arg namespace)">
    <node name="status_marker" pkg="task_trees_pkg" type="status_marker">
      <param name="status_topic" value="$(arg status_topic)"/>
      <param name="marker_topic" value="$(arg status_marker_topic)"/>
      <param name="frame" value="$(arg status_frame)"/>
      <rosparam param="position" subst_value="true">$(arg status_position)</rosparam>
    </node>
    <node name="rviz" pkg="$(arg viewer_pkg)" type="$(arg viewer_type)" args="-d $(arg rviz_config) $(arg rviz_args)"
          output="screen"/>
  </group>
</launch>
