# Statistics of all controllers of a controller manager.
std_msgs/Header header
controller_manager_msgs/ControllerStatistics[] controller
