# sim_driver parameters for the Franka Panda with the suction cup (urdf/panda_suction.urdf), loaded
# by launch/pickplace.launch arm:=panda. Only what differs from the defaults (config/sim_driver.yaml,
# arm_commander.sim.config.SimDriverConfig): the joints.
joints:
  names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  # The robot config's "home": forearm forward, cup down, clear of the belt and the bin.
  initial_positions:
    panda_joint1: -0.027385
    panda_joint2: -0.063329
    panda_joint3: 0.248677
    panda_joint4: -1.784581
    panda_joint5: -0.280909
    panda_joint6: 1.590145
    panda_joint7: -0.802518
  # Braking limits of the stop ramps (the URDF has none): the robot config's accelerations.
  acceleration_limits:
    panda_joint1: 10.0
    panda_joint2: 10.0
    panda_joint3: 10.0
    panda_joint4: 10.0
    panda_joint5: 10.0
    panda_joint6: 10.0
    panda_joint7: 10.0
