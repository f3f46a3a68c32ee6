# The arms of the two-arm CGRAS cell (launch/cell_multi.launch): loaded as the parameter `robots`
# of the one sim driver (it hosts them all in one PyBullet world with one clock, each with its ROS
# interfaces in its namespace) and as `arms` of the workspace arbiter (each arm an obstacle for
# the other's planning). Paths: $(arg config_dir) is the workspace's config/ (rosparam subst_value).
# Adding an arm: an entry here and one include block of launch/cgras_arm_multi.launch.
#
# Both arms start at their stow pose (config/cgras_scene_arm{1,2}.yaml), turned away from the tank:
# the driver's default start (forearm forward) would put the two cameras over the tank together.
robots:
  - name: arm1
    namespace: /arm1
    robot_description: /arm1/robot_description
    robot_config: $(arg config_dir)/robots/multi/arm1_ur10_camera.yaml
    joint_states: /arm1/joint_states
    prefix: arm1_
    initial_positions: {shoulder_pan_joint: -1.5708, shoulder_lift_joint: -1.5708, elbow_joint: 1.5708,
                        wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
  - name: arm2
    namespace: /arm2
    robot_description: /arm2/robot_description
    robot_config: $(arg config_dir)/robots/multi/arm2_ur10_camera.yaml
    joint_states: /arm2/joint_states
    prefix: arm2_
    initial_positions: {shoulder_pan_joint: -1.5708, shoulder_lift_joint: -1.5708, elbow_joint: 1.5708,
                        wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
