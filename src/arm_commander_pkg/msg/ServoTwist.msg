# A new twist for the running servo goal `goal_id` (refreshes its deadman).
string goal_id
float64[] twist                    # [vx, vy, vz, wx, wy, wz]
