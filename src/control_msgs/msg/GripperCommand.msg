# Gripper set point: gap (m) and the effort not to exceed (N).
float64 position
float64 max_effort
