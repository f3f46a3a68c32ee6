<?xml version="1.0"?>
<!--
  robot_description for ur_robot_driver's bringup (its robot_description_file argument): our
  UR10 with the camera end-effector instead of ur_description's bare UR10, so robot_state_publisher
  puts the camera frames on /tf. The driver passes `limited` and `kinematics_config`; this URDF
  has the nominal UR10 kinematics (the driver's calibration check uses kinematics_config).
-->
<launch>
  <arg name="limited" default="false"/>
  <arg name="kinematics_config" default=""/>
  <arg name="urdf_file" default="$(dirname)/../urdf/ur10_camera.urdf"/>
  <param name="robot_description" textfile="$(arg urdf_file)"/>
</launch>
