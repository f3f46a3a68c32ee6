# The two prefixed UR10s of the shared cell, as the arbiter reads an arms list (workspace_arbiter.test).
# Other keys of an entry (prefix, initial positions, ...) are for the sim driver; the arbiter ignores them.
arms:
  - {name: arm1, namespace: /arm1, prefix: arm1_, robot_config: ../../../config/robots/multi/arm1_ur10_camera.yaml}
  - {name: arm2, namespace: /arm2, prefix: arm2_, robot_config: ../../../config/robots/multi/arm2_ur10_camera.yaml}
