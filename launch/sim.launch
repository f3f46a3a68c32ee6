<?xml version="1.0"?>
<!--
  The simulated arm in its cell: the PyBullet UR10 driver and a robot state publisher (ours,
  arm_commander_pkg/state_publisher, or state_publisher:=robot_state_publisher for the C++ one).

    roslaunch launch/sim.launch                                   # headless, wall clock
    roslaunch launch/sim.launch gui:=true real_time_factor:=2.0 use_sim_time:=true
    roslaunch launch/sim.launch namespace:=arm1 use_sim_time:=false
    roslaunch launch/sim.launch cell_config:=cgras.cell:cell_description cell_arg:=$PWD/config/cgras_cell.yaml

  With use_sim_time the driver is the clock source (it publishes /clock); only one driver per
  master may do so. Topics, services and the action live in the group namespace, with
  ur_robot_driver's names (sim-only ones under sim/).

  Supervision: no node is required="true" (one node's death does not end the launch). With
  respawn:=true (the default) roslaunch restarts a dead node after respawn_delay s:
  robot_state_publisher keeps no state; a respawned sim driver starts a NEW simulated world: the
  arm is back at its initial positions (config/sim_driver.yaml), a trajectory it was running is
  gone (nothing resumes), a protective stop and moved cell frames are forgotten, and the sim
  clock starts again from 0 (the other nodes see /clock jump backwards and treat it as a robot
  restart). respawn_driver:=false leaves a dead driver dead (e.g. to inspect what killed it).
-->
<launch>
  <arg name="gui" default="false" doc="PyBullet GUI window instead of headless DIRECT mode"/>
  <arg name="real_time_factor" default="1.0" doc="1 = wall clock, > 1 faster, &lt;= 0 as fast as possible"/>
  <arg name="use_sim_time" default="true" doc="the driver publishes /clock and every node follows it"/>
  <arg name="namespace" default="/" doc="group namespace of the driver and robot_state_publisher"/>
  <arg name="urdf_file" default="$(dirname)/../urdf/ur10_camera.urdf"/>
  <arg name="cell_config" default="" doc="cell description YAML or module:function factory; empty: robot alone"/>
  <arg name="cell_arg" default="" doc="argument of the cell factory (e.g. the application's cell file)"/>
  <arg name="driver_config" default="$(dirname)/../config/sim_driver.yaml" doc="sim_driver parameters"/>
  <arg name="texture_dir" default="" doc="where generated textures go; empty: a temporary directory"/>
  <arg name="tf_publish_frequency" default="50.0"/>
  <arg name="state_publisher" default="state_publisher"
       doc="state_publisher: ours (Python, loopback when ROS_IP is); robot_state_publisher: the C++ one of robot_state_publisher (its XML-RPC port listens on 0.0.0.0 whatever ROS_IP says)"/>
  <arg name="start_program_running" default="true" doc="false: the robot program must be played (dashboard/play) first, as on a real UR"/>
  <arg name="speed_slider" default="1.0" doc="initial speed slider fraction (0.01 .. 1.0)"/>
  <arg name="unlock_delay" default="0.0" doc="s after a protective stop before unlock_protective_stop works (a real UR: 5)"/>
  <arg name="respawn" default="true" doc="restart a dead node (robot_state_publisher; the driver: see respawn_driver)"/>
  <arg name="respawn_driver" default="$(arg respawn)" doc="restart a dead sim driver: a new sim world, arm at its initial positions, clock from 0"/>
  <arg name="respawn_delay" default="2.0" doc="wall s between a node's death and its restart"/>
  <arg name="driver_launch_prefix" default="" doc="roslaunch launch-prefix of the sim driver (e.g. 'python3 -m cProfile -o /tmp/sim_driver.prof' or 'py-spy record -o /tmp/sim_driver.svg --')"/>

  <param name="launch_checks/state_publisher" command="$(find arm_commander_pkg)/nodes/launch_check choice state_publisher $(arg state_publisher) state_publisher robot_state_publisher"/>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <group ns="$(arg namespace)">
    <param name="robot_description" textfile="$(arg urdf_file)"/>

    <node name="sim_driver" pkg="arm_commander_pkg" type="sim_driver" output="screen"
          respawn="$(arg respawn_driver)" respawn_delay="$(arg respawn_delay)" launch-prefix="$(arg driver_launch_prefix)">
      <rosparam command="load" file="$(arg driver_config)"/>
      <!-- launch arguments override the config file -->
      <param name="gui" value="$(arg gui)"/>
      <param name="real_time_factor" value="$(arg real_time_factor)"/>
      <param name="cell_config" value="$(arg cell_config)"/>
      <param name="cell_arg" value="$(arg cell_arg)"/>
      <param name="texture_dir" value="$(arg texture_dir)"/>
      <param name="robot_controller/start_program_running" value="$(arg start_program_running)"/>
      <param name="robot_controller/speed_slider" value="$(arg speed_slider)"/>
      <param name="robot_controller/unlock_delay" value="$(arg unlock_delay)"/>
    </node>

    <node name="robot_state_publisher" pkg="$(eval 'robot_state_publisher' if arg('state_publisher') == 'robot_state_publisher' else 'arm_commander_pkg')"
          type="$(arg state_publisher)" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="publish_frequency" value="$(arg tf_publish_frequency)"/>
    </node>
  </group>
</launch>
