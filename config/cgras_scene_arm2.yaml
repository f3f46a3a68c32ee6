# CGRAS task scene of arm2 in the two-arm cell (config/cgras_cell_multi.yaml, launch/cell_multi.launch):
# config/cgras_scene.yaml with these top-level keys replaced. arm2's base is arm1's turned by pi
# about the tank's vertical axis (x = 0.75), and so is the tank's tile table of config/cgras_scene.yaml
# (tile (x, y) at origin o with alpha <-> tile (2-x, 3-y) at -o with beta): arm2 uses the same
# tile entries, rotations and joint values as arm1 does for the mirrored tiles.
base_scene: cgras_scene.yaml
cell_config: cgras_cell_multi.yaml
camera_frame: arm2_camera_optical_frame

# arm2 (at x = 1.5) works the far half: row tile_x = 2 and the +y half of the middle row, in this
# order (cgras.ros.mission_multi.MISSION_OF: after arm1's share, from its home).
capture_tiles: [[2, 2], [1, 3], [2, 3], [1, 2], [2, 1], [2, 0]]

middle_position: [0.12, 0.0]

# home: arm1's joint values, i.e. ee_tip at tank-frame (0.18, 0, 1.10), rpy (pi, 0, pi) (beta: the
#       rotation of arm2's first tile and of its first after home), world (0.93, 0, 1.60). stow: arm1's joint values, ee_tip at
#       world (1.34, 0.69, 1.30).
named_poses:
  home: [-0.2917, -1.6589, 1.0963, -1.0082, -1.5708, -1.8625]
  stow: [-1.5708, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
