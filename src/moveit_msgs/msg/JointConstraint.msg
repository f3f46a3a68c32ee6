# A joint stays within [position - tolerance_below, position + tolerance_above].
string joint_name
float64 position
float64 tolerance_above
float64 tolerance_below
# Relative importance among constraints (near zero: less important).
float64 weight
