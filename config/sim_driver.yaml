# Parameters of the PyBullet UR10 driver (node sim_driver), loaded into its private namespace by
# launch/sim.launch. Every key is optional; these are the defaults of
# arm_commander.sim.config.SimDriverConfig (a unit test keeps the two equal). Unknown keys are
# errors. Units: s, Hz of simulated time, rad, rad/s, rad/s^2, m.

robot_description_param: robot_description  # param holding the URDF (resolved in the node's ns)
cell_config: ""             # cell description YAML or module:function factory; "" = robot alone
cell_arg: ""                # argument of the cell factory (the application's launch file sets both)
sim_plugins: []             # module:attr sim plug-ins besides those the cell names
ros_plugins: []             # module:attr factories (driver, plug-ins) -> a plug-in's ROS interfaces in this node
plugin_params: {}           # parameters of plug-ins, one key each (e.g. belt: {...}); the driver reads none
urdf_dir: ""                # directory relative mesh paths of the robot description are relative to
fixed_camera_rate: 0.0      # frames/s of the cell's fixed cameras (sim time); 0 = each camera's own rate
texture_dir: ""             # generated textured meshes; "" = <tmp>/arm_commander_cell_meshes
use_true_cell_pose: true    # build frames at pose * true_offset (only the simulator may)
gui: false                  # PyBullet GUI window instead of DIRECT
real_time_factor: 1.0       # 1 = wall clock; > 1 faster than real time; <= 0 as fast as possible
publish_clock: true         # publish /clock when /use_sim_time is true (one driver per master!)
physics_rate: 500.0         # fixed physics step 1/500 s
joint_state_rate: 125.0     # like the CB-series controller; must divide physics_rate
clock_rate: 500.0           # /clock messages per sim second (up to clock_max_wall_rate / clock_rate x real time)
clock_max_wall_rate: 1000.0 # faster: /clock at most this often per wall s, and before every joint state; 0 = no bound
feedback_rate: 25.0         # trajectory action feedback
status_rate: 2.0            # sim/robot_status (deprecated) is also re-published on every change
gravity: [0.0, 0.0, -9.81]

joints:
  names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
  # Arm up over the pedestal, forearm forward, camera looking down; clear of the cell.
  initial_positions:
    shoulder_pan_joint: 0.0
    shoulder_lift_joint: -1.5708
    elbow_joint: 1.5708
    wrist_1_joint: -1.5708
    wrist_2_joint: -1.5708
    wrist_3_joint: 0.0
  # Braking limits of the stop ramps (the URDF has none); within the UR10's rated torques.
  acceleration_limits:
    shoulder_pan_joint: 5.0
    shoulder_lift_joint: 5.0
    elbow_joint: 7.0
    wrist_1_joint: 10.0
    wrist_2_joint: 10.0
    wrist_3_joint: 10.0

control:                    # PyBullet POSITION_CONTROL motors (velocity feed-forward)
  position_gain: 0.3
  velocity_gain: 1.0

tolerances:                 # defaults where a goal's JointTolerance is 0; 0 here = not checked
  start_position: 0.01      # point 0 at time 0 vs the measured position
  path_position: 0.1
  path_velocity: 0.0
  goal_position: 0.005
  goal_velocity: 0.01
  goal_time: 1.0            # used when goal_time_tolerance is 0
  stopped_velocity: 0.001   # all joints below this = at rest (results of stopped goals wait for it)

stop:
  cancel_deceleration_scale: 0.5   # cancel, empty command, path tolerance abort
  hard_deceleration_scale: 1.0     # stop service, e-stop, protective stop
  settle_timeout: 1.0              # after the ramp, wait at most this long for rest

watchdog:                   # orphaned trajectories (wall clock): a goal whose owner node is gone
  enabled: true             #   is stopped with the cancel ramp and ABORTED with the reason
  rate: 10.0                # owner probes per wall second (node API ping, status connection)
  probe_timeout: 0.5        # one probe [wall s]; a timeout is doubt, not death
  unresponsive_timeout: 3.0 # an owner that does not answer this long counts as gone [wall s]

safety:
  check_self_collision: true
  contact_distance: 0.0     # contacts at or below this distance count (negative = penetration)
  allowed_contacts: []      # extra [link_or_body, link_or_body] pairs never checked
  reset_depth_margin: 0.002 # after reset, a still-touching pair may get this much deeper

range_finder:
  frame: range_finder_frame # beam along its x axis
  rate: 20.0
  min_range: 0.02
  max_range: 2.0
  field_of_view: 0.01

camera:
  frame: camera_optical_frame
  width: 640
  height: 480
  vertical_fov_deg: 60.0
  near: 0.01
  far: 5.0

robot_controller:           # the UR controller the sim imitates
  start_program_running: true     # false: play (dashboard) before a trajectory is accepted
  speed_slider: 1.0               # 0.01 .. 1.0; trajectory time runs at slider x safety scaling
  unlock_delay: 0.0               # s after a protective stop before unlock works (real controller: 5)
  velocity_command_timeout: 0.1   # a velocity command older than this (sim s, and wall s when running) brakes to zero; 0: never
  speed_scaling_rate: 125.0       # speed_scaling_factor messages per sim second
  io_rate: 10.0                   # io_states messages per sim second (and on every change)

topics:                     # relative names resolve in the node's namespace; defaults = ur_robot_driver's
  joint_states: joint_states
  trajectory_controller: scaled_pos_joint_traj_controller
  trajectory_action: scaled_pos_joint_traj_controller/follow_joint_trajectory   # control_msgs
  velocity_controller: joint_group_vel_controller
  velocity_command: joint_group_vel_controller/command    # std_msgs/Float64MultiArray
  controller_manager: controller_manager                  # switch_controller, list_controllers
  speed_scaling: speed_scaling_factor                     # std_msgs/Float64
  hardware_interface: ur_hardware_interface               # robot_mode, safety_mode, robot_program_running,
                                                          # set_speed_slider, set_io, io_states
  dashboard: ur_hardware_interface/dashboard              # play, stop, pause, unlock_protective_stop, ...
  # sim-only
  range: sim/range_finder
  image: sim/camera/image_raw
  camera_info: sim/camera/camera_info
  capture_service: sim/camera/capture
  fixed_camera_image: "{camera}/image_raw"                # the cell's fixed cameras ({camera}: its name)
  fixed_camera_info: "{camera}/camera_info"
  estop: sim/estop                                        # std_msgs/Bool
  protective_stop_service: sim/trigger_protective_stop    # std_srvs/Trigger
  digital_input_service: sim/set_digital_input            # ur_msgs/SetIO (fun 1, pin, state)
  # the earlier private interfaces, sim-only and deprecated (the commander uses none); "" disables each
  legacy_trajectory_action: sim/follow_joint_trajectory   # arm_commander_pkg/FollowJointTrajectory
  command: sim/command
  command_status: sim/command_status
  robot_status: sim/robot_status                          # arm_commander_pkg/RobotStatus
  stop_service: sim/stop
  reset_service: sim/reset
