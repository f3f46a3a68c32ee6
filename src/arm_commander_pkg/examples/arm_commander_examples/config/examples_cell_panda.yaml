# The Panda version of examples_cell.yaml (root: its planning frame). The small cell the examples run in (cell description format: arm_commander/cell/loader.py):
# one frame out of both arms' way, with a marker on it, so that the examples can move a cell
# frame (set_cell_frame_pose) and see what hangs on it follow. Used by the in-process core and,
# through scene_config / cell_config, by the commander node and the sim driver.
root: panda_link0
frames:
  - {name: example_mount, pose: [-1.0, -1.0, 0.0, 0, 0, 0]}
objects:
  - {name: example_marker, frame: example_mount, box: [0.05, 0.05, 0.05], pose: [0, 0, 0.025, 0, 0, 0],
     rgba: [0.9, 0.6, 0.1, 1]}
