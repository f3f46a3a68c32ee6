# The pick-and-place task scene (pickplace.scene.PickPlaceScene). Units: metres, radians, seconds
# (robot time). Poses are [x, y, z, roll, pitch, yaw] of the suction tip (the commander's
# end-effector link, z out of the cup), in the world frame unless said otherwise.
# The cell is config/pickplace_cell.yaml: the belt runs along world x (objects move +x); per robot
# its y and height differ, so the poses below are given per robot under `robots:`.

# Above the belt, upstream of the pick region: where the arm waits for the next object.
ready_pose: [-0.15, -0.55, 0.85, 3.14159, 0.0, 0.0]
# The cup over the dispose bin (config/pickplace_cell.yaml robots.<robot>.bin_xy).
dispose_pose: [0.62, 0.0, 0.75, 3.14159, 0.0, 0.0]
# The tip in an object's frame (origin at the centre of its top face, z up, x along its long side).
hunting_offset: [0.0, 0.0, 0.08, 3.14159, 0.0, 0.0]     # above it while hunting and following
grasp_offset: [0.0, 0.0, 0.002, 3.14159, 0.0, 0.0]      # 2 mm over the top face: within the cup's gap
lift_offset: [0.0, 0.0, 0.07, 3.14159, 0.0, 0.0]        # raised with it, still following, once held
safe_height: 0.70        # tip below this (world z): the arm rises first before any planned move
pose_tolerance: 0.02     # m: "at the ready pose", "over the bin"

belt:
  direction: [1.0, 0.0, 0.0]
  end: 1.0               # x of the belt's far end (x_start + length)
  frame: world

# Where the cup can meet objects on the belt: [xmin, xmax, ymin, ymax] (world). The UR10 reaches
# (cup down, IK) x in about [-1.05, 1.05] along the belt; downstream with a margin for the follow
# and lift; upstream it starts past the camera's view (x > -0.75): an arm hunting an object inside
# the view hides it from the camera, and on the ROS side its frame then goes stale.
pick_region: [-0.70, 0.85, -0.92, -0.58]
# Where the overhead camera sees the belt (camera at x = -1.2, 1 m above the belt).
perception_region: [-1.75, -0.75, -0.95, -0.55]

timing:
  # Measured on the UR10 at 0.2 m/s: hunt -> converged 1.5 s, converged -> lifted 1.8 s; lifted
  # -> over the bin 2.0 s, release 0.3 s, bin -> ready 1.7 s (a whole cycle ~7.5 s).
  approach_time: 1.5     # start of the hunt (at the ready pose) -> converged above the object
  pick_time: 2.0         # converged -> lifted (one grasp attempt; retries need more)
  entry_lead: 0.5        # the hunt starts this long before the object enters the pick region
  follow_settle: 0.2
  converge_timeout: 8.0
  grasp_timeout: 1.0
  release_timeout: 1.5
  lost_after: 0.6
  wait_for_objects: 60.0

tracking:
  position_tolerance: 0.008   # converged (hunting, descending): the cup's gap is 5 mm
  follow_tolerance: 0.015     # following: the cup over the object's top face (60 mm wide and more)
  orientation_tolerance: 0.05
  stale_after: 2.5       # s of robot time without a frame update: the commander takes the object for gone
  max_target_speed: 0.32 # m/s: the fastest object the tree asks the arm to follow
  frame_prefix: object_

grasp:
  max_attempts: 3
  attach_held: true
  keep_tool_yaw: true    # a suction cup needs no particular yaw: the wrist keeps the ready pose's

end_effector:
  command: suction
  "on": "on"
  "off": "off"
  held_sensor: held
  touch_links: [suction_cup]

arm_speed:
  velocity_scaling: 1.0
  acceleration_scaling: 1.0

robots:
  ur10_suction: {}
  arm2_ur10_suction:     # arm2 of the mixed cell (config/mixed_cell.yaml): ur10_suction with the prefix arm2_
    end_effector: {touch_links: [arm2_suction_cup]}
  panda_suction:         # belt at y = -0.45, its top at z = 0.02; bin at [0.40, 0.22]
    ready_pose: [-0.15, -0.40, 0.30, 3.14159, 0.0, 0.0]
    # The ready pose's IK solution away from joint limits (panda_joint3, 7 near 0): tracking
    # from there keeps clear of them.
    ready_joints: [-1.600, -0.313, -0.324, -2.533, -0.125, 2.231, -1.833]
    dispose_pose: [0.40, 0.22, 0.18, 3.14159, 0.0, 0.0]
    safe_height: 0.16
    pick_region: [-0.40, 0.40, -0.60, -0.32]
    timing:              # the Panda moves slower than the UR10 (not re-measured: the earlier figures)
      approach_time: 2.0
      pick_time: 3.0
    perception_region: [-1.75, -0.75, -0.65, -0.25]
