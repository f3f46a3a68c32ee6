"""ROS edge of the validation kernel: the shared goal and service callback wrappers (callbacks.py)."""
