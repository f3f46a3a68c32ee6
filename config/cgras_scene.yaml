# CGRAS task scene (report sections 2.9 and 5.8): the logical poses of the application and their
# mapping to physical values. Loaded and validated by cgras.scene.CGRASSceneModel.
#
# The tank itself (nominal pose, inner size, wall height, water depth, tile grid, AprilTags) is
# NOT repeated here: it comes from the cell description referenced below, the single source of
# truth shared with planning and the simulator. A change of the tank's position is a change of
# cgras_cell.yaml (tank.nominal_pose); calibration then refines it at run time.
#
# Units: metres and radians. Unless said otherwise, positions and rotations are those of the
# end-effector link (ee_tip: the front face of the camera housing, z = the camera's optical axis)
# expressed in the tank frame (origin at the centre of the tank's inner floor, z up).
cell_config: cgras_cell.yaml     # relative to this file
# Custom frame the application keeps in the commander at the scene's current (nominal, then
# calibrated) tank pose, for /tf and frame-relative queries. The cell's own frame 'tank' stays at
# the nominal pose (it is part of the commander's baseline cell and cannot be moved).
tank_frame: cgras_tank

# Heights of ee_tip above the tank floor. Walls are 0.25 high, water 0.18 deep, the camera
# housing is 0.15 long (r 0.05):
#   hover     0.35: the tip 0.10 above the rim (0.095 above the AprilTag plates); the whole
#                   housing is clear of the walls whatever the x/y inside the tank.
#   submerged 0.10: the lens 0.08 under the surface and 0.10 above the tiles; tilted by delta
#                   the lowest edge of the housing is still 0.083 above the floor.
z_level_poses:
  default: 0.35
  hover: 0.35
  submerged: 0.10

# [roll, pitch, yaw] of ee_tip in the tank frame; null = the current value at use time.
# roll = pi points the camera straight down. alpha: image x along tank x; beta: yawed 180 deg;
# gamma: yawed -90 deg. delta tilts the optical axis 20 deg (roll pi - 0.349) keeping the yaw:
# with yaw 0 the camera then looks obliquely towards tank -y, with yaw pi towards +y.
ee_rotation_poses:
  alpha: [3.14159265, 0.0, 0.0]
  beta: [3.14159265, 0.0, 3.14159265]
  gamma: [3.14159265, 0.0, -1.57079633]
  delta: [2.79252680, 0.0, null]
tilt_rotation: delta             # the oblique angle images are captured at

# The planar middle of the tank (tank frame): where the end-effector changes its rotation at the
# hover level, as far from every wall as it gets.
middle_position: [0.0, 0.0]

# One entry per tile of the cell's grid (tank.tiles in cgras_cell.yaml: 3 x 4, centres at
# x = -0.16, 0, 0.16 and y = -0.24, -0.08, 0.08, 0.24). origin_position is where ee_tip goes (x, y
# in the tank frame) to image the tile: tilted by delta at the submerged level the optical axis
# meets the tile's centre, i.e. the tip sits 0.10 * tan(20 deg) = 0.036 from the centre, on the
# side away from where the camera looks. Tiles on the -y half use alpha (camera looks towards -y,
# the housing leans towards the tank's centre line, away from the near long wall); tiles on the
# +y half use beta for the same reason.
tiles:
  - {tile_x: 0, tile_y: 0, origin_position: [-0.16, -0.2036], ee_rotation: alpha}
  - {tile_x: 0, tile_y: 1, origin_position: [-0.16, -0.0436], ee_rotation: alpha}
  - {tile_x: 0, tile_y: 2, origin_position: [-0.16, 0.0436], ee_rotation: beta}
  - {tile_x: 0, tile_y: 3, origin_position: [-0.16, 0.2036], ee_rotation: beta}
  - {tile_x: 1, tile_y: 0, origin_position: [0.0, -0.2036], ee_rotation: alpha}
  - {tile_x: 1, tile_y: 1, origin_position: [0.0, -0.0436], ee_rotation: alpha}
  - {tile_x: 1, tile_y: 2, origin_position: [0.0, 0.0436], ee_rotation: beta}
  - {tile_x: 1, tile_y: 3, origin_position: [0.0, 0.2036], ee_rotation: beta}
  - {tile_x: 2, tile_y: 0, origin_position: [0.16, -0.2036], ee_rotation: alpha}
  - {tile_x: 2, tile_y: 1, origin_position: [0.16, -0.0436], ee_rotation: alpha}
  - {tile_x: 2, tile_y: 2, origin_position: [0.16, 0.0436], ee_rotation: beta}
  - {tile_x: 2, tile_y: 3, origin_position: [0.16, 0.2036], ee_rotation: beta}

# Joint values (shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3), world frame.
#   home: ee_tip at tank-frame (0, 0, 1.00) with rpy (pi, 0, pi/2), i.e. world (0.75, 0, 1.50),
#         the camera looking straight down with the image's long side along the tank's y. The
#         AprilTags' top faces are 0.745 below the lens; the outermost tag corners (x +-0.32,
#         y +-0.42, plus the few cm / degrees a real tank may be off) then lie within +-0.49 of
#         the 0.577 (vertical, 60 deg) and +-0.61 of the 0.770 (horizontal, 75.2 deg) tangent
#         half-angles of the 640x480 camera; each tag spans about 33 pixels.
#   stow: arm folded up over the pedestal (the driver's start shape) turned -90 deg away from the
#         tank: ee_tip at world (0.16, -0.69, 1.30), clear of the tank and its stand.
named_poses:
  home: [-0.2204, -1.4344, 1.0613, -1.1977, -1.5708, 2.9212]
  stow: [-1.5708, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]

# Regions, as 3-D boxes [xmin, xmax, ymin, ymax, zmin, zmax] of ee_tip in the tank frame.
#   work:  over and in the tank up to a little above the hover level (home is above it).
#   water: the tip inside the water volume.
regions:
  work: [-0.27, 0.27, -0.37, 0.37, -0.05, 0.50]
  water: [-0.25, 0.25, -0.35, 0.35, 0.0, 0.18]

# Tolerances of the condition units.
tolerances:
  z_level: 0.015          # m: "at the hover level" is |z - hover| <= this
  xy: 0.01                # m: "at the tile's x, y"
  angle: 0.035            # rad: "at the rotation"
  joint: 0.02             # rad: "at the named pose" (max over the joints)

# Range-finder collision detection on moves into and in the tank (cgras.behaviours.TankMoveBehaviour).
# A move aborts when the reading d (m along the beam from the lens to the first surface) is
#   d < min_distance + max_cartesian_speed * reaction_time   (the arm keeps closing in until at rest), or,
#   descending, d - remaining descent along the beam < min_distance (the planned end would be too close).
# min_distance: tilted by delta the housing's lowest edge is 0.017 below the lens (0.018 along the
#   beam to a flat surface); 0.05 keeps >= 0.03 of water between the housing and what the beam sees.
#   The submerged level reads about 0.106 over the tiles.
# reaction_time (robot time): range reading period 0.05 + one tree tick (0.02 at 50 Hz, times the
#   real-time factor) + the abort reaching the driver + the 0.5-deceleration stop ramp (< 0.05 at
#   0.1 m/s), with margin: valid up to a real-time factor of about 3 at 50 Hz.
range_finder:
  min_distance: 0.05      # m from the range-finder frame (the lens) to the first surface
  reaction_time: 0.25     # s

# Speed cap of the end-effector tip on moves that end below the rim or move below it (not on the
# way up and out): keeps the stopping allowance of the range check small (0.1 * 0.25 = 0.025 m).
water_motion:
  max_cartesian_speed: 0.1   # m/s

# Speed of every CGRAS move: the GeneralCommander's velocity and acceleration scaling, (0, 1]. The
# commander starts at the robot config's conservative default (0.1, as MoveIt's); CGRAS was built
# and tested at the full joint limits, and sets that here (the water_motion cap still applies).
arm_speed:
  velocity_scaling: 1.0
  acceleration_scaling: 1.0

# Calibration acceptance (cgras.calibration).
calibration:
  min_tags: 3
  max_reprojection_error_px: 2.0
