# Keep a link's orientation within per-axis tolerances of a reference orientation along the path.
string link                          # "" = the end-effector link
string frame                         # frame of the reference orientation; "" = the planning frame
float64[] orientation                # [] = the link's orientation at the start; 3 = rpy; 4 = quaternion xyzw
float64[] tolerance                  # [rx, ry, rz] rad about the reference's axes, each in (0, pi]
