# Tolerance of one joint, with the semantics of control_msgs/JointTolerance:
#  >0 : the tolerance, in the joint's units
#   0 : use the controller's default
#  <0 : no tolerance (any value is accepted)
string name
float64 position
float64 velocity
float64 acceleration
