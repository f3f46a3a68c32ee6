<?xml version="1.0"?>
<!--
  The simulated arm with its commander: launch/sim.launch (PyBullet driver, robot_state_publisher)
  + launch/commander.launch, in one namespace.

    roslaunch launch/arm.launch                                  # headless, sim time
    roslaunch launch/arm.launch gui:=true real_time_factor:=2.0
-->
<launch>
  <arg name="namespace" default="/"/>
  <arg name="gui" default="false"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="use_sim_time" default="true"/>
  <arg name="robot_config" default="$(dirname)/../config/robots/ur10_camera.yaml"/>
  <arg name="scene_config" default="" doc="the cell: description YAML or module:function factory; empty = none"/>
  <arg name="cell_arg" default="" doc="argument of the cell factory"/>
  <arg name="named_poses_file" default=""/>
  <arg name="urdf_file" default="$(dirname)/../urdf/ur10_camera.urdf"/>
  <arg name="cell_config" default="$(arg scene_config)"/>

  <include file="$(dirname)/sim.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="urdf_file" value="$(arg urdf_file)"/>
    <arg name="cell_config" value="$(arg cell_config)"/>
    <arg name="cell_arg" value="$(arg cell_arg)"/>
  </include>
  <include file="$(dirname)/commander.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="robot_config" value="$(arg robot_config)"/>
    <arg name="scene_config" value="$(arg scene_config)"/>
    <arg name="cell_arg" value="$(arg cell_arg)"/>
    <arg name="named_poses_file" value="$(arg named_poses_file)"/>
  </include>
</launch>
