# The robot leaves a cone of sight free: from a sensor origin to a disc (the target).
# Distance and field of view of the sensor are not part of it (use a PositionConstraint).

# radius of the target disc
float64 target_radius
# pose of the disc (may be given in a robot link's frame)
geometry_msgs/PoseStamped target_pose
# sides of the polygon approximating the cone (3 or more)
int32 cone_sides
# pose of the sensor; frame_id names the link that carries it
geometry_msgs/PoseStamped sensor_pose
# largest angle between the disc normal and the direction from the sensor (0: not checked)
float64 max_view_angle
# largest angle between the sensor's view axis and the line to the target origin (0: not checked)
float64 max_range_angle
# the sensor's view axis
uint8 SENSOR_Z=0
uint8 SENSOR_Y=1
uint8 SENSOR_X=2
uint8 sensor_view_direction
# Relative importance among constraints (near zero: less important).
float64 weight
