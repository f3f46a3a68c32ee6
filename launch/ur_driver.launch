<?xml version="1.0"?>
<!--
  A real UR10 through the Universal Robots ROS driver (ur_robot_driver, ROS 1): its
  ur10_bringup.launch with the robot's IP, its calibration and our URDF (the arm with the camera
  end-effector, so /tf has the camera frames). Included by launch/arm.launch robot:=real.

  The first tag checks, while roslaunch parses this file, that ur_robot_driver is installed;
  if it is not, roslaunch stops with a message naming it and exit code 1 (nodes/launch_check).
-->
<launch>
  <arg name="robot_ip" doc="the UR controller's IP address"/>
  <arg name="kinematics_config" doc="the arm's calibration (ur_calibration's calibration_correction output)"/>
  <arg name="namespace" default="/"/>

  <param name="launch_checks/ur_robot_driver"
         command="$(find arm_commander_pkg)/nodes/launch_check package ur_robot_driver robot:=real"/>
  <param name="launch_checks/robot_ip"
         command="$(find arm_commander_pkg)/nodes/launch_check nonempty robot_ip '$(arg robot_ip)'"/>
  <param name="/use_sim_time" value="false"/>

  <group ns="$(arg namespace)">
    <include file="$(find ur_robot_driver)/launch/ur10_bringup.launch">
      <arg name="robot_ip" value="$(arg robot_ip)"/>
      <arg name="kinematics_config" value="$(arg kinematics_config)"/>
      <arg name="robot_description_file" value="$(dirname)/load_urdf.launch"/>
    </include>
  </group>
</launch>
