<?xml version="1.0"?>
<!--
  The mixed cell (issue 14): two applications side by side in one world, on one master.
  arm1, the camera UR10 at (0, 2.4), does CGRAS on its tank; arm2, the suction UR10 at the world
  origin, does the conveyor pick-and-place (config/mixed_cell.yaml composes the two cells).

    roslaunch launch/cell_mixed.launch                                # headless, sim time
    roslaunch launch/cell_mixed.launch gui:=true real_time_factor:=1.0
    rosrun task_trees_pkg task_client __ns:=/arm1 CalibrateTask       # or the action /arm1/task
    rosservice call /conveyor/set_speed 0.1
    rosrun task_trees_pkg task_client __ns:=/arm2 PickAllTask '{"count": 4}'
    python -m mixed_cell.ros.mission                                  # the whole demo (make demo-mixed)

  One sim driver process hosts both arms (arms_file; one PyBullet world, one /clock), each with
  ur_robot_driver's interfaces in its namespace (/arm1/..., /arm2/...), and the cell's: the
  conveyor (/conveyor/set_speed, /conveyor/state, /sim/object_truth; its spawner after
  max_objects / spawn_interval) and the overhead camera (/overhead_camera/image_raw). The belt
  and the water run once for the world; the suction cup is arm2's, on arm2's I/O.

  The workspace arbiter (/workspace_arbiter) holds both arms: each commander plans around the
  other arm's spheres and reservations and reserves each of its planned motions; arm2's tracking
  sessions (velocity-streamed) reserve a zone that moves with the arm. The layout keeps arm2's
  reach (the belt and the bin, y < 0.3 m) apart from arm1's (y > 1.6 m), so neither waits.
-->
<launch>
  <arg name="config_dir" default="$(dirname)/../config"/>
  <arg name="arms_file" default="$(arg config_dir)/mixed_robots.yaml" doc="the arms the sim driver hosts (its robots parameter)"/>
  <arg name="cell_file" default="$(arg config_dir)/mixed_cell.yaml" doc="the composed cell (sim and both planning scenes)"/>
  <arg name="cgras_cell" default="$(arg config_dir)/mixed_cgras_cell.yaml" doc="the CGRAS side of it (arm1's scene and calibration read it)"/>
  <arg name="driver_config" default="$(arg config_dir)/sim_driver.yaml" doc="sim_driver parameters both robots share (each one's prefix applied)"/>
  <arg name="use_sim_time" default="true"/>
  <arg name="real_time_factor" default="1.0" doc="1 = wall clock, > 1 faster, &lt;= 0 as fast as possible"/>
  <arg name="gui" default="false"/>
  <arg name="output_dir" default="$(optenv ROS_HOME /tmp)/cell_mixed" doc="OUTPUT_DIR/ARM/images, OUTPUT_DIR/ARM/tree"/>
  <arg name="tick_rate_hz" default="50.0"/>
  <arg name="arbiter" default="true" doc="false: no workspace arbiter"/>
  <arg name="shared_workspace" default="$(eval '/workspace_arbiter' if arg('arbiter') else '')" doc="the arbiter's name"/>
  <arg name="padding" default="0.05" doc="the arbiter's least gap between the arms' sphere models [m]"/>
  <arg name="planning_inflation" default="0.04" doc="the arbiter's growth of the other arms' spheres in each plan [m]"/>
  <arg name="conveyor_ns" default="conveyor" doc="the conveyor's services and topics, in the driver's namespace"/>
  <arg name="truth_topic" default="sim/object_truth"/>
  <arg name="spawn_interval" default="" doc="s of belt running time between spawned objects; empty: the cell's timed spawner"/>
  <arg name="max_objects" default="0" doc="spawning stops after this many objects; 0: the cell's limit"/>
  <arg name="task_servers" default="true" doc="false: no task servers (commanders only, for tests)"/>
  <arg name="respawn" default="true"/>
  <arg name="respawn_driver" default="$(arg respawn)"/>
  <arg name="respawn_delay" default="2.0"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <node name="sim_driver" pkg="arm_commander_pkg" type="sim_driver" output="screen"
        respawn="$(arg respawn_driver)" respawn_delay="$(arg respawn_delay)">
    <rosparam command="load" file="$(arg driver_config)"/>
    <rosparam command="load" file="$(arg arms_file)"/>
    <param name="gui" value="$(arg gui)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="cell_config" value="arm_commander.cell.compose:cell_description"/>
    <param name="cell_arg" value="$(arg cell_file)"/>
    <!-- The conveyor's ROS side, once for the world (the node's ros_plugins run with its first robot). -->
    <rosparam param="ros_plugins">[pickplace.ros.conveyor_ros:conveyor_ros, pickplace.ros.spawn_control:spawn_control]</rosparam>
    <rosparam param="plugin_params" subst_value="true">
      conveyor: {set_speed_service: $(arg conveyor_ns)/set_speed, speed_command_topic: $(arg conveyor_ns)/speed_command,
                 state_topic: $(arg conveyor_ns)/state, truth_topic: $(arg truth_topic)}
    </rosparam>
    <param name="plugin_params/spawner/max_objects" value="$(arg max_objects)"/>
    <param name="plugin_params/spawner/interval" value="$(arg spawn_interval)" if="$(eval arg('spawn_interval') != '')"/>
  </node>
  <node if="$(eval shared_workspace != '')" name="$(eval shared_workspace.strip('/'))" pkg="arm_commander_pkg"
        type="workspace_arbiter" output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
    <param name="padding" value="$(arg padding)"/>
    <param name="planning_inflation" value="$(arg planning_inflation)"/>
    <rosparam param="arms" subst_value="true">
      - {name: arm1, robot_config: $(arg config_dir)/robots/mixed/arm1_ur10_camera.yaml, joint_states: /arm1/joint_states}
      - {name: arm2, robot_config: $(arg config_dir)/robots/mixed/arm2_ur10_suction.yaml, joint_states: /arm2/joint_states}
    </rosparam>
  </node>

  <include file="$(dirname)/cgras_arm_multi.launch">
    <arg name="arm" value="arm1"/>
    <arg name="config_dir" value="$(arg config_dir)"/>
    <arg name="urdf_file" value="$(dirname)/../urdf/mixed/arm1_ur10_camera.urdf"/>
    <arg name="robot_config" value="$(arg config_dir)/robots/mixed/arm1_ur10_camera.yaml"/>
    <arg name="scene_config" value="$(arg config_dir)/mixed_cgras_scene.yaml"/>
    <arg name="cell_config" value="$(arg cgras_cell)"/>
    <arg name="cell_factory" value="arm_commander.cell.compose:cell_description"/>
    <arg name="cell_arg" value="$(arg cell_file)"/>
    <arg name="shared_workspace" value="$(arg shared_workspace)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="tick_rate_hz" value="$(arg tick_rate_hz)"/>
    <arg name="task_server" value="$(arg task_servers)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>
  <include file="$(dirname)/pickplace_arm_multi.launch">
    <arg name="arm" value="arm2"/>
    <arg name="config_dir" value="$(arg config_dir)"/>
    <arg name="cell_factory" value="arm_commander.cell.compose:cell_description"/>
    <arg name="cell_arg" value="$(arg cell_file)"/>
    <arg name="conveyor_ns" value="/$(arg conveyor_ns)"/>
    <arg name="shared_workspace" value="$(arg shared_workspace)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="tick_rate_hz" value="$(arg tick_rate_hz)"/>
    <arg name="task_server" value="$(arg task_servers)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>
</launch>
