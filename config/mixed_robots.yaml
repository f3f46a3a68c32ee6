# The arms of the mixed cell (launch/cell_mixed.launch, config/mixed_cell.yaml): the parameter
# `robots` of the one sim driver (one PyBullet world, one clock; entries:
# arm_commander.sim.ros.multi_driver_node). arm1 is the camera UR10 over the CGRAS tank at
# (0, 2.4), starting at its stow pose (config/mixed_cgras_scene.yaml); arm2 the suction UR10 at the
# conveyor (the world origin), starting as the single pick-and-place arm does (config/sim_driver.yaml).
# The cell's plug-ins: the belt and the water run once for the world, the suction cup on arm2's
# I/O only (arm_commander.sim.suction is a robot plug-in).
robots:
  - name: arm1
    namespace: /arm1
    robot_description: /arm1/robot_description
    prefix: arm1_
    initial_positions: {shoulder_pan_joint: -1.5708, shoulder_lift_joint: -1.5708, elbow_joint: 1.5708,
                        wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
  - name: arm2
    namespace: /arm2
    robot_description: /arm2/robot_description
    prefix: arm2_
