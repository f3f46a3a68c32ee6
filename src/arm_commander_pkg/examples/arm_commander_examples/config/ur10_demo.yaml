# Where the examples work on the UR10 with the camera end-effector (planning frame: world).
# The layout follows the published examples' demo configs (robot, group, scene: workspace,
# named poses, the_box, the_sphere); `start` and `span` place every example's moves.
robot: ur10
moveit_group_name: manipulator          # the published commander's group; ours: the robot config
robot_config: ur10_camera.yaml          # under the workspace's config/robots/
scene:
  start: [0.70, 0.40, 0.80, 3.14159, 0.0, 0.0]   # xyzrpy: the camera looks down
  span: 0.15                                     # m: how far the examples move from start
  workspace: [-0.20, -0.40, 0.30, 1.30, 1.10, 1.80]  # min_x, min_y, min_z, max_x, max_y, max_z (every moving link)
  named_poses:
    stow: [0.765, -0.036, -1.158, 0.445, -1.305, -1.454]   # from base to wrist_3
    ready: [0.50, -0.30, -1.20, 0.00, -1.57, 0.00]
  the_box:
    dimensions: [0.30, 0.20, 0.02]
    position: [0.75, 0.10, 0.55]
    orientation: [0.0, 0.0, 0.0]
  the_sphere:
    dimensions: 0.05
    position: [0.70, 0.40, 0.80]
