"""The validation kernel of the workspace: number and vector checks, name checks, short value
echoes for error texts, and the dataclass-driven config loader. ROS-free, numpy only."""
