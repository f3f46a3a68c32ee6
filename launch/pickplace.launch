<?xml version="1.0"?>
<!--
  The conveyor pick-and-place application (report 2.1): the simulated cell (robot:=sim: the
  PyBullet driver with the conveyor and suction plug-ins, the conveyor's ROS interfaces in the
  driver process, and the robot state publisher), the commander node (launch/arm.launch), the
  perception node (overhead camera -> tracked objects + a TF frame each) and the generic task
  server serving the pick-and-place tree (factory pickplace.ros.task_factory:build_pickplace_task_manager),
  all in one namespace.

    roslaunch launch/pickplace.launch                                   # UR10, headless, sim time
    roslaunch launch/pickplace.launch arm:=panda                        # the Franka Panda
    roslaunch launch/pickplace.launch robot_config:=/path/to/ur10_suction.yaml gui:=true real_time_factor:=1.0
    roslaunch launch/pickplace.launch max_objects:=6 spawn_interval:=8  # 6 objects, 8 s of belt travel apart
    roslaunch launch/pickplace.launch rviz:=true                        # and RViz (config/rviz/pickplace.rviz)
    rosservice call /conveyor/set_speed 0.2                             # or rostopic pub /conveyor/speed_command
    rosrun task_trees_pkg task_client PickAllTask '{"count": 6}'

  The mission runner (`make demo-pickplace`, pickplace.ros.mission) starts this file on a private
  master. arm:= picks the defaults of robot_config, urdf_file and driver_config (each may be given
  on its own); the cell places the belt and the bin for that robot (cell_arg).

  Supervision as in launch/cgras.launch: no node is required="true"; with respawn:=true (the
  default) roslaunch restarts a dead node after respawn_delay s (a respawned sim driver starts a
  new sim world: an empty belt, the arm at its initial positions, the clock from 0).
-->
<launch>
  <arg name="arm" default="ur10" doc="ur10 | panda: the defaults of robot_config, urdf_file, driver_config"/>
  <arg name="robot" default="$(eval {'ur10': 'ur10_suction', 'panda': 'panda_suction'}[arg('arm')])"
       doc="robot name: where the cell places belt and bin, the task scene's overrides, the default files"/>
  <arg name="robot_config" default="$(dirname)/../config/robots/$(arg robot).yaml"/>
  <arg name="urdf_file" default="$(dirname)/../urdf/$(arg robot).urdf"/>
  <arg name="driver_config" default="$(eval dirname() + '/../config/' + {'ur10': 'sim_driver', 'panda': 'sim_driver_panda'}[arg('arm')] + '.yaml')"
       doc="sim_driver parameters (joints, initial positions, ...)"/>
  <arg name="namespace" default="/" doc="group namespace of the arm, its task server and perception"/>
  <arg name="use_sim_time" default="true" doc="the driver publishes /clock and every node follows it"/>
  <arg name="real_time_factor" default="1.0" doc="1 = wall clock, > 1 faster, &lt;= 0 as fast as possible"/>
  <arg name="gui" default="false" doc="PyBullet GUI window"/>
  <arg name="output_dir" default="$(optenv ROS_HOME /tmp)/pickplace" doc="tree snapshots go to OUTPUT_DIR/tree"/>
  <arg name="cell_config" default="$(dirname)/../config/pickplace_cell.yaml" doc="the cell (sim, planning and scene share it)"/>
  <arg name="cell_arg" default="$(arg cell_config)#$(arg robot)" doc="argument of the cell factory pickplace.cell:cell_description"/>
  <arg name="scene_config" default="$(dirname)/../config/pickplace_scene.yaml" doc="the pick-and-place task scene"/>
  <arg name="perception_config" default="$(dirname)/../config/pickplace_perception.yaml" doc="perception tuning YAML (the belt and the object kinds come from the cell)"/>
  <!-- names -->
  <arg name="task_server_name" default="task_server"/>
  <arg name="action_name" default="task"/>
  <arg name="status_topic" default="task_status"/>
  <arg name="objects_topic" default="objects" doc="pickplace_pkg/DetectedObjects of the perception node"/>
  <arg name="perceived_frame_prefix" default="perceived_object_"
       doc="the perception node's TF frame of track N: PREFIX + N (the commander's moving frames, followed by the arm, are the task scene's tracking.frame_prefix + N)"/>
  <arg name="camera_ns" default="overhead_camera" doc="the overhead camera (the cell names it): CAMERA_NS/image_raw + CAMERA_NS/camera_info"/>
  <arg name="conveyor_ns" default="conveyor" doc="conveyor/set_speed, conveyor/speed_command, conveyor/state"/>
  <arg name="truth_topic" default="sim/object_truth" doc="the simulator's true object poses (scoring only)"/>
  <arg name="report_topic" default="pick_report" doc="latched JSON: the tree's record of every object"/>
  <!-- rates -->
  <arg name="tick_rate_hz" default="50.0"/>
  <arg name="conveyor_state_rate" default="10.0" doc="conveyor/state messages per sim second"/>
  <arg name="truth_rate" default="10.0" doc="sim/object_truth messages per sim second (0: none)"/>
  <!-- the spawner (pickplace.ros.spawn_control) -->
  <arg name="spawn_interval" default="" doc="s of belt running time between spawned objects; empty: the cell's timed spawner"/>
  <arg name="max_objects" default="0" doc="spawning stops after this many objects; 0: the cell's limit"/>
  <arg name="commander_ready_timeout" default="120.0"/>
  <arg name="respawn" default="true" doc="restart a dead node (sim driver, state publisher, commander, perception, task server)"/>
  <arg name="respawn_driver" default="$(arg respawn)" doc="restart a dead sim driver (a new sim world)"/>
  <arg name="respawn_delay" default="2.0" doc="wall s between a node's death and its restart"/>
  <arg name="state_publisher" default="state_publisher"/>
  <arg name="rviz" default="false" doc="true: RViz with rviz_config and the task status as a text marker (launch/rviz.launch)"/>
  <arg name="rviz_config" default="$(dirname)/../config/rviz/pickplace.rviz" doc="the RViz configuration of rviz:=true"/>
  <arg name="rviz_args" default="" doc="more arguments of the viewer (launch/rviz.launch)"/>
  <arg name="rviz_viewer" default="rviz" doc="rviz, or rviz_check (RViz reporting its displays' status)"/>

  <include file="$(dirname)/arm.launch">
    <arg name="robot" value="sim"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="robot_config" value="$(arg robot_config)"/>
    <arg name="urdf_file" value="$(arg urdf_file)"/>
    <arg name="driver_config" value="$(arg driver_config)"/>
    <arg name="scene_config" value="pickplace.cell:cell_description"/>
    <arg name="cell_arg" value="$(arg cell_arg)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_driver" value="$(arg respawn_driver)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="state_publisher" value="$(arg state_publisher)"/>
  </include>

  <group ns="$(arg namespace)">
    <!-- After the include: these override the driver config file's defaults. The conveyor's ROS
         side runs in the driver process (the driver's ros_plugins hook). -->
    <rosparam param="sim_driver/ros_plugins">[pickplace.ros.conveyor_ros:conveyor_ros, pickplace.ros.spawn_control:spawn_control]</rosparam>
    <rosparam param="sim_driver/plugin_params" subst_value="true">
      conveyor: {set_speed_service: $(arg conveyor_ns)/set_speed, speed_command_topic: $(arg conveyor_ns)/speed_command,
                 state_topic: $(arg conveyor_ns)/state, truth_topic: $(arg truth_topic),
                 state_rate: $(arg conveyor_state_rate), truth_rate: $(arg truth_rate)}
    </rosparam>
    <param name="sim_driver/plugin_params/spawner/max_objects" value="$(arg max_objects)"/>
    <param name="sim_driver/plugin_params/spawner/interval" value="$(arg spawn_interval)" if="$(eval arg('spawn_interval') != '')"/>
    <param name="sim_driver/urdf_dir" value="$(eval urdf_file.rsplit('/', 1)[0])"/>

    <node name="perception" pkg="pickplace_pkg" type="perception" output="screen"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="image_topic" value="$(arg camera_ns)/image_raw"/>
      <param name="camera_info_topic" value="$(arg camera_ns)/camera_info"/>
      <param name="objects_topic" value="$(arg objects_topic)"/>
      <param name="frame_prefix" value="$(arg perceived_frame_prefix)"/>
      <param name="conveyor_state_topic" value="$(arg conveyor_ns)/state"/>
      <param name="cell_config" value="$(arg cell_config)"/>
      <param name="cell_arg" value="$(arg robot)"/>
      <param name="config" value="$(arg perception_config)"/>
    </node>
  </group>

  <include file="$(dirname)/task_server.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="node_name" value="$(arg task_server_name)"/>
    <arg name="factory" value="pickplace.ros.task_factory:build_pickplace_task_manager"/>
    <arg name="factory_args" value="{scene_config: '$(arg scene_config)', robot: '$(arg robot)', tick_rate_hz: $(arg tick_rate_hz), objects_topic: '$(arg objects_topic)', conveyor_state_topic: '$(arg conveyor_ns)/state', report_topic: '$(arg report_topic)'}"/>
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
