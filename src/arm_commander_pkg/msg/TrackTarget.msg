# A new relative target for the running track goal `goal_id` (in the goal's frame).
string goal_id
geometry_msgs/Pose pose
