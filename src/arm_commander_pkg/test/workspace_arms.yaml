# The arms of workspace_commander.test, as the workspace_arbiter reads an arms list file: arm1 is the
# plain UR10 at the origin (the sim of launch/arm.launch, joint states on /joint_states), arm2 the
# prefixed UR10 at x = 1.5 m facing it (its joint states on <namespace>/joint_states). Other keys of an
# entry (prefix, initial positions, ...) are the sim driver's; the arbiter ignores them.
arms:
  - {name: arm1, joint_states: /joint_states, prefix: "", robot_config: ../../../config/robots/ur10_camera.yaml}
  - {name: arm2, namespace: /arm2, prefix: arm2_, robot_config: ../../../config/robots/multi/arm2_ur10_camera.yaml}
