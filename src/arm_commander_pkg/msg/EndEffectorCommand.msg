# A named end-effector command of the robot config (end_effector_commands).
string name
string[] states            # its state names, in config order
string[] detach_states     # the states that detach what the command attached
string[] sensors           # its sensor names (digital inputs)
