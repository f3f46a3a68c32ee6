# Keep a link's origin inside the box [minimum, maximum] of a frame along the path.
string link                          # "" = the end-effector link
string frame                         # frame of the box; "" = the planning frame (e.g. "tank")
float64[] minimum                    # [x, y, z]
float64[] maximum                    # [x, y, z]
float64[] box_pose                   # [] = the box is axis-aligned in frame; 7 = xyz + quaternion xyzw of the box's frame in frame (minimum/maximum in it)
