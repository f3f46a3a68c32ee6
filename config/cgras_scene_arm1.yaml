# CGRAS task scene of arm1 in the two-arm cell (config/cgras_cell_multi.yaml, launch/cell_multi.launch):
# config/cgras_scene.yaml with these top-level keys replaced. Positions and rotations are still
# those of ee_tip in the tank frame; joint values are arm1's (arm1_shoulder_pan_joint, ...).
base_scene: cgras_scene.yaml
cell_config: cgras_cell_multi.yaml
camera_frame: arm1_camera_optical_frame

# The grid is split between the arms along the tank's x (arm1 at x = 0 works the near half): row
# tile_x = 0 and the -y half of the middle row, in this order. The two-arm mission
# (cgras.ros.mission_multi.MISSION_OF) lets the arms take turns in the tank (it says why).
capture_tiles: [[0, 1], [0, 0], [1, 0], [1, 1], [0, 2], [0, 3]]

# Where the rotation changes at the hover level: on arm1's half, clear of arm2's.
middle_position: [-0.12, 0.0]

# home: ee_tip at tank-frame (-0.18, 0, 1.10) with rpy (pi, 0, 0) (alpha), world (0.57, 0, 1.60):
#       the camera looks straight down with the image's long side along the tank's x; 0.845 above
#       the AprilTags all four tags and the few cm / degrees the tank may be off lie within the
#       image (x: 0.55 of the 0.65 half-width, y: 0.45 of the 0.49 half-height) at ~29 px per
#       tag. The single arm's home (over the centre) is where arm2's would be too: off-centre
#       homes let both calibrate at once, 0.36 apart. Its rotation is that of the arm's first
#       tiles (alpha): the move from home to the first tile then needs no half turn of wrist_3,
#       which the planner's nearest-goal rule (largest joint change) would trade for another arm
#       configuration far over the tank.
# stow: as the single arm's (turned -90 deg away from the tank).
named_poses:
  home: [-0.2917, -1.6589, 1.0963, -1.0082, -1.5708, -1.8625]
  stow: [-1.5708, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
