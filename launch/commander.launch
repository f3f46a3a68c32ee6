<?xml version="1.0"?>
<!--
  The commander node (MoveIt move_group-like): planning scene, named poses, custom frames,
  FK/IK/validity services, the move action; plans in a worker process and executes through the
  driver's interfaces only (launch/sim.launch or ur_robot_driver; the robot config's driver
  section names them).

    roslaunch launch/commander.launch                          # next to a running sim.launch
    roslaunch launch/commander.launch namespace:=arm1 robot_config:=/path/to/panda.yaml

  The arm is chosen by robot_config (written by the setup assistant: URDF, planning joints,
  end-effector link, limits, allowed collisions, default named poses). Interfaces live under the
  node's private namespace (<namespace>/commander/...); see arm_commander.ros.node.commander_node.

  Supervision: the node is not required="true"; with respawn:=true (the default) roslaunch
  restarts it after respawn_delay s. A move it was running ends (the driver stops a trajectory
  whose owner is gone; its clients' goals end ABORTED naming the lost node). The restarted node
  loads the robot config, the scene_config cell and named_poses_file again: scene objects,
  attachments and custom frames added at run time through its services are gone, named poses
  saved to named_poses_file are kept. Its clients (RosCore, the task server) reconnect by name.
-->
<launch>
  <arg name="namespace" default="/" doc="group namespace (the driver's, so relative topic names meet)"/>
  <arg name="robot_config" default="$(dirname)/../config/robots/ur10_camera.yaml" doc="setup-assistant robot config"/>
  <arg name="scene_config" default="" doc="the cell of the baseline scene: cell description YAML or module:function factory; empty = none"/>
  <arg name="cell_arg" default="" doc="argument of the scene_config factory"/>
  <arg name="named_poses_file" default="" doc="YAML of named poses loaded at start and written by the save service; empty = the robot config's poses only"/>
  <arg name="named_poses_dirs" default="$(optenv ROS_HOME ~/.ros)/named_poses:$(dirname)/../config"
       doc="':'-separated directories the named_poses/save and load services may use (a relative path lands in the first); nothing outside them is read or written"/>
  <arg name="use_sim_time" default="true"/>
  <arg name="node_name" default="commander"/>
  <arg name="joint_states_topic" default="" doc="the driver's joint states; empty: the robot config's driver section"/>
  <arg name="trajectory_action" default="" doc="the driver's control_msgs/FollowJointTrajectory action; empty: the robot config's (UR: scaled_pos_joint_traj_controller/follow_joint_trajectory)"/>
  <arg name="tf_rate" default="10.0" doc="/tf broadcast rate of scene objects and custom frames [Hz]"/>
  <arg name="frame_prefix" default="" doc="prefix of the frames this commander puts on /tf (objects, custom and cell frames), e.g. arm1_ when several arms share one /tf tree"/>
  <arg name="shared_workspace" default="" doc="the workspace_arbiter node (e.g. /workspace_arbiter) of a cell shared with other arms: they are obstacles of every plan, motions are reserved there first; empty = the arm is alone"/>
  <arg name="arm_name" default="" doc="this arm's name at the arbiter; empty = the robot config's robot_name"/>
  <arg name="plan_ahead" default="true" doc="plan the next move while one executes and reuse repeated plans (param plan_ahead); false: every move plans afresh (the baseline)"/>
  <arg name="workspace_wait" default="60.0" doc="a move blocked by another arm waits this long [robot s], re-planning, then fails naming it"/>
  <arg name="respawn" default="true" doc="restart the node when it dies (run-time scene changes are lost)"/>
  <arg name="respawn_delay" default="2.0" doc="wall s between its death and its restart"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <group ns="$(arg namespace)">
    <node name="$(arg node_name)" pkg="arm_commander_pkg" type="commander_node" output="screen"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="robot_config" value="$(arg robot_config)"/>
      <param name="scene_config" value="$(arg scene_config)"/>
      <param name="cell_arg" value="$(arg cell_arg)"/>
      <param name="named_poses_file" value="$(arg named_poses_file)"/>
      <param name="named_poses_dirs" value="$(arg named_poses_dirs)"/>
      <param name="joint_states_topic" value="$(arg joint_states_topic)"/>
      <param name="trajectory_action" value="$(arg trajectory_action)"/>
      <param name="tf_rate" value="$(arg tf_rate)"/>
      <param name="frame_prefix" value="$(arg frame_prefix)"/>
      <param name="shared_workspace" value="$(arg shared_workspace)"/>
      <param name="arm_name" value="$(arg arm_name)"/>
      <param name="workspace_wait" value="$(arg workspace_wait)"/>
      <param name="plan_ahead" value="$(arg plan_ahead)"/>
    </node>
  </group>
</launch>
