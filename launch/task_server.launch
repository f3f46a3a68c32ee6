<?xml version="1.0"?>
<!--
  The generic task server (task_trees_pkg/task_server): a TaskManager built by an application
  factory over a GeneralCommander, served as the Task action (task_trees_pkg/Task.action) with
  tree introspection (latched ascii tree and tip topics, dot/table/snapshot services) and a task
  status topic. Start it next to launch/arm.launch (ROS commander core, the default):

    roslaunch launch/arm.launch &
    roslaunch launch/task_server.launch
    rosrun task_trees_pkg task_client MoveNamedPoseTask '{"named_pose": "home"}'

  or hosting its own in-process commander and simulator (no commander node):

    roslaunch launch/task_server.launch commander_factory:=task_trees.ros.commanders:inprocess_commander

  Any application reuses it with its own factory: factory:=cgras.tasks:build_task_manager.

  Supervision: respawn:=true (the default unless required:=true; roslaunch refuses both)
  restarts a dead server after respawn_delay s; its tasks in flight are gone (their clients see
  the action server go away and end those goals themselves), the restarted server builds its
  tree again, reconnects to the commander by name and serves new goals. With the ROS commander
  the server survives the commander's death: the running task ends FAILED naming the lost
  commander, and tasks sent after the commander's respawn run. required:=true (tests only) ends
  the whole launch when the server dies.
-->
<launch>
  <arg name="namespace" default="/" doc="group namespace (the arm's)"/>
  <arg name="node_name" default="task_server"/>
  <arg name="factory" default="task_trees.demo.tasks:build_demo_manager"
       doc="module:function(arm_commander, **factory_args) returning an unstarted TaskManager"/>
  <arg name="factory_args" default="{}" doc="YAML dict of keyword arguments of the factory"/>
  <arg name="commander_factory" default="task_trees.ros.commanders:ros_commander"
       doc="module:function(**commander_args) returning a GeneralCommander"/>
  <arg name="commander_args" default="{}" doc="YAML dict of keyword arguments of the commander factory"/>
  <arg name="commander_ready_timeout" default="60.0"/>
  <arg name="action_name" default="task"/>
  <arg name="status_topic" default="task_status"/>
  <arg name="snapshot_dir" default="" doc="where tree snapshots (dot, png, ascii, table) go; empty: none"/>
  <arg name="snapshot_at_start" default="true"/>
  <arg name="snapshot_png" default="true"/>
  <arg name="snapshot_max_width" default="2000"
       doc="widest tree PNG in px: the tree is cut into parts that fit (plus the whole tree as SVG, an html index); 0: one PNG"/>
  <arg name="introspection_rate" default="2.0"/>
  <arg name="monitor_rate" default="20.0"/>
  <arg name="stop_timeout" default="5.0"/>
  <arg name="estop_topic" default="" doc="std_msgs/Bool e-stop topic; empty: none"/>
  <arg name="joint_states_topic" default=""
       doc="with an in-process commander (the node owns the sim): publish its joint states here; empty: none"/>
  <arg name="required" default="false" doc="true: the server's death ends the launch (tests); excludes respawn"/>
  <arg name="respawn" default="$(eval not arg('required'))" doc="restart the server when it dies"/>
  <arg name="respawn_delay" default="2.0" doc="wall s between its death and its restart"/>

  <group ns="$(arg namespace)">
    <node name="$(arg node_name)" pkg="task_trees_pkg" type="task_server" output="screen" required="$(arg required)"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="factory" value="$(arg factory)"/>
      <rosparam param="factory_args" subst_value="true">$(arg factory_args)</rosparam>
      <param name="commander_factory" value="$(arg commander_factory)"/>
      <rosparam param="commander_args" subst_value="true">$(arg commander_args)</rosparam>
      <param name="commander_ready_timeout" value="$(arg commander_ready_timeout)"/>
      <param name="action_name" value="$(arg action_name)"/>
      <param name="status_topic" value="$(arg status_topic)"/>
      <param name="snapshot_dir" value="$(arg snapshot_dir)"/>
      <param name="snapshot_at_start" value="$(arg snapshot_at_start)"/>
      <param name="snapshot_png" value="$(arg snapshot_png)"/>
      <param name="snapshot_max_width" value="$(arg snapshot_max_width)"/>
      <param name="introspection_rate" value="$(arg introspection_rate)"/>
      <param name="monitor_rate" value="$(arg monitor_rate)"/>
      <param name="stop_timeout" value="$(arg stop_timeout)"/>
      <param name="estop_topic" value="$(arg estop_topic)"/>
      <param name="joint_states_topic" value="$(arg joint_states_topic)"/>
    </node>
  </group>
</launch>
