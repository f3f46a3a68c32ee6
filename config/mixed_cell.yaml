# The mixed cell (issue 14): two applications side by side in one world, each arm on its own.
#   arm2 (urdf/mixed/arm2_ur10_suction.urdf, at the world origin): the conveyor pick-and-place of
#        config/pickplace_cell.yaml, placed for the UR10 with the suction cup;
#   arm1 (urdf/mixed/arm1_ur10_camera.urdf, at (0, 2.4, 0)): CGRAS on the tank of
#        config/mixed_cgras_cell.yaml, whose floor is the whole cell's.
# Read by the cell factory arm_commander.cell.compose:cell_description (the simulator, both
# commanders' planning scenes); relative paths are relative to this file.
parts:
  - cell: pickplace.cell:cell_description
    arg: pickplace_cell.yaml#ur10_suction
    exclude: [floor]
  - cell: cgras.cell:cell_description
    arg: mixed_cgras_cell.yaml
