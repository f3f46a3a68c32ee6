---
# The task scene of the task_trees examples on the Panda, in the published task scene format
# (see task_scene_ur10.yaml). Values: arm_commander_examples/config/panda_demo.yaml.
scenes:
  root:
    named_poses:
      stow: [0.0, -0.785, 0.0, -2.36, 0.0, 1.57, 0.785]
      ready: [0.3, -0.5, 0.0, -2.0, 0.0, 1.6, 0.785]
    positions:
      start: [0.45, 0.00, 0.45]
      left: [null, 0.12, null]
      high: [null, null, 0.57]
    rotations:
      down: [3.14159, 0.0, 0.0]
      turned: [3.14159, 0.0, 0.4]
  area_1:
    link:
      parent_frame: root
      type: box
      model_file: null
      dimensions: [0.24, 0.24, 0.01]
      xyz: [0.45, 0.00, 0.21]
      rpy: [0, 0, 0]
