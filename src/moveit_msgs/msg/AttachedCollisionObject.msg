# An object carried by a link of the robot.
string link_name
CollisionObject object
# links allowed to touch the object (the carrying link is always allowed)
string[] touch_links
# the end-effector posture that releases the object
trajectory_msgs/JointTrajectory detach_posture
# kg (0: unknown)
float64 weight
