# One object seen by the perception node: its track, its pose on the belt and its velocity.
# header.stamp is the time of the image it was measured in; header.frame_id the frame of pose
# and velocity (the belt's reference frame, usually world).
Header header
uint32 id                        # track id, stable while the object is tracked
string child_frame_id            # the TF frame broadcast for this object (its top face centre)
geometry_msgs/Pose pose          # top face centre; z up, x along the object's long side
geometry_msgs/Vector3 linear_velocity
float64 yaw_rate                 # rad/s about z
geometry_msgs/Vector3 size       # length (x), width (y), height (z) [m]
string shape                     # box | cylinder
string colour                    # the colour class it was segmented as
float64 confidence               # 0..1
uint32 observations              # frames it has been seen in
