# Safety mode of the (simulated) robot controller, like the UR dashboard's safety mode.
Header header
uint8 NORMAL = 0
uint8 PROTECTIVE_STOP = 1
uint8 ESTOP = 2
uint8 mode
# Name of the mode (NORMAL, PROTECTIVE_STOP, ESTOP) for humans and rosbag readers.
string mode_name
# Why the mode was entered, e.g. which links touched.
string message
# True while a trajectory goal or a streamed command is being executed.
bool moving
