"""The run report's reading edge: the bag (rosbag) and the robot config it was recorded with."""
