# The CGRAS side of the mixed cell (config/mixed_cell.yaml, issue 14): the cell of
# config/cgras_cell.yaml (the same tank; a unit test keeps it equal) moved with its arm by
# y = +2.4 m, so that arm1 (urdf/mixed/arm1_ur10_camera.urdf, base at world (0, 2.4, 0)) sees the
# tank exactly as the single arm does, while arm2 does the conveyor pick-and-place around the
# world origin (config/pickplace_cell.yaml, robot ur10_suction). The two arms' reaches (about 1.3 m
# each) stay apart: arm2 works at y <= 0.3, arm1 at y >= 1.6.
# Units: metres and radians; poses are [x, y, z, roll, pitch, yaw] in the `world` frame (floor level).
# As there, the tank's true_offset is applied by the simulator only (calibration has to find it).
frame: world
floor:
  size: [6.0, 7.0, 0.02]          # top surface at z = 0; the floor of the whole mixed cell
robot_pedestals:                  # arm1's base_link sits on top of it (urdf/mixed/arm1_ur10_camera.urdf)
  - {name: arm1, size: [0.30, 0.30, 0.80], xy: [0.0, 2.4]}
tank:
  # Tank frame: centre of the inner floor's top surface, x along the tank's length.
  nominal_pose: [0.75, 2.4, 0.50, 0.0, 0.0, 0.0]
  # True pose = nominal * offset (applied in the tank frame). A few cm and degrees.
  true_offset: [0.03, -0.02, 0.0, 0.0, 0.0, 0.035]
  inner_size: [0.50, 0.70]        # x, y of the water volume
  wall_height: 0.25               # above the tank floor
  wall_thickness: 0.02
  floor_thickness: 0.02
  water_depth: 0.18
  rgba: [0.85, 0.85, 0.88, 1.0]
  water_rgba: [0.2, 0.45, 0.75, 0.35]
  stand:
    height: 0.48                  # floor of the room to underside of the tank
    rgba: [0.35, 0.35, 0.38, 1.0]
  tiles:
    rows: 3                        # along x (tile_x = 0 .. rows-1)
    cols: 4                        # along y (tile_y = 0 .. cols-1)
    pitch: [0.16, 0.16]
    size: 0.14                     # square tile edge
    first_centre: [-0.16, -0.24]   # centre of tile (0, 0) in the tank frame
  apriltags:
    family: tag36h11
    size: 0.06                     # black-square edge length
    plate_size: 0.08               # white plate the tag is printed on (quiet zone)
    plate_thickness: 0.005         # the plate's underside rests on the rim (z = wall_height)
    # id and centre [x, y] in the tank frame, on plates resting on the rim corners (z = wall_height)
    markers:
      - {id: 0, xy: [-0.29, -0.39]}
      - {id: 1, xy: [0.29, -0.39]}
      - {id: 2, xy: [0.29, 0.39]}
      - {id: 3, xy: [-0.29, 0.39]}
