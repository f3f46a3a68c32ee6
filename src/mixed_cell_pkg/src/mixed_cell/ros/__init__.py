"""The mixed cell's ROS edge: its mission runner."""
