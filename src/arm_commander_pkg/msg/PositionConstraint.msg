# Keep a link's origin inside the axis-aligned box [minimum, maximum] of a frame along the path.
string link                          # "" = the end-effector link
string frame                         # frame of the box; "" = the planning frame (e.g. "tank")
float64[] minimum                    # [x, y, z]
float64[] maximum                    # [x, y, z]
