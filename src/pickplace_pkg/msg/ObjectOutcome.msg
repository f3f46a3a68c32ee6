# What happened to one object the pick-and-place task manager saw (its record in the target book).
uint32 id                        # the perception track id
string shape                     # box | cylinder
geometry_msgs/Vector3 size       # length, width, height [m]
bool picked
bool placed
bool missed
string reason                    # why it was missed ("" when not missed)
uint32 grasp_attempts
float64 tracking_error_at_grasp_mm   # NaN when it was never grasped
float64 first_seen               # robot time it was first seen [s]
float64 ended                    # robot time its handling ended [s]; NaN while open
