"""The ROS edges of the pick-and-place application."""
