<?xml version="1.0"?>
<!--
  The CGRAS application: the UR10 cell (robot:=sim, the default: the PyBullet driver and
  robot_state_publisher; robot:=real robot_ip:=...: ur_robot_driver, see README), the
  commander node (launch/arm.launch) and the generic task server serving the CGRAS tree
  (factory cgras.ros.task_factory:build_cgras_task_manager: camera over sim/camera/capture + tf2,
  range finder subscriber, calibration topic), all in one namespace.

    roslaunch launch/cgras.launch                                  # headless, sim time
    roslaunch launch/cgras.launch gui:=true real_time_factor:=1.0 output_dir:=/tmp/cgras
    roslaunch launch/cgras.launch rviz:=true                       # and RViz (config/rviz/cgras.rviz)
    rosrun task_trees_pkg task_client CalibrateTask
    rosrun task_trees_pkg task_client CaptureTask '{"tile_x": 1, "tile_y": 2}'
    rosrun task_trees_pkg task_client CaptureAllTask
    rosrun task_trees_pkg task_client MoveNamedPoseTask '{"named_pose": "stow"}'

  The mission runner (`make demo`, cgras.ros.mission) starts this file on a private master.

  Supervision: no node is required="true": the death of one node does not end the system. The
  others report it (the commander ends its move ABORTED naming the lost driver, the task server
  ends the task FAILED naming the lost commander, clients of the task action end their goals when
  the server goes away) and, with respawn:=true (the default), roslaunch restarts the dead node
  after respawn_delay s and the others take it back: tasks sent after the restart run.
  respawn_driver:=false keeps a dead sim driver dead (a respawned one starts a new sim world:
  the arm back at its initial positions, the sim clock from 0, the calibration to be done again
  as the tank is where the cell file puts it).
-->
<launch>
  <arg name="robot" default="sim" doc="sim: the PyBullet cell; real: a UR10 through ur_robot_driver (camera and range finder are sim-only today)"/>
  <arg name="robot_ip" default="" doc="robot:=real: the UR controller's IP address"/>
  <arg name="kinematics_config" default="$(dirname)/../config/ur10_calibration.yaml" doc="robot:=real: the arm's calibration"/>
  <arg name="namespace" default="/" doc="group namespace of the arm and its task server"/>
  <arg name="use_sim_time" default="$(eval arg('robot') == 'sim')" doc="sim: the driver publishes /clock and every node follows it"/>
  <arg name="real_time_factor" default="1.0" doc="1 = wall clock, > 1 faster, &lt;= 0 as fast as possible"/>
  <arg name="gui" default="false" doc="PyBullet GUI window"/>
  <arg name="output_dir" default="$(optenv ROS_HOME /tmp)/cgras" doc="images go to OUTPUT_DIR/images, tree snapshots to OUTPUT_DIR/tree"/>
  <arg name="scene_config" default="$(dirname)/../config/cgras_scene.yaml" doc="CGRAS task scene"/>
  <arg name="cell_config" default="$(dirname)/../config/cgras_cell.yaml" doc="the cell (sim, planning and scene share it)"/>
  <arg name="robot_config" default="$(dirname)/../config/robots/ur10_camera.yaml"/>
  <arg name="task_server_name" default="task_server"/>
  <arg name="action_name" default="task"/>
  <arg name="status_topic" default="task_status"/>
  <arg name="range_topic" default="sim/range_finder" doc="the sim-only range finder (sensor_msgs/Range)"/>
  <arg name="capture_service" default="sim/camera/capture" doc="the sim-only camera (CaptureImage)"/>
  <arg name="calibration_topic" default="tank_calibration" doc="latched JSON of the current tank pose"/>
  <arg name="tick_rate_hz" default="50.0"/>
  <arg name="plan_ahead" default="true" doc="the commander plans the next move while one executes (launch/commander.launch); false: the baseline"/>
  <arg name="initial_pose" default="stow" doc="named pose the arm converges to when the server starts"/>
  <arg name="commander_ready_timeout" default="120.0"/>
  <arg name="respawn" default="true" doc="restart a dead node (sim driver, robot_state_publisher, commander, task server)"/>
  <arg name="respawn_driver" default="$(arg respawn)" doc="restart a dead sim driver (a new sim world)"/>
  <arg name="respawn_delay" default="2.0" doc="wall s between a node's death and its restart"/>
  <arg name="state_publisher" default="state_publisher" doc="robot:=sim: state_publisher (ours, loopback) or robot_state_publisher (C++, listens on 0.0.0.0)"/>
  <arg name="rviz" default="false" doc="true: RViz with rviz_config and the task status as a text marker (launch/rviz.launch)"/>
  <arg name="rviz_config" default="$(dirname)/../config/rviz/cgras.rviz" doc="the RViz configuration of rviz:=true"/>
  <arg name="rviz_args" default="" doc="more arguments of the viewer (launch/rviz.launch)"/>
  <arg name="rviz_viewer" default="rviz" doc="rviz, or rviz_check (RViz reporting its displays' status: the test)"/>

  <include file="$(dirname)/arm.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="robot_ip" value="$(arg robot_ip)"/>
    <arg name="kinematics_config" value="$(arg kinematics_config)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="robot_config" value="$(arg robot_config)"/>
    <arg name="scene_config" value="cgras.cell:cell_description"/>
    <arg name="cell_arg" value="$(arg cell_config)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_driver" value="$(arg respawn_driver)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="state_publisher" value="$(arg state_publisher)"/>
    <arg name="plan_ahead" value="$(arg plan_ahead)"/>
  </include>

  <include file="$(dirname)/task_server.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="node_name" value="$(arg task_server_name)"/>
    <arg name="factory" value="cgras.ros.task_factory:build_cgras_task_manager"/>
    <arg name="factory_args" value="{scene_config: '$(arg scene_config)', output_dir: '$(arg output_dir)/images', tick_rate_hz: $(arg tick_rate_hz), initial_pose: '$(arg initial_pose)', range_topic: '$(arg range_topic)', capture_service: '$(arg capture_service)', calibration_topic: '$(arg calibration_topic)'}"/>
    <arg name="commander_factory" value="task_trees.ros.commanders:ros_commander"/>
    <arg name="commander_args" value="{commander_ns: commander}"/>
    <arg name="commander_ready_timeout" value="$(arg commander_ready_timeout)"/>
    <arg name="action_name" value="$(arg action_name)"/>
    <arg name="status_topic" value="$(arg status_topic)"/>
    <arg name="snapshot_dir" value="$(arg output_dir)/tree"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>

  <include if="$(arg rviz)" file="$(dirname)/rviz.launch">
    <arg name="rviz_config" value="$(arg rviz_config)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="status_topic" value="$(arg status_topic)"/>
    <arg name="rviz_args" value="$(arg rviz_args)"/>
    <arg name="viewer_pkg" value="$(eval 'rviz' if arg('rviz_viewer') == 'rviz' else 'arm_commander_pkg')"/>
    <arg name="viewer_type" value="$(arg rviz_viewer)"/>
  </include>
</launch>
