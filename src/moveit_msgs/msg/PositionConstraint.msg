# A point of a robot link stays inside a volume (header.frame_id: the volume's frame).
Header header
string link_name
# The constrained point, in the link's frame (zero: the link origin).
geometry_msgs/Vector3 target_point_offset
BoundingVolume constraint_region
# Relative importance among constraints (near zero: less important).
float64 weight
