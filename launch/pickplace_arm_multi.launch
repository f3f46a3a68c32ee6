<?xml version="1.0"?>
<!--
  One pick-and-place arm of a cell of several arms (launch/cell_mixed.launch includes it), all in
  the arm's namespace: its prefixed robot description, a robot state publisher (/tf under
  `world`, links arm2_base_link ... arm2_suction_tip), its commander node (launch/commander.launch:
  the frames it broadcasts prefixed, e.g. arm2_object_3), the perception node (the cell's overhead
  camera -> tracked objects) and the generic task server serving the pick-and-place tree
  (pickplace.ros.task_factory:build_pickplace_task_manager, the scene's per-robot overrides of
  `robot`). The arm's driver interfaces come from the one sim driver of the including file, and so
  do the conveyor's (conveyor_ns) and the overhead camera's (camera_ns): they are the cell's.
-->
<launch>
  <arg name="arm" doc="the arm's name = its namespace"/>
  <arg name="config_dir" default="$(dirname)/../config"/>
  <arg name="robot" default="ur10_suction" doc="the robot the pick-and-place cell is placed for"/>
  <arg name="urdf_file" default="$(dirname)/../urdf/mixed/$(arg arm)_$(arg robot).urdf" doc="the prefixed URDF (base pose included)"/>
  <arg name="robot_config" default="$(arg config_dir)/robots/mixed/$(arg arm)_$(arg robot).yaml"/>
  <arg name="scene_config" default="$(arg config_dir)/pickplace_scene.yaml"/>
  <arg name="scene_robot" default="$(arg arm)_$(arg robot)" doc="the scene's per-robot overrides (robots: in the scene file)"/>
  <arg name="pickplace_cell" default="$(arg config_dir)/pickplace_cell.yaml" doc="the belt and object kinds the perception knows"/>
  <arg name="perception_config" default="$(arg config_dir)/pickplace_perception.yaml"/>
  <arg name="cell_factory" default="pickplace.cell:cell_description" doc="the commander's cell"/>
  <arg name="cell_arg" default="$(arg pickplace_cell)#$(arg robot)"/>
  <arg name="frame_prefix" default="$(arg arm)_"/>
  <arg name="shared_workspace" default="" doc="the workspace arbiter's namespace; empty: none (see launch/cell_mixed.launch)"/>
  <arg name="workspace_wait" default="60.0"/>
  <arg name="camera_ns" default="/overhead_camera" doc="the cell's overhead camera: CAMERA_NS/image_raw, CAMERA_NS/camera_info"/>
  <arg name="conveyor_ns" default="/conveyor" doc="the cell's conveyor: CONVEYOR_NS/state"/>
  <arg name="objects_topic" default="objects"/>
  <arg name="perceived_frame_prefix" default="$(arg arm)_perceived_object_"/>
  <arg name="report_topic" default="pick_report"/>
  <arg name="use_sim_time" default="true"/>
  <arg name="output_dir" default="$(optenv ROS_HOME /tmp)/cell_mixed"/>
  <arg name="tick_rate_hz" default="50.0"/>
  <arg name="commander_ready_timeout" default="120.0"/>
  <arg name="tf_publish_frequency" default="50.0"/>
  <arg name="task_server" default="true"/>
  <arg name="respawn" default="true"/>
  <arg name="respawn_delay" default="2.0"/>

  <group ns="$(arg arm)">
    <param name="robot_description" textfile="$(arg urdf_file)"/>
    <node name="robot_state_publisher" pkg="arm_commander_pkg" type="state_publisher"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="publish_frequency" value="$(arg tf_publish_frequency)"/>
    </node>
    <node name="perception" pkg="pickplace_pkg" type="perception" output="screen"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="image_topic" value="$(arg camera_ns)/image_raw"/>
      <param name="camera_info_topic" value="$(arg camera_ns)/camera_info"/>
      <param name="objects_topic" value="$(arg objects_topic)"/>
      <param name="frame_prefix" value="$(arg perceived_frame_prefix)"/>
      <param name="conveyor_state_topic" value="$(arg conveyor_ns)/state"/>
      <param name="cell_config" value="$(arg pickplace_cell)"/>
      <param name="cell_arg" value="$(arg robot)"/>
      <param name="config" value="$(arg perception_config)"/>
    </node>
  </group>
  <include file="$(dirname)/commander.launch">
    <arg name="namespace" value="$(arg arm)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="robot_config" value="$(arg robot_config)"/>
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
    <arg name="shared_workspace" value="$(arg shared_workspace)"/>
    <arg name="arm_name" value="$(arg arm)"/>
    <arg name="workspace_wait" value="$(arg workspace_wait)"/>
    <arg name="scene_config" value="$(arg cell_factory)"/>
    <arg name="cell_arg" value="$(arg cell_arg)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>
  <include if="$(arg task_server)" file="$(dirname)/task_server.launch">
    <arg name="namespace" value="$(arg arm)"/>
    <arg name="factory" value="pickplace.ros.task_factory:build_pickplace_task_manager"/>
    <arg name="factory_args" value="{scene_config: '$(arg scene_config)', robot: '$(arg scene_robot)', name: 'pickplace_$(arg arm)', tick_rate_hz: $(arg tick_rate_hz), objects_topic: '$(arg objects_topic)', conveyor_state_topic: '$(arg conveyor_ns)/state', report_topic: '$(arg report_topic)'}"/>
    <arg name="commander_factory" value="task_trees.ros.commanders:ros_commander"/>
    <arg name="commander_args" value="{commander_ns: commander}"/>
    <arg name="commander_ready_timeout" value="$(arg commander_ready_timeout)"/>
    <arg name="snapshot_dir" value="$(arg output_dir)/$(arg arm)/tree"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>
</launch>
