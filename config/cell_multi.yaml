# The arms of the two-arm CGRAS cell (launch/cell_multi.launch): the parameter `robots` of the one
# sim driver (it hosts them all in one PyBullet world with one clock, each with its ROS interfaces
# in its namespace; entries: arm_commander.sim.ros.multi_driver_node). The workspace arbiter's arms
# are in launch/cell_multi.launch. Adding an arm: an entry here, one in the arbiter's list and one
# include block of launch/cgras_arm_multi.launch.
#
# Both arms start at their stow pose (config/cgras_scene_arm{1,2}.yaml), turned away from the tank:
# the driver's default start (forearm forward) would put the two cameras over the tank together.
robots:
  - name: arm1
    namespace: /arm1
    robot_description: /arm1/robot_description
    prefix: arm1_
    initial_positions: {shoulder_pan_joint: -1.5708, shoulder_lift_joint: -1.5708, elbow_joint: 1.5708,
                        wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
  - name: arm2
    namespace: /arm2
    robot_description: /arm2/robot_description
    prefix: arm2_
    initial_positions: {shoulder_pan_joint: -1.5708, shoulder_lift_joint: -1.5708, elbow_joint: 1.5708,
                        wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
