<?xml version="1.0"?>
<!--
  The arm with its commander, in one namespace: the robot (robot:=sim: launch/sim.launch, the
  PyBullet driver serving ur_robot_driver's interfaces, and a robot state publisher; robot:=real:
  the Universal Robots ROS driver's ur10_bringup.launch) + launch/commander.launch.

    roslaunch launch/arm.launch                                  # headless sim, sim time
    roslaunch launch/arm.launch gui:=true real_time_factor:=2.0
    roslaunch launch/arm.launch robot:=real robot_ip:=192.168.1.102 kinematics_config:=$PWD/config/ur10_calibration.yaml

  robot:=real needs the ROS package ur_robot_driver; without it roslaunch stops at once with a
  message naming it (nodes/launch_check, run while the file is parsed). The commander is the
  same for both: it uses the driver's interfaces only (README: "Interfaces").

  Supervision: no node is required="true". respawn:=true (the default) restarts a dead
  commander and robot_state_publisher after respawn_delay s, and with robot:=sim the sim driver
  too (respawn_driver, default = respawn; a respawned sim driver starts a new sim world with the
  arm at its initial positions: launch/sim.launch). With robot:=real the UR driver's own launch
  file decides about its nodes. The others report a death (the commander ends its move ABORTED
  naming the lost driver; RosCore clients end theirs naming the lost commander) and take the
  restarted node back without a restart of their own.
-->
<launch>
  <arg name="robot" default="sim" doc="sim: the PyBullet UR10; real: a UR10 through ur_robot_driver"/>
  <arg name="robot_ip" default="" doc="robot:=real: the UR controller's IP address"/>
  <arg name="kinematics_config" default="$(dirname)/../config/ur10_calibration.yaml"
       doc="robot:=real: the arm's factory calibration (ur_calibration's calibration_correction output)"/>
  <arg name="namespace" default="/"/>
  <arg name="gui" default="false"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="use_sim_time" default="$(eval arg('robot') == 'sim')" doc="sim: the driver is the clock; real: wall clock"/>
  <arg name="robot_config" default="$(dirname)/../config/robots/ur10_camera.yaml"/>
  <arg name="scene_config" default="" doc="the cell: description YAML or module:function factory; empty = none"/>
  <arg name="cell_arg" default="" doc="argument of the cell factory"/>
  <arg name="named_poses_file" default=""/>
  <arg name="named_poses_dirs" default="$(optenv ROS_HOME ~/.ros)/named_poses:$(dirname)/../config"
       doc="where the named-pose services may read and write (launch/commander.launch)"/>
  <arg name="urdf_file" default="$(dirname)/../urdf/ur10_camera.urdf"/>
  <arg name="driver_config" default="$(dirname)/../config/sim_driver.yaml" doc="robot:=sim: sim_driver parameters (launch/sim.launch)"/>
  <arg name="cell_config" default="$(arg scene_config)"/>
  <arg name="respawn" default="true" doc="restart a dead node (commander, robot_state_publisher, sim driver)"/>
  <arg name="respawn_driver" default="$(arg respawn)" doc="robot:=sim: restart a dead sim driver (a new sim world)"/>
  <arg name="respawn_delay" default="2.0" doc="wall s between a node's death and its restart"/>
  <arg name="shared_workspace" default="" doc="the workspace_arbiter of a cell shared with other arms (launch/commander.launch); empty = the arm is alone"/>
  <arg name="arm_name" default="" doc="this arm's name at the arbiter; empty = the robot config's robot_name"/>
  <arg name="plan_ahead" default="true" doc="the commander plans the next move while one executes (launch/commander.launch)"/>
  <arg name="workspace_wait" default="60.0" doc="a move blocked by another arm waits this long [robot s], then fails naming it"/>
  <arg name="state_publisher" default="state_publisher" doc="robot:=sim: state_publisher (ours, loopback) or robot_state_publisher (C++, listens on 0.0.0.0)"/>

  <param name="launch_checks/robot" command="$(find arm_commander_pkg)/nodes/launch_check choice robot $(arg robot) sim real"/>

  <include if="$(eval robot == 'sim')" file="$(dirname)/sim.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="urdf_file" value="$(arg urdf_file)"/>
    <arg name="driver_config" value="$(arg driver_config)"/>
    <arg name="cell_config" value="$(arg cell_config)"/>
    <arg name="cell_arg" value="$(arg cell_arg)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_driver" value="$(arg respawn_driver)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="state_publisher" value="$(arg state_publisher)"/>
  </include>
  <include if="$(eval robot == 'real')" file="$(dirname)/ur_driver.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="robot_ip" value="$(arg robot_ip)"/>
    <arg name="kinematics_config" value="$(arg kinematics_config)"/>
  </include>
  <include file="$(dirname)/commander.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="robot_config" value="$(arg robot_config)"/>
    <arg name="scene_config" value="$(arg scene_config)"/>
    <arg name="cell_arg" value="$(arg cell_arg)"/>
    <arg name="named_poses_file" value="$(arg named_poses_file)"/>
    <arg name="named_poses_dirs" value="$(arg named_poses_dirs)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="shared_workspace" value="$(arg shared_workspace)"/>
    <arg name="arm_name" value="$(arg arm_name)"/>
    <arg name="workspace_wait" value="$(arg workspace_wait)"/>
    <arg name="plan_ahead" value="$(arg plan_ahead)"/>
  </include>
</launch>
