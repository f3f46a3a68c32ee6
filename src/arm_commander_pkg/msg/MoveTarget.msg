# One cartesian target of a move (a PoseSpec of arm_commander.commander.targets): any component
# not given keeps the current value when the move is planned (for waypoints: the previous one's).
float64[3] position               # x, y, z in `frame` (or the goal's frame)
bool[3] position_given
float64[3] rpy                    # roll, pitch, yaw (fixed axes of the frame); used without a quaternion
bool[3] rpy_given
bool has_quaternion               # the orientation is `quaternion` (complete), not rpy components
geometry_msgs/Quaternion quaternion
string frame                      # "" = the goal's frame
