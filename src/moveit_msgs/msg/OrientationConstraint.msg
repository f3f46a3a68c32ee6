# A robot link's orientation stays within per-axis tolerances of a reference orientation
# (header.frame_id: the reference's frame).
Header header
geometry_msgs/Quaternion orientation
string link_name
float64 absolute_x_axis_tolerance
float64 absolute_y_axis_tolerance
float64 absolute_z_axis_tolerance
# How the orientation error compared with the tolerances is expressed: one of the values below.
uint8 parameterization
# intrinsic x-y-z Euler angles (the default)
uint8 XYZ_EULER_ANGLES=0
# rotation vector (axis times angle)
uint8 ROTATION_VECTOR=1
# Relative importance among constraints (near zero: less important).
float64 weight
