"""Tools with the names of the published task_trees.tools (ROS-free; the ROS parts are in task_trees.ros)."""
