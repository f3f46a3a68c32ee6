"""GeneralCommander: states, the API and its interchangeable cores (ROS, in-process)."""
