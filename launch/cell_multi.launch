<?xml version="1.0"?>
<!--
  The two-arm CGRAS cell (issue 14): two UR10s with cameras facing each other across one tank
  (config/cgras_cell_multi.yaml), sharing its tile grid (config/cgras_scene_arm{1,2}.yaml).

    roslaunch launch/cell_multi.launch                               # headless, sim time
    roslaunch launch/cell_multi.launch gui:=true real_time_factor:=1.0
    rosrun task_trees_pkg task_client __ns:=/arm1 CalibrateTask       # or the action /arm1/task
    rosrun task_trees_pkg task_client __ns:=/arm2 CaptureAllTask
    python -m cgras.ros.mission_multi                                 # the whole demo (make demo-multi)

  One sim driver process hosts every arm of arms_file (one PyBullet world, one /clock; contact
  between the arms is a protective stop of both), each with ur_robot_driver's interfaces in its
  namespace (/arm1/joint_states, /arm1/scaled_pos_joint_traj_controller/follow_joint_trajectory,
  /arm1/ur_hardware_interface/..., /arm1/sim/camera/capture, ...). The workspace arbiter
  (/workspace_arbiter): each commander plans around the other arms' current
  spheres and reserved sweeps, and a move that would cross another arm's waits (bounded) for it;
  its arms (name, robot config, joint states) are listed below.
  Each arm (launch/cgras_arm_multi.launch): state publisher, commander (/arm1/commander, frames it
  broadcasts prefixed: arm1_cgras_tank), task server (/arm1/task). Adding an arm: an entry in
  arms_file and in the arbiter's arms, its prefixed URDF and robot config (python -m arm_commander.planning.robot_prefix),
  its scene and one include block below.
-->
<launch>
  <arg name="config_dir" default="$(dirname)/../config"/>
  <arg name="arms_file" default="$(arg config_dir)/cell_multi.yaml" doc="the arms the sim driver hosts (its robots parameter)"/>
  <arg name="cell_config" default="$(arg config_dir)/cgras_cell_multi.yaml"/>
  <arg name="driver_config" default="$(arg config_dir)/sim_driver.yaml" doc="sim_driver parameters every robot shares (its prefix applied)"/>
  <arg name="use_sim_time" default="true"/>
  <arg name="real_time_factor" default="1.0" doc="1 = wall clock, > 1 faster, &lt;= 0 as fast as possible"/>
  <arg name="gui" default="false"/>
  <arg name="output_dir" default="$(optenv ROS_HOME /tmp)/cgras_multi" doc="OUTPUT_DIR/ARM/images, OUTPUT_DIR/ARM/tree"/>
  <arg name="tick_rate_hz" default="50.0"/>
  <arg name="arbiter" default="true" doc="false: no workspace arbiter, no shared-workspace planning (the arms may collide)"/>
  <arg name="shared_workspace" default="$(eval '/workspace_arbiter' if arg('arbiter') else '')" doc="the arbiter's name"/>
  <arg name="padding" default="0.03" doc="the arbiter's least gap between the arms' sphere models [m] (its default 0.05 holds the arms apart over the small tank: an arm in the middle row leans its wrist towards the other)"/>
  <arg name="planning_inflation" default="0.01" doc="the arbiter's growth of the other arms' spheres in each plan [m]"/>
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
    <param name="cell_config" value="cgras.cell:cell_description"/>
    <param name="cell_arg" value="$(arg cell_config)"/>
  </node>
  <node if="$(eval shared_workspace != '')" name="$(eval shared_workspace.strip('/'))" pkg="arm_commander_pkg"
        type="workspace_arbiter" output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
    <param name="padding" value="$(arg padding)"/>
    <param name="planning_inflation" value="$(arg planning_inflation)"/>
    <rosparam param="arms" subst_value="true">
      - {name: arm1, robot_config: $(arg config_dir)/robots/multi/arm1_ur10_camera.yaml, joint_states: /arm1/joint_states}
      - {name: arm2, robot_config: $(arg config_dir)/robots/multi/arm2_ur10_camera.yaml, joint_states: /arm2/joint_states}
    </rosparam>
  </node>

  <include file="$(dirname)/cgras_arm_multi.launch">
    <arg name="arm" value="arm1"/>
    <arg name="config_dir" value="$(arg config_dir)"/>
    <arg name="cell_config" value="$(arg cell_config)"/>
    <arg name="shared_workspace" value="$(arg shared_workspace)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="tick_rate_hz" value="$(arg tick_rate_hz)"/>
    <arg name="task_server" value="$(arg task_servers)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>
  <include file="$(dirname)/cgras_arm_multi.launch">
    <arg name="arm" value="arm2"/>
    <arg name="config_dir" value="$(arg config_dir)"/>
    <arg name="cell_config" value="$(arg cell_config)"/>
    <arg name="shared_workspace" value="$(arg shared_workspace)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="tick_rate_hz" value="$(arg tick_rate_hz)"/>
    <arg name="task_server" value="$(arg task_servers)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
  </include>
</launch>
