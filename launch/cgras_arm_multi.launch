<?xml version="1.0"?>
<!--
  One CGRAS arm of a cell of several arms (launch/cell_multi.launch includes it once per arm,
  launch/cell_mixed.launch once, beside a pick-and-place arm), all in
  the arm's namespace: its prefixed robot description, a robot state publisher (/tf under `world`,
  links arm1_base_link ...), its commander node (launch/commander.launch: frames it broadcasts are
  prefixed with frame_prefix, the other arms are obstacles from the workspace arbiter) and the
  generic task server serving the CGRAS tree over the arm's scene (config/cgras_scene_<arm>.yaml).
  The arm's driver interfaces come from the one sim driver of the including file (/<arm>/joint_states,
  /<arm>/scaled_pos_joint_traj_controller/follow_joint_trajectory, /<arm>/sim/camera/capture, ...).
-->
<launch>
  <arg name="arm" doc="the arm's name = its namespace (arm1, arm2, ...)"/>
  <arg name="config_dir" default="$(dirname)/../config"/>
  <arg name="urdf_file" default="$(dirname)/../urdf/multi/$(arg arm)_ur10_camera.urdf" doc="the prefixed URDF (base pose included)"/>
  <arg name="robot_config" default="$(arg config_dir)/robots/multi/$(arg arm)_ur10_camera.yaml"/>
  <arg name="scene_config" default="$(arg config_dir)/cgras_scene_$(arg arm).yaml" doc="the arm's CGRAS task scene"/>
  <arg name="cell_config" default="$(arg config_dir)/cgras_cell_multi.yaml"/>
  <arg name="cell_factory" default="cgras.cell:cell_description" doc="the commander's cell: a factory (or a cell YAML) whose argument is cell_arg"/>
  <arg name="cell_arg" default="$(arg cell_config)" doc="e.g. config/mixed_cell.yaml with cell_factory arm_commander.cell.compose:cell_description"/>
  <arg name="frame_prefix" default="$(arg arm)_" doc="prefix of the frames the commander broadcasts (scene objects, custom frames)"/>
  <arg name="shared_workspace" default="/workspace_arbiter" doc="the workspace arbiter's namespace; empty: none"/>
  <arg name="workspace_wait" default="60.0" doc="a move blocked by another arm waits this long [robot s], then fails naming it"/>
  <arg name="use_sim_time" default="true"/>
  <arg name="output_dir" default="$(optenv ROS_HOME /tmp)/cgras_multi"/>
  <arg name="tick_rate_hz" default="50.0"/>
  <arg name="initial_pose" default="stow"/>
  <arg name="commander_ready_timeout" default="120.0"/>
  <arg name="tf_publish_frequency" default="50.0"/>
  <arg name="task_server" default="true" doc="false: no task server (the commander alone, for tests)"/>
  <arg name="respawn" default="true"/>
  <arg name="respawn_delay" default="2.0"/>

  <group ns="$(arg arm)">
    <param name="robot_description" textfile="$(arg urdf_file)"/>
    <node name="robot_state_publisher" pkg="arm_commander_pkg" type="state_publisher"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="publish_frequency" value="$(arg tf_publish_frequency)"/>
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
    <arg name="factory" value="cgras.ros.task_factory:build_cgras_task_manager"/>
    <arg name="factory_args" value="{scene_config: '$(arg scene_config)', output_dir: '$(arg output_dir)/$(arg arm)/images', name: 'cgras_$(arg arm)', tick_rate_hz: $(arg tick_rate_hz), initial_pose: '$(arg initial_pose)', range_topic: 'sim/range_finder', capture_service: 'sim/camera/capture', calibration_topic: 'tank_calibration'}"/>
    <arg name="commander_factory" value="task_trees.ros.commanders:ros_commander"/>
    <arg name="commander_args" value="{commander_ns: commander}"/>
    <arg name="commander_ready_timeout" value="$(arg commander_ready_timeout)"/>
    <arg name="snapshot_dir" value="$(arg output_dir)/$(arg arm)/tree"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>
</launch>
