# The pick-and-place cell (everything but the robot, which is urdf/ur10_suction.urdf or
# urdf/panda_suction.urdf). Units: metres, radians, seconds. The world frame is the robot's base
# frame (floor level for the UR10 on its pedestal); poses are [x, y, z, roll, pitch, yaw].
# Read by pickplace.cell:cell_description, which the simulator, the commander's planning scene
# and the URDF writer build from (pickplace/cell_model.py documents every key).
frame: world

# Where the cell stands relative to the robot's base, per robot config name (the cell factory's
# argument picks one; default_robot otherwise). The belt runs along world x at belt_y, its top
# surface at belt_top_z; the bin's centre is at bin_xy with its rim at bin_rim_z.
default_robot: ur10_suction
robots:
  ur10_suction:          # reach ~1.3 m from the shoulder: x in about [-0.8, 0.8] along the belt
    floor_z: 0.0
    belt_y: -0.75
    belt_top_z: 0.55
    bin_xy: [0.62, 0.0]
    bin_rim_z: 0.45
    pedestal: null       # the URDF has the UR10's pedestal
  panda_suction:         # reach ~0.85 m: x in about [-0.55, 0.55] along the belt
    floor_z: -0.60
    belt_y: -0.45
    belt_top_z: 0.02
    bin_xy: [0.40, 0.22]
    bin_rim_z: -0.08
    pedestal: [0.25, 0.25]   # footprint of the column the Panda stands on (floor to its base)

floor:
  size: [5.0, 4.0, 0.02]
  rgba: [0.55, 0.55, 0.57, 1.0]

belt:
  x_start: -1.70         # upstream end (objects travel +x)
  length: 2.70
  width: 0.40
  thickness: 0.04        # the belt slab; a stand fills the space down to the floor
  rgba: [0.12, 0.12, 0.13, 1.0]     # dark: the camera segments objects against it
  stand_rgba: [0.35, 0.35, 0.38, 1.0]
  speed: 0.1             # m/s at start
  max_speed: 0.3
  friction: 0.8          # belt-object friction coefficient (drives the objects)

reject_area:             # a low tray past the belt's end that fallen objects land in
  length: 0.60
  width: 0.70
  height: 0.06
  rgba: [0.6, 0.25, 0.2, 1.0]

bin:                     # the dispose bin: open box, rim at the robot's bin_rim_z
  size: [0.40, 0.40]
  depth: 0.20
  wall: 0.02
  rgba: [0.2, 0.45, 0.25, 1.0]

camera:                  # overhead, upstream of the arm, looking straight down at the belt
  name: overhead_camera
  x: -1.20               # along the belt (world x)
  height: 1.00           # above the belt's top
  width: 480             # image x along the belt (TinyRenderer: render time grows with the pixels)
  height_px: 360
  vertical_fov_deg: 50.0
  rate: 10.0

spawn:
  interval: 4.0          # s of sim time between objects (0: spawn only on request)
  seed: 1
  x_offset: 0.10         # from the belt's upstream end
  lateral_range: 0.10    # uniform offset across the belt, +-
  yaw_range: 3.14159     # uniform yaw, +-
  max_objects: 0         # 0: no limit
  kinds:
    - {shape: box, size: [0.08, 0.06, 0.05], mass: 0.15}
    - {shape: box, size: [0.10, 0.07, 0.04], mass: 0.2}
    - {shape: cylinder, size: [0.07, 0.07, 0.06], mass: 0.15}
  colours:
    red: [0.85, 0.15, 0.12, 1.0]
    yellow: [0.95, 0.8, 0.1, 1.0]
    blue: [0.15, 0.35, 0.9, 1.0]

suction:                 # arm_commander.sim.suction (pins as in the robot configs' end_effector_commands)
  cup_link: suction_cup
  tool_frame: suction_tip
  vacuum_output: 0
  sensor_input: 0
  max_gap: 0.005
  max_tilt_deg: 10.0
  failure_probability: 0.0
  seed: 0
