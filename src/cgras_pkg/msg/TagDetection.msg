# One fiducial tag seen in the calibration image: its id and its four corners in pixels, in the
# detector's order (the same order as the tag model's corners).
int32 id
float64[8] corners_px      # u0 v0 u1 v1 u2 v2 u3 v3
bool used                  # a known tag of the tank, used in the pose estimate
