# Allowed deviation of one joint from its set point.
# 0 leaves the controller's default in place; -1 removes the limit.
string name
float64 position      # rad or m
float64 velocity      # rad/s or m/s
float64 acceleration  # rad/s^2 or m/s^2
