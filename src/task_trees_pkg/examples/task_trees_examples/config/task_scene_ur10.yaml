---
# The task scene of the task_trees examples on the UR10, in the published task scene format
# (scenes -> root -> named_poses / positions / rotations; a sub-scene with a link is a box that
# is also a reference frame). Values: the demo site of arm_commander_examples/config/ur10_demo.yaml.
scenes:
  root:
    named_poses:
      stow: [0.765, -0.036, -1.158, 0.445, -1.305, -1.454]   # from base to wrist_3
      ready: [0.50, -0.30, -1.20, 0.00, -1.57, 0.00]
    positions:
      start: [0.70, 0.40, 0.80]
      left: [null, 0.55, null]          # null: the current value at use time
      high: [null, null, 0.95]
    rotations:
      down: [3.14159, 0.0, 0.0]
      turned: [3.14159, 0.0, 0.4]
  area_1:
    link:
      parent_frame: root
      type: box
      model_file: null
      dimensions: [0.30, 0.30, 0.01]
      xyz: [0.70, 0.40, 0.50]
      rpy: [0, 0, 0]
