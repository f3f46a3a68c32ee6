# A named frame defined by the user, broadcast on /tf as pose.header.frame_id -> name.
string name
geometry_msgs/PoseStamped pose   # empty header.frame_id = the scene frame
